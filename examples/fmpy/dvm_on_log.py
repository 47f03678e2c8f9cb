"""The DVM FMU on a measurement log with fmpy, then a plot of the processed crankshaft torque,
the ECM's torque and the verdict band.

    .venv/bin/python examples/fmpy/dvm_on_log.py [LOG.csv] [--vehicle vehicle.toml]
        [--fmu target/fmus/CrankshaftTorqueDVM.fmu] [--out dvm_on_log.png] [--csv result.csv]
"""

import argparse
from pathlib import Path

import numpy as np
from fmpy import simulate_fmu

import crankcheck_fmpy as cf

ROOT = Path(__file__).resolve().parents[2]


def run(log_path, vehicle_path, fmu_path):
    """The FMU's result on the log: a structured array with `time` and every output."""
    vehicle = cf.load_vehicle(vehicle_path)
    log = cf.read_log(log_path, vehicle)  # nominated columns, SI units, FMU types
    # simulate_fmu sets the inputs of t_k, reads the outputs after doStep(t_k, h): each row at
    # t_(k+1) holds the outputs of sample k (the FMU's documented timing).
    result = simulate_fmu(str(fmu_path), **cf.simulate_arguments(log, vehicle))
    return result, vehicle


def plot(result, vehicle, out_path):
    import matplotlib

    matplotlib.use("Agg")  # files only, no window
    import matplotlib.pyplot as plt

    comparison = vehicle.data.get("comparison", {})
    band = cf.band(
        result["referenceTorqueFiltered"],
        comparison.get("tolerance", 0.05),
        comparison.get("tolerance_absolute_Nm", 5.0),
    )
    valid = result["evaluationValid"]
    fig, ax = plt.subplots(figsize=(10, 4.5))
    ax.plot(result["time"], result["crankshaftTorque"], lw=0.8, label="processed crankshaft torque")
    ax.plot(result["time"], result["referenceTorqueFiltered"], lw=0.8, label="ECM torque (filtered)")
    reference = np.where(valid, result["referenceTorqueFiltered"], np.nan)
    ax.fill_between(result["time"], reference - band, reference + band, alpha=0.25, label="band (evaluated samples)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("torque [N·m]")
    ax.legend(loc="upper right")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out_path, dpi=120)
    plt.close(fig)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("log", nargs="?", default=ROOT / "examples/logs/thesis_3rd_gear.csv")
    parser.add_argument("--vehicle", default=ROOT / "examples/vehicle/vehicle.toml")
    parser.add_argument("--fmu", default=ROOT / "target/fmus/CrankshaftTorqueDVM.fmu")
    parser.add_argument("--out", default="dvm_on_log.png")
    parser.add_argument("--csv", help="also write the result as CSV")
    args = parser.parse_args()
    result, vehicle = run(args.log, args.vehicle, args.fmu)
    plot(result, vehicle, args.out)
    if args.csv:
        from fmpy.util import write_csv

        write_csv(args.csv, result)
    print(f"{len(result)} rows; plot written to {args.out}")


if __name__ == "__main__":
    main()
