"""A parameter sweep over a log: the DVM FMU at several filter cutoffs, the mean deviation of
each plateau gathered into a pandas table.

    .venv/bin/python examples/fmpy/cutoff_sweep.py [LOG.csv] [--vehicle vehicle.toml]
        [--cutoffs 0.5 1 2] [--fmu target/fmus/CrankshaftTorqueDVM.fmu]
"""

import argparse
from pathlib import Path

import numpy as np
import pandas as pd
from fmpy import simulate_fmu

import crankcheck_fmpy as cf

ROOT = Path(__file__).resolve().parents[2]


def sweep(log_path, vehicle_path, fmu_path, cutoffs_hz) -> pd.DataFrame:
    """One row per (cutoff, plateau): the plateau's level and mean deviation."""
    vehicle = cf.load_vehicle(vehicle_path)
    log = cf.read_log(log_path, vehicle)
    arguments = cf.simulate_arguments(log, vehicle)
    rows = []
    for cutoff in cutoffs_hz:
        arguments["start_values"] = {**arguments["start_values"], "filter.cutoffFrequency": float(cutoff)}
        result = simulate_fmu(str(fmu_path), **arguments)
        reference = result["referenceTorqueFiltered"]
        valid = result["evaluationValid"]
        for number, (start, end) in enumerate(cf.plateaus(result["time"], reference, valid), start=1):
            # Traction plateaus only: the thesis judges the driving levels.
            level = float(np.mean(reference[start:end]))
            if level <= 0:
                continue
            deviation = result["deviation"][start:end]
            rows.append(
                {
                    "cutoff_Hz": float(cutoff),
                    "plateau": number,
                    "start_s": float(result["time"][start]),
                    "duration_s": float(result["time"][end - 1] - result["time"][start]),
                    "level_Nm": level,
                    "mean_deviation_Nm": float(np.mean(deviation)),
                    "mean_deviation_pct": 100.0 * float(np.mean(deviation)) / level,
                }
            )
    return pd.DataFrame(rows)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("log", nargs="?", default=ROOT / "examples/logs/thesis_3rd_gear.csv")
    parser.add_argument("--vehicle", default=ROOT / "examples/vehicle/vehicle.toml")
    parser.add_argument("--fmu", default=ROOT / "target/fmus/CrankshaftTorqueDVM.fmu")
    parser.add_argument("--cutoffs", type=float, nargs="+", default=[0.5, 1.0, 2.0])
    args = parser.parse_args()
    table = sweep(args.log, args.vehicle, args.fmu, args.cutoffs)
    # Long plateaus only, one row per level (to 10 N·m), one column per cutoff.
    long = table[table["duration_s"] >= 3.0].assign(level=lambda t: t["level_Nm"].round(-1))
    print("mean deviation [%] of each plateau")
    print(long.pivot_table(index="level", columns="cutoff_Hz", values="mean_deviation_pct").round(2))


if __name__ == "__main__":
    main()
