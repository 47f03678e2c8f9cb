"""crankcheck against the other tools, side by side in one run, on the same work.

    .venv/bin/python benches/compare.py [--repeat N] [--no-build] [--quick] [--only dvm,system,...]

Every workload runs the same FMUs, inputs, step size and stop time in each tool; each figure
is the median over ``--repeat`` rounds (default 3; in each round every tool of the workload
runs once in turn, so the load of a shared machine falls on all alike), printed with its
ratio to crankcheck and the peak resident memory of the process that did the work (GNU
``/usr/bin/time``). Each run is its own process, so the tools do not share caches or heaps:

* crankcheck: the wall time of the whole ``crankcheck`` process (unpacking, loading,
  initialization, stepping and writing the output CSV);
* Python tools (fmpy, libcosim): the time of the simulating call alone, measured inside the
  child process, so interpreter start-up and imports are *not* counted against them.

Workloads:

1. ``CrankshaftTorqueDVM.fmu`` alone, driven by a 10^5-sample input CSV (the example log's
   pattern at 100 Hz): ``crankcheck cosim`` against ``fmpy.simulate_fmu``;
2. the demo system (``examples/thesis/thesis.ssd`` packed as an ``.ssp`` with the FMUs under
   ``resources/``): ``crankcheck cosim --algorithm jacobi`` against ``fmpy.ssp.simulate_ssp``,
   libcosim (``libcosimpy``, recording every variable to CSV with its file observer, and
   without an observer), and a container FMU of the same system built by
   fmu-manipulation-toolbox's ``fmucontainer`` and run by ``fmpy.simulate_fmu``; beside them
   ``crankcheck cosim`` recording one variable instead of every output (the cost of the CSV),
   and the models alone as plain Rust calls in process (``crates/cli/benches/system_inproc.rs``: no FMI,
   no master, no output), the work no master can avoid, so fmpy.ssp's time over it is the
   largest ratio any master could reach on this system;
3. ``crankcheck verify --no-plots`` on a one-hour 100 Hz log (360,000 rows, the example log
   repeated) against the chain library's own per-sample loop on the same data in memory and
   against reading the CSV alone (both from ``crates/cli/benches/inproc.rs``), and the peak memory for a
   half-hour and a one-hour log;
4. batch: ``crankcheck verify`` over a folder of four logs with ``RAYON_NUM_THREADS`` 1 and 2;
5. when ``cargo bench -p crankcheck-cli --bench fmu_step`` has been run: the importer's cost per DVM step
   against the chain's in process (criterion's estimates).

The targets of the benchmark issue are printed beside the measured ratios. ``--only dvm,system``
(any of ``dvm``, ``system``, ``verify``, ``batch``) runs only those workloads.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
H = 0.01
FMUS = ["DriverScenario", "EngineEcm", "Driveline", "CrankshaftTorqueDVM"]
DVM_INPUTS = [
    ("wheelTorqueLeft", "sVcWts_Tq_WhlFL", 1.0, 0.0),
    ("wheelTorqueRight", "sVcWts_Tq_WhlFR", 1.0, 0.0),
    ("engineSpeed", "sVcEc_n_Eng", 3.141592653589793 / 30.0, 0.0),
    ("turbineSpeed", "sVcTc_n_Turb", 3.141592653589793 / 30.0, 0.0),
    ("gearboxOutputSpeed", "sVcTc_n_GbxOut", 3.141592653589793 / 30.0, 0.0),
    ("gear", "sVcTc_D_GearAT", 1.0, 0.0),
    ("oilTemperature", "sVcTc_T_Atf", 1.0, 273.15),
    ("lockupClosed", "sVcTc_B_LockUpClsd", 1.0, 0.0),
    ("referenceTorque", "sVcDtcAtf_Tq_CrShPtCAN", 1.0, 0.0),
]


# --------------------------------------------------------------------------------------------
# Child-process runners (``compare.py --child KIND ARGS…``): each prints one JSON line.


def child(kind: str, args: list[str]) -> None:
    if kind == "fmpy_fmu":
        import numpy as np
        from fmpy import simulate_fmu

        fmu, csv, stop = args[0], args[1], float(args[2])
        raw = np.genfromtxt(csv, delimiter=",", names=True)
        dtype = [("time", np.float64)] + [
            (n, np.int32 if n == "gear" else (np.bool_ if n == "lockupClosed" else np.float64))
            for n, *_ in DVM_INPUTS
        ]
        signal = np.zeros(len(raw), dtype=dtype)
        for name, *_ in [("time",)] + DVM_INPUTS:
            signal[name] = raw[name]
        t = time.perf_counter()
        result = simulate_fmu(fmu, start_time=0.0, stop_time=stop, step_size=H, output_interval=H, input=signal)
        elapsed = time.perf_counter() - t
        print(json.dumps({"seconds": elapsed, "rows": len(result)}))
    elif kind == "fmpy_ssp":
        from fmpy.ssp.simulation import simulate_ssp

        ssp, stop = args[0], float(args[1])
        t = time.perf_counter()
        result = simulate_ssp(ssp, stop_time=stop, step_size=H)
        elapsed = time.perf_counter() - t
        print(json.dumps({"seconds": elapsed, "rows": len(result)}))
    elif kind == "fmpy_container":
        from fmpy import simulate_fmu

        fmu, stop = args[0], float(args[1])
        t = time.perf_counter()
        result = simulate_fmu(fmu, start_time=0.0, stop_time=stop, step_size=H, output_interval=H)
        elapsed = time.perf_counter() - t
        print(json.dumps({"seconds": elapsed, "rows": len(result), "columns": len(result.dtype.names)}))
    elif kind == "libcosim":
        from libcosimpy.CosimExecution import CosimExecution
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
        from libcosimpy.CosimObserver import CosimObserver

        ssp, stop, log_dir = args[0], float(args[1]), args[2]
        log_output_level(CosimLogLevel.ERROR)
        steps = int(round(stop / H))
        t = time.perf_counter()
        execution = CosimExecution.from_ssp_file(ssp, step_size=int(round(H * 1e9)))
        observer = None
        if log_dir != "-":
            observer = CosimObserver.create_to_dir(log_dir)
            execution.add_observer(observer)
        t_step = time.perf_counter()
        ok = execution.step(steps)
        status = execution.status()
        del execution, observer  # flushes the file observer
        end = time.perf_counter()
        print(json.dumps({"seconds": end - t, "loop_s": end - t_step, "ok": bool(ok),
                          "time_ns": int(status.current_time)}))
    else:
        raise SystemExit(f"unknown child kind {kind}")


# --------------------------------------------------------------------------------------------
# Measurement helpers


def run_measured(cmd: list[str], env: dict | None = None, cwd: Path | None = None, ok=(0,)) -> dict:
    """Runs ``cmd`` under ``/usr/bin/time`` and returns its wall seconds, peak resident memory
    (MiB, GNU time's ``%M``) and output. (``os.wait4``'s ``ru_maxrss`` would not do: a child
    forked from this interpreter starts its high-water mark at the interpreter's size.)"""
    with tempfile.TemporaryDirectory() as tmp:
        mem = Path(tmp) / "mem"
        t = time.perf_counter()
        proc = subprocess.run(["/usr/bin/time", "-f", "%M", "-o", str(mem), *map(str, cmd)],
                              capture_output=True, text=True, env=env, cwd=cwd)
        wall = time.perf_counter() - t
        lines = mem.read_text().split() if mem.is_file() else []
    if proc.returncode not in ok:
        raise RuntimeError(f"{' '.join(map(str, cmd))} exited {proc.returncode}:\n{proc.stderr[-3000:]}")
    rss = float(lines[-1]) / 1024.0 if lines else float("nan")
    return {"wall": wall, "rss_mib": rss, "stdout": proc.stdout, "stderr": proc.stderr}


def python_child(kind: str, *args: str) -> dict:
    r = run_measured([sys.executable, str(Path(__file__).resolve()), "--child", kind, *map(str, args)])
    line = [l for l in r["stdout"].splitlines() if l.startswith("{")][-1]
    r["result"] = json.loads(line)
    r["seconds"] = r["result"]["seconds"]
    return r


def summary(runs: list[dict]) -> dict:
    key = "seconds" if "seconds" in runs[0] else "wall"
    return {
        "seconds": statistics.median(r[key] for r in runs),
        "all": [round(r[key], 4) for r in runs],
        "rss_mib": max(r["rss_mib"] for r in runs),
        "last": runs[-1],
        "runs": runs,
    }


def interleaved(n: int, tools: dict) -> dict:
    """``n`` rounds, each running every tool once in turn, so that the load of the shared
    machine falls on all tools alike; a tool that fails is reported and left out of later
    rounds (its entry is then ``None``)."""
    runs: dict = {k: [] for k in tools}
    failed: dict = {}
    for _ in range(n):
        for name, f in tools.items():
            if name in failed:
                continue
            try:
                runs[name].append(f())
            except RuntimeError as e:
                failed[name] = str(e).splitlines()[-1] if str(e) else repr(e)
                print(f"  {name}: failed: {failed[name]}")
    return {k: (summary(v) if v else None) for k, v in runs.items()}


ROWS: list[tuple] = []
PER_STEP: list[str] = []


def per_step_us(stdout: str) -> float:
    """The stepping loop's µs per step from the summary line of ``crankcheck cosim``."""
    import re

    m = re.search(r"([0-9.]+) µs per step", stdout)
    if not m:
        raise RuntimeError(f"no per-step figure in crankcheck's summary: {stdout[-500:]}")
    return float(m.group(1))


def report(workload: str, tool: str, m: dict | None, baseline: dict | None, target: str = "", note: str = ""):
    if m is None:
        ROWS.append((workload, tool, None, None, None, target, note))
        print(f"  {tool:<44} not run: {note}")
        return
    ratio = m["seconds"] / baseline["seconds"] if baseline else None
    ROWS.append((workload, tool, m["seconds"], m["rss_mib"], ratio, target, note))
    r = f"{ratio:8.1f}x" if ratio is not None else "        "
    print(f"  {tool:<44} {m['seconds']:9.3f} s  {r}  {m['rss_mib']:7.1f} MiB  runs {m['all']}  {note}")


# --------------------------------------------------------------------------------------------
# Inputs


def cargo(*args: str, env_extra: dict | None = None) -> str:
    env = dict(os.environ, **(env_extra or {}))
    proc = subprocess.run(["cargo", *args], cwd=ROOT, env=env, capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"cargo {' '.join(args)} failed:\n{proc.stderr[-4000:]}")
    return proc.stdout


def target_dir() -> Path:
    d = os.environ.get("CARGO_TARGET_DIR")
    return Path(d) if d else ROOT / "target"


def bench_exe(name: str) -> Path:
    """The executable of ``cargo bench -p crankcheck-cli --bench NAME`` (built if needed)."""
    out = cargo("bench", "-p", "crankcheck-cli", "--no-run", "--bench", name, "--message-format=json")
    for line in out.splitlines():
        msg = json.loads(line)
        if msg.get("reason") == "compiler-artifact" and msg["target"]["name"] == name and msg.get("executable"):
            return Path(msg["executable"])
    raise SystemExit(f"no {name} executable in cargo's output")


def json_child(cmd: list) -> dict:
    """Runs a benchmark binary that prints one JSON line; ``seconds`` is taken from its
    ``models_s`` (the work measured inside the process, start-up excluded)."""
    r = run_measured(cmd)
    line = [l for l in r["stdout"].splitlines() if l.startswith("{")][-1]
    r["result"] = json.loads(line)
    r["seconds"] = r["result"]["models_s"]
    return r


def example_log():
    import numpy as np

    path = ROOT / "examples/logs/thesis_3rd_gear.csv"
    header = path.read_text().splitlines()[0].split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    return header, data


def tiled_log(rows: int, out: Path) -> Path:
    """The example log repeated end to end to ``rows`` rows on a uniform 100 Hz time grid."""
    import numpy as np

    header, data = example_log()
    idx = np.arange(rows) % len(data)
    tiled = data[idx]
    tiled[:, 0] = np.arange(rows) * H
    fmt = ["%.2f", "%.2f", "%.2f", "%.2f", "%.2f", "%.2f", "%d", "%.2f", "%d", "%.2f", "%.1f", "%.2f"]
    np.savetxt(out, tiled, delimiter=",", header=",".join(header), comments="", fmt=fmt)
    return out


def dvm_input_csv(rows: int, out: Path) -> Path:
    """10^5 samples of the DVM's inputs in SI units (the example log's pattern)."""
    import numpy as np

    header, data = example_log()
    idx = np.arange(rows) % len(data)
    cols = [np.arange(rows) * H]
    for name, column, scale, offset in DVM_INPUTS:
        cols.append(data[idx, header.index(column)] * scale + offset)
    fmt = ["%.2f"] + ["%d" if n in ("gear", "lockupClosed") else "%.17g" for n, *_ in DVM_INPUTS]
    np.savetxt(out, np.column_stack(cols), delimiter=",", header=",".join(["time"] + [n for n, *_ in DVM_INPUTS]),
               comments="", fmt=fmt)
    return out


def pack_ssp(ssd: Path, fmu_dir: Path, out: Path) -> Path:
    """The system description with its FMU sources moved under ``resources/`` (as ``cargo
    xtask demo`` packs it)."""
    import re

    text = ssd.read_text()
    names = sorted(set(Path(s).name for s in re.findall(r' source="([^"]+)"', text)))
    text = re.sub(r' source="([^"]+)"', lambda m: f' source="resources/{Path(m.group(1)).name}"', text)
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", text)
        for n in names:
            z.write(fmu_dir / n, f"resources/{n}", compress_type=zipfile.ZIP_STORED)
    return out


def container_fmu(ssd: Path, fmu_dir: Path, work: Path) -> Path:
    """The same system as one container FMU by fmu-manipulation-toolbox: every FMU, every
    connection of the SSD as a LINK, every parameter binding as a START value; the
    container's step = the communication step."""
    import xml.etree.ElementTree as ET

    ns = {
        "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
        "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    }
    tree = ET.parse(ssd)
    components = {}
    lines = ["rule;from_fmu;from_port;to_fmu;to_port"]
    for c in tree.iter(f"{{{ns['ssd']}}}Component"):
        fmu = Path(c.get("source")).name
        shutil.copy(fmu_dir / fmu, work / fmu)
        components[c.get("name")] = fmu
        lines.append(f"FMU;{fmu};;;")
        for p in c.iter(f"{{{ns['ssv']}}}Parameter"):
            value = next(iter(p))
            v = value.get("value")
            if value.tag.endswith("Boolean"):
                v = "1" if v in ("true", "1") else "0"
            lines.append(f"START;{fmu};{p.get('name')};{v};")
    for k in tree.iter(f"{{{ns['ssd']}}}Connection"):
        lines.append(
            f"LINK;{components[k.get('startElement')]};{k.get('startConnector')};"
            f"{components[k.get('endElement')]};{k.get('endConnector')}"
        )
    (work / "system.csv").write_text("\n".join(lines) + "\n")
    tool = Path(sys.executable).parent / "fmucontainer"
    proc = subprocess.run(
        [str(tool), "-container", f"system.csv:{H}", "-fmu-directory", str(work)],
        cwd=work, capture_output=True, text=True,
    )
    box = work / "system.fmu"
    if not box.is_file():
        raise RuntimeError(f"fmucontainer made no container:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
    return box


def criterion_estimate(group: str, bench: str) -> float | None:
    """Seconds per element (criterion's median per iteration over its throughput elements)."""
    folder = target_dir() / "criterion" / group / bench / "new"
    path = folder / "estimates.json"
    if not path.is_file():
        return None
    per_iteration = json.loads(path.read_text())["median"]["point_estimate"] * 1e-9
    meta = folder / "benchmark.json"
    throughput = json.loads(meta.read_text()).get("throughput") if meta.is_file() else None
    elements = (throughput or {}).get("Elements") or 1
    return per_iteration / elements


# --------------------------------------------------------------------------------------------


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs per figure (median)")
    ap.add_argument("--no-build", action="store_true", help="use the FMUs and binaries already built")
    ap.add_argument("--quick", action="store_true", help="shorter workloads (for a smoke run)")
    ap.add_argument("--system-stop", type=float, default=None, help="stop time of the demo system [s]")
    ap.add_argument("--work", type=Path, default=None, help="folder for the generated files (default: temporary)")
    ap.add_argument("--json", type=Path, default=None, help="also write the figures as JSON")
    ap.add_argument("--only", default="dvm,system,verify,batch",
                    help="comma-separated workloads to run: dvm, system, verify, batch (default: all)")
    opts = ap.parse_args()
    only = {w.strip() for w in opts.only.split(",") if w.strip()}
    unknown = only - {"dvm", "system", "verify", "batch"}
    if unknown:
        raise SystemExit(f"--only: unknown workloads {sorted(unknown)} (dvm, system, verify, batch)")

    sys.stdout.reconfigure(line_buffering=True)
    n = opts.repeat
    tdir = target_dir()
    if not opts.no_build:
        print("building: cargo xtask fmus; cargo build --release --bin crankcheck; inproc", flush=True)
        cargo("xtask", "fmus")
        cargo("build", "--release", "--bin", "crankcheck")
    exe = tdir / "release" / "crankcheck"
    inproc = bench_exe("inproc") if only & {"verify", "batch"} else None
    system_inproc = bench_exe("system_inproc") if "system" in only else None
    fmu_dir = tdir / "fmus"
    for f in FMUS:
        if not (fmu_dir / f"{f}.fmu").is_file():
            raise SystemExit(f"{fmu_dir / f}.fmu missing: run `cargo xtask fmus` or drop --no-build")

    work = opts.work or Path(tempfile.mkdtemp(prefix="crankcheck-compare-"))
    work.mkdir(parents=True, exist_ok=True)
    print(f"work folder: {work}; {os.cpu_count()} CPUs; load average {os.getloadavg()}")

    if "dvm" in only:
        dvm_workload(opts, n, exe, fmu_dir, work)
    if "system" in only:
        system_workload(opts, n, exe, system_inproc, fmu_dir, work)
    if "verify" in only:
        verify_workload(opts, n, exe, inproc, work)
    if "batch" in only:
        batch_workload(opts, n, exe, work)
    print(f"  load average after the runs: {os.getloadavg()}")

    # 5. criterion: importer against the chain in process.
    a, b = criterion_estimate("dvm_step", "importer"), criterion_estimate("dvm_step", "in_process")
    print("\nDVM per communication step (criterion medians of `cargo bench -p crankcheck-cli --bench fmu_step`)")
    if a and b:
        print(f"  importer {a * 1e9:.0f} ns, in process {b * 1e9:.0f} ns: ratio {a / b:.2f} (target ≤ 2)")
    else:
        print("  no criterion estimates: run `cargo bench -p crankcheck-cli --bench fmu_step` first")

    if opts.json:
        opts.json.write_text(json.dumps(
            {"rows": [dict(zip(["workload", "tool", "seconds", "rss_mib", "ratio", "target", "note"], r))
                      for r in ROWS], "per_step": PER_STEP}, indent=1))
    print("\nratios are times relative to the first line of each workload (crankcheck); "
          "absolute times on a shared machine are noise")


def dvm_workload(opts, n: int, exe: Path, fmu_dir: Path, work: Path) -> None:
    """1. The DVM FMU alone on a 10^5-sample input file."""
    rows = 10_000 if opts.quick else 100_000
    stop = round((rows - 1) * H, 10)
    inp = dvm_input_csv(rows, work / "dvm_input.csv")
    dvm = fmu_dir / "CrankshaftTorqueDVM.fmu"
    w = f"DVM FMU, {rows} steps of {H} s"
    print(f"\n{w}")
    m = interleaved(n, {
        "ours": lambda: run_measured(
            [exe, "cosim", dvm, "--input", inp, "--step", H, "--stop-time", stop, "--quiet",
             "--output", work / "dvm_out.csv"]),
        "fmpy": lambda: python_child("fmpy_fmu", dvm, inp, stop),
    })
    ours = m["ours"]
    report(w, "crankcheck cosim", ours, ours, note=f"stepping loop {per_step_us(ours['last']['stdout']):.2f} µs/step")
    report(w, "fmpy.simulate_fmu", m["fmpy"], ours, "fmpy ≥ 100x crankcheck")


def system_workload(opts, n: int, exe: Path, system_inproc: Path, fmu_dir: Path, work: Path) -> None:
    """2. The demo system."""
    ssd = ROOT / "examples/thesis/thesis.ssd"
    ssp = pack_ssp(ssd, fmu_dir, work / "thesis.ssp")
    sstop = opts.system_stop or (20.0 if opts.quick else 190.3)
    steps = int(round(sstop / H))
    w = f"demo system (4 FMUs), {steps} steps of {H} s"
    print(f"\n{w}")

    def lc(log):
        d = work / "libcosim_log"
        shutil.rmtree(d, ignore_errors=True)
        d.mkdir()
        r = python_child("libcosim", ssp, sstop, str(d) if log else "-")
        if not r["result"]["ok"]:
            raise RuntimeError("libcosim step failed")
        return r

    tools = {
        "ours": lambda: run_measured(
            [exe, "cosim", ssp, "--step", H, "--stop-time", sstop, "--algorithm", "jacobi", "--quiet",
             "--output", work / "system_out.csv"]),
        "ours-one": lambda: run_measured(
            [exe, "cosim", ssp, "--step", H, "--stop-time", sstop, "--algorithm", "jacobi", "--quiet",
             "--record", "dvm.crankshaftTorque", "--output", work / "system_one.csv"]),
        "models": lambda: json_child([system_inproc, "--stop-time", sstop, "--step", H, "--repeat", "1"]),
        "fmpy.ssp": lambda: python_child("fmpy_ssp", ssp, sstop),
        "libcosim": lambda: lc(True),
        "libcosim-bare": lambda: lc(False),
    }
    try:
        cdir = work / "container"
        shutil.rmtree(cdir, ignore_errors=True)
        cdir.mkdir()
        box = container_fmu(ssd, fmu_dir, cdir)
        tools["container"] = lambda: python_child("fmpy_container", box, sstop)
        tools["container-ours"] = lambda: run_measured(
            [exe, "cosim", box, "--step", H, "--stop-time", sstop, "--quiet", "--output", work / "container_out.csv"])
    except RuntimeError as e:
        box = None
        container_error = str(e).splitlines()[-1]
    m = interleaved(n, tools)
    ours_s = m["ours"]
    report(w, "crankcheck cosim --algorithm jacobi", ours_s, ours_s,
           note=f"stepping loop {per_step_us(ours_s['last']['stdout']):.2f} µs/step")
    report(w, "crankcheck cosim, recording one variable", m["ours-one"], ours_s,
           note="the same run with one output column instead of every output")
    report(w, "fmpy.ssp.simulate_ssp", m["fmpy.ssp"], ours_s, "fmpy.ssp ≥ 100x crankcheck")
    models = m["models"]
    if models is not None:
        parts = {k: statistics.median(r["result"][k] for r in models["runs"]) for k in ("tables_s", "plants_s", "dvm_s")}
        report(w, "the models alone, in process (crates/cli/benches/system_inproc.rs)", models, ours_s,
               note="no FMI, master or output: tables {tables_s:.4f} s, plants {plants_s:.4f} s, "
                    "DVM {dvm_s:.4f} s".format(**parts))
        if m["fmpy.ssp"] is not None:
            line = (f"ceiling: fmpy.ssp takes {m['fmpy.ssp']['seconds'] / models['seconds']:.0f}x the models' own "
                    f"work in process; no master can be faster than that on this system")
            PER_STEP.append(line)
            print(f"  {line}")
    report(w, "libcosim (file observer, every variable)", m["libcosim"], ours_s, "libcosim ≥ 10x crankcheck")
    report(w, "libcosim (no observer)", m["libcosim-bare"], ours_s)
    ours_step = statistics.median(per_step_us(r["stdout"]) for r in ours_s["runs"])
    for label, key in (("file observer", "libcosim"), ("no observer", "libcosim-bare")):
        if m[key] is None:
            continue
        theirs = statistics.median(r["result"]["loop_s"] for r in m[key]["runs"]) / steps * 1e6
        line = (f"per step (stepping loop only, medians): crankcheck {ours_step:.2f} µs, libcosim ({label}) "
                f"{theirs:.2f} µs: {theirs / ours_step:.1f}x")
        PER_STEP.append(line)
        print(f"  {line}")
    if box is None:
        report(w, "fmucontainer FMU run by fmpy", None, None, "container ≥ 1x crankcheck", container_error)
    else:
        fc = m["container"]
        note = f"{fc['last']['result']['columns'] - 1} recorded outputs" if fc else ""
        report(w, "fmucontainer FMU run by fmpy.simulate_fmu", fc, ours_s, "container ≥ 1x crankcheck", note)
        report(w, "the same container FMU in crankcheck cosim", m["container-ours"], ours_s)


def hour_rows_of(opts) -> int:
    return 36_000 if opts.quick else 360_000


def verify_workload(opts, n: int, exe: Path, inproc: Path, work: Path) -> None:
    """3. verify on a one-hour log."""
    hour_rows = hour_rows_of(opts)
    hour = tiled_log(hour_rows, work / "hour.csv")
    half = tiled_log(hour_rows // 2, work / "half.csv")
    vehicle = ROOT / "examples/vehicle/vehicle.toml"
    w = f"verify, {hour_rows} rows at 100 Hz"
    print(f"\n{w}")

    def inproc_run():
        r = run_measured([inproc, "--log", hour, "--vehicle", vehicle, "--repeat", "5"])
        r["result"] = json.loads([l for l in r["stdout"].splitlines() if l.startswith("{")][-1])
        return r

    m = interleaved(n, {
        "hour": lambda: verify_run(exe, hour, work / "hour.dvm"),
        "half": lambda: verify_run(exe, half, work / "half.dvm"),
        "inproc": inproc_run,
    })
    vh, vhalf, ip = m["hour"], m["half"], m["inproc"]
    report(w, "crankcheck verify --no-plots (process)", vh, vh, "< 1 s wall")
    ipr = ip["last"]["result"]
    chain = {"seconds": statistics.median(r["result"]["chain_s"] for r in ip["runs"]),
             "rss_mib": ip["rss_mib"], "all": [round(r["result"]["chain_s"], 4) for r in ip["runs"]]}
    read = {"seconds": statistics.median(r["result"]["read_s"] for r in ip["runs"]),
            "rss_mib": ip["rss_mib"], "all": [round(r["result"]["read_s"], 4) for r in ip["runs"]]}
    report(w, "chain in memory (run_offline, zero-phase)", chain, vh, "≥ 10 M samples/s",
           f"{hour_rows / chain['seconds'] / 1e6:.2f} M samples/s; in memory per sample: input "
           f"{ipr['bytes_raw_sample']} B, outputs {ipr['bytes_chain_outputs']} B")
    report(w, "reading the CSV alone (read_nominated)", read, vh)
    per_row = (vh["rss_mib"] - vhalf["rss_mib"]) * 1024 * 1024 / (hour_rows - hour_rows // 2)
    report(w, f"crankcheck verify, half the log ({hour_rows // 2} rows)", vhalf, vh, "memory ~ columns",
           f"peak memory grows {per_row:.0f} B per row")


def verify_run(exe: Path, log: Path, out: Path, env=None) -> dict:
    shutil.rmtree(out, ignore_errors=True)
    return run_measured([exe, "verify", log, "--vehicle", ROOT / "examples/vehicle/vehicle.toml", "--out", out,
                         "--no-plots"], env=env, ok=(0, 1))


def batch_workload(opts, n: int, exe: Path, work: Path) -> None:
    """4. batch over a folder."""
    hour_rows = hour_rows_of(opts)
    half = work / "half.csv"
    if not half.is_file():
        tiled_log(hour_rows // 2, half)
    folder = work / "batch"
    shutil.rmtree(folder, ignore_errors=True)
    folder.mkdir()
    for i in range(4):
        shutil.copy(half, folder / f"log{i}.csv")
    w = f"verify over a folder of 4 logs of {hour_rows // 2} rows"
    print(f"\n{w}")
    m = interleaved(n, {
        "1": lambda: verify_run(exe, folder, work / "batch.dvm", dict(os.environ, RAYON_NUM_THREADS="1")),
        "2": lambda: verify_run(exe, folder, work / "batch.dvm", dict(os.environ, RAYON_NUM_THREADS="2")),
    })
    report(w, "RAYON_NUM_THREADS=1", m["1"], m["1"])
    report(w, "RAYON_NUM_THREADS=2", m["2"], m["1"], "≈ 0.5x (near-linear)")


if __name__ == "__main__":
    if len(sys.argv) > 2 and sys.argv[1] == "--child":
        child(sys.argv[2], sys.argv[3:])
    else:
        main()
