"""Plots docs/plant/upshift_1_2.csv (written by the plant's `upshift` example) into
docs/plant/upshift_1_2.png: speeds, torques and the shift phases of a 1->2 upshift with the
converter open, then the lock-up clutch closing.

    cargo run -p crankcheck-plant --example upshift > docs/plant/upshift_1_2.csv
    .venv/bin/python docs/plant/plot_upshift.py
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent


def main() -> None:
    data = np.genfromtxt(HERE / "upshift_1_2.csv", delimiter=",", names=True)
    t = data["time_s"]
    fig, (speeds, torques, phase) = plt.subplots(
        3, 1, sharex=True, figsize=(9, 8), height_ratios=[3, 3, 1]
    )
    speeds.plot(t, data["engine_speed_rpm"], label="engine")
    speeds.plot(t, data["turbine_speed_rpm"], label="turbine")
    speeds.plot(t, data["output_speed_x_i2_rpm"], "--", label="output x i_2 (2nd synchronous)")
    speeds.set_ylabel("speed [rpm]")
    speeds.legend(loc="lower right")
    speeds.grid(True)
    torques.plot(t, data["crankshaft_torque_Nm"], label="crankshaft (after intervention)")
    torques.plot(t, data["turbine_torque_Nm"], label="converter turbine")
    torques.plot(t, data["lockup_torque_Nm"], label="lock-up clutch")
    torques.plot(t, data["gearbox_output_torque_Nm"] / 10.0, label="gearbox output / 10")
    torques.plot(t, data["wheel_torque_Nm"] / 10.0, label="half-shafts / 10")
    torques.set_ylabel("torque [N.m]")
    torques.legend(loc="upper right", fontsize="small")
    torques.grid(True)
    phase.step(t, data["shift_phase"], where="post", label="shift phase")
    phase.step(t, data["lockup_closed"], where="post", label="lock-up locked")
    phase.set_yticks([0, 1, 2, 3, 4])
    phase.set_xlabel("time [s]")
    phase.legend(loc="upper right", fontsize="small")
    phase.grid(True)
    fig.suptitle("1->2 upshift at 200 N.m, converter open; lock-up closing from 3 s")
    fig.tight_layout()
    fig.savefig(HERE / "upshift_1_2.png", dpi=90)


if __name__ == "__main__":
    main()
