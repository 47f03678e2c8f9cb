#!/usr/bin/env bash
# Runs every fuzz target in turn for RUNS executions (default 1000000), each on its committed
# seed corpus, with a fresh working corpus under fuzz/target/ (the committed one stays as is).
#
#   fuzz/run.sh [RUNS]            e.g. fuzz/run.sh 100000
#   JOBS=2 fuzz/run.sh            split each target's runs over 2 libFuzzer processes
#   TARGETS="loss_map ssd" fuzz/run.sh
#   MAX_TOTAL_TIME=600 fuzz/run.sh   stop each target after 600 s even if RUNS are not reached
#
# Needs the nightly toolchain and cargo-fuzz. A crash or timeout lands in
# fuzz/artifacts/<target>/; minimize it with `cargo +nightly fuzz tmin <target> <file>` and
# commit it under fuzz/regressions/<target>/ (docs/fuzzing.md).
set -euo pipefail

runs="${1:-1000000}"
jobs="${JOBS:-1}"
max_total_time="${MAX_TOTAL_TIME:-0}"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$here"

all_targets="log_csv loss_map converter_curve residual_curve vehicle_toml model_description ssd ssv fmu_state"
targets="${TARGETS:-$all_targets}"

# The largest input each target is given [bytes]: a few times its largest seed.
max_len() {
    case "$1" in
        log_csv | model_description | ssd) echo 65536 ;;
        loss_map | fmu_state | vehicle_toml | ssv) echo 8192 ;;
        *) echo 4096 ;;
    esac
}

cargo +nightly fuzz build
status=0
for target in $targets; do
    work="target/corpus-work/$target"
    mkdir -p "$work" "artifacts/$target"
    echo "== $target: $runs runs, $jobs job(s)"
    # -runs counts per process; with -jobs each job gets its share.
    per_job=$(( (runs + jobs - 1) / jobs ))
    args=(-runs="$per_job" -max_len="$(max_len "$target")" -timeout=10 -rss_limit_mb=2048
          -max_total_time="$max_total_time" -print_final_stats=1)
    if [ "$jobs" -gt 1 ]; then
        args+=(-jobs="$jobs" -workers="$jobs")
    fi
    if ! cargo +nightly fuzz run "$target" "$work" "corpus/$target" -- "${args[@]}"; then
        echo "== $target: failed (see fuzz/artifacts/$target/)"
        status=1
    fi
done
exit "$status"
