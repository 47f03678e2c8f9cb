"""MDF 4 benchmark: crankcheck against asammdf on a one-hour multi-rate log.

Generates (in a temporary folder, never committed) a one-hour MDF 4.10 file written by asammdf
with transposition + deflate (DZ) compression:

- group 0, "ETK 1 kHz": the two wheel torques at 1 kHz;
- group 1, "CAN 10 ms": 20 CAN channels at 10 ms (the seven other nominated signals and 13
  more);
- group 2, "misc 10 ms": 30 other channels at 10 ms.

The signals are the example log (examples/logs/thesis_3rd_gear.csv) repeated for an hour, the
wheel torques interpolated to 1 kHz with a little deterministic noise. Then, in one run side by
side (interleaved, median of the runs):

- crankcheck: `crankcheck mdf nominated FILE` (open, read the nine nominated channels, align
  them to 100 Hz, print them as CSV to /dev/null), the whole process;
- asammdf: `MDF(FILE)`, `MDF.get` of the same nine channels and `Signal.interp` onto the same
  100 Hz time base, in this process (Python start-up and imports not counted);
- `crankcheck verify FILE --no-plots`, the whole process.

Usage (from the repository root, after `cargo build --release --bin crankcheck`):
    .venv/bin/python benches/mdf4_bench.py [--runs 3] [--seconds 3600] [--file one_hour.mf4]
"""

import argparse
import csv
import resource
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
from asammdf import MDF, Signal

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "logs" / "thesis_3rd_gear.csv"
VEHICLE = ROOT / "examples" / "vehicle" / "vehicle.toml"
WHEELS = ("sVcWts_Tq_WhlFL", "sVcWts_Tq_WhlFR")
CAN = ("sVcEc_n_Eng", "sVcTc_n_Turb", "sVcTc_n_GbxOut", "sVcTc_D_GearAT", "sVcTc_T_Atf",
       "sVcTc_B_LockUpClsd", "sVcDtcAtf_Tq_CrShPtCAN")
UNITS = {"sVcEc_n_Eng": "rpm", "sVcTc_n_Turb": "rpm", "sVcTc_n_GbxOut": "rpm", "sVcTc_T_Atf": "degC",
         "sVcWts_Tq_WhlFL": "Nm", "sVcWts_Tq_WhlFR": "Nm", "sVcDtcAtf_Tq_CrShPtCAN": "Nm"}
DISCRETE = ("sVcTc_D_GearAT", "sVcTc_B_LockUpClsd")


def example() -> dict[str, np.ndarray]:
    with EXAMPLE.open() as f:
        rows = list(csv.reader(f))
    data = np.array(rows[1:], dtype=float)
    return {h: data[:, k] for k, h in enumerate(rows[0])}


def generate(path: Path, seconds: float) -> None:
    ex = example()
    period = len(ex["time"])
    n = int(round(seconds * 100)) + 1
    reps = np.arange(n) % period
    t = np.arange(n) / 100.0
    fast_t = np.arange(int(round(seconds * 1000)) + 1) / 1000.0
    rng = np.random.default_rng(2014)
    with MDF(version="4.10") as mdf:
        fast = []
        for h in WHEELS:
            v = np.interp(fast_t, t, ex[h][reps]) + rng.normal(0.0, 0.5, len(fast_t))
            fast.append(Signal(v, fast_t, name=h, unit="Nm"))
        mdf.append(fast, acq_name="ETK 1 kHz")
        can = [Signal(ex[h][reps], t, name=h, unit=UNITS.get(h, "")) for h in CAN]
        for k in range(13):
            can.append(Signal(np.round(np.sin(t * (k + 1) * 0.01) * 100, 1), t, name=f"CAN_extra_{k}"))
        mdf.append(can, acq_name="CAN 10 ms")
        misc = [Signal(np.round(np.cos(t * (k + 1) * 0.003) * 50 + k, 2), t, name=f"misc_{k}") for k in range(30)]
        mdf.append(misc, acq_name="misc 10 ms")
        mdf.save(path, compression=2)


def vehicle(folder: Path) -> Path:
    text = VEHICLE.read_text()
    for table in ("gearbox_loss", "oil_pump_loss", "converter", "residual_loss"):
        text = text.replace(f'"{table}.csv"', f'"{VEHICLE.parent / table}.csv"')
    path = folder / "vehicle.toml"
    path.write_text(text)
    return path


def asammdf_read_and_align(path: Path) -> int:
    with MDF(path) as mdf:
        signals = [mdf.get(h, group=0) for h in WHEELS] + [mdf.get(h, group=1) for h in CAN]
        start = max(s.timestamps[0] for s in signals)
        end = min(s.timestamps[-1] for s in signals)
        base = start + np.arange(int(np.floor((end - start) * 100 + 1e-9)) + 1) / 100.0
        aligned = [
            s.interp(base, integer_interpolation_mode=0 if s.name in DISCRETE else 1, float_interpolation_mode=1)
            for s in signals
        ]
        return sum(len(a.samples) for a in aligned)


def timed(fn) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def cpu_timed(fn) -> tuple[float, float]:
    """Wall and CPU seconds of `fn` (this process's and its children's user + system time: on a
    shared machine the wall time also counts waiting for a core)."""
    def cpu() -> float:
        own = resource.getrusage(resource.RUSAGE_SELF)
        children = resource.getrusage(resource.RUSAGE_CHILDREN)
        return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime

    start_cpu, start = cpu(), time.perf_counter()
    fn()
    return time.perf_counter() - start, cpu() - start_cpu


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--seconds", type=float, default=3600.0)
    parser.add_argument("--file", type=Path, help="use this generated file (generated there if missing)")
    args = parser.parse_args()
    exe = ROOT / "target" / "release" / "crankcheck"
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        path = args.file or folder / "one_hour.mf4"
        if not path.exists():
            t = timed(lambda: generate(path, args.seconds))
            print(f"generated {path.name}: {path.stat().st_size / 2**20:.1f} MiB in {t:.1f} s")
        veh = vehicle(folder)

        def ours():
            with open("/dev/null", "w") as sink:
                subprocess.run([exe, "mdf", "nominated", path, "--vehicle", veh], stdout=sink, stderr=subprocess.DEVNULL,
                               check=True)

        def verify():
            subprocess.run([exe, "verify", path, "--vehicle", veh, "--out", folder / "out", "--no-plots"],
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)

        work = {
            "crankcheck read + align": ours,
            "asammdf get + interp": lambda: asammdf_read_and_align(path),
            "crankcheck verify": verify,
        }
        runs = {name: [] for name in work}
        for _ in range(args.runs):
            for name, fn in work.items():
                runs[name].append(cpu_timed(fn))
        base_wall = statistics.median(w for w, _ in runs["crankcheck read + align"])
        base_cpu = statistics.median(c for _, c in runs["crankcheck read + align"])
        print(f"{'':28s} {'wall':>8s} {'':6s} {'cpu':>8s}")
        for name, r in runs.items():
            wall = statistics.median(w for w, _ in r)
            cpu = statistics.median(c for _, c in r)
            print(f"{name:28s} {wall:7.3f} s {wall / base_wall:5.2f}x {cpu:7.3f} s {cpu / base_cpu:5.2f}x"
                  f"  wall runs {[round(w, 3) for w, _ in r]}")
        theirs = runs["asammdf get + interp"]
        print(f"asammdf / crankcheck, reading and aligning: wall "
              f"{statistics.median(w for w, _ in theirs) / base_wall:.2f}x, "
              f"cpu {statistics.median(c for _, c in theirs) / base_cpu:.2f}x")


if __name__ == "__main__":
    main()
