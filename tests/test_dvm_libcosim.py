"""CrankshaftTorqueDVM.fmu run by libcosim (the Open Simulation Platform's co-simulation
library, via libcosimpy) against the Rust chain library's causal outputs.

libcosim sets the inputs of step k (here by an override manipulator), calls
`fmi2DoStep(t_k, h)`, then reads the outputs: the FMU still shows sample k then, so the
values read after step k are the causal outputs of sample k."""

import json
import subprocess
import sys

import numpy as np

from conftest import drive_and_coast_signal, write_input_csv

RUN = """
import csv, json, sys
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimSlave import CosimLocalSlave
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimManipulator import CosimManipulator
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

log_output_level(CosimLogLevel.WARNING)
fmu, signal_csv, names = sys.argv[1], sys.argv[2], sys.argv[3].split(",")
execution = CosimExecution.from_step_size(10_000_000)  # 0.01 s in ns
index = execution.add_local_slave(CosimLocalSlave(fmu_path=fmu, instance_name="dvm"))
vr = {v.name.decode(): v.reference for v in execution.slave_variables(index)}
observer = CosimObserver.create_last_value()
execution.add_observer(observer)
override = CosimManipulator.create_override()
execution.add_manipulator(override)
with open(signal_csv, newline="") as f:
    rows = list(csv.DictReader(f))
out = {name: [] for name in names}
for row in rows[:-1]:
    reals = [n for n in ("wheelTorqueLeft", "wheelTorqueRight", "engineSpeed", "turbineSpeed",
                         "gearboxOutputSpeed", "oilTemperature", "referenceTorque")]
    override.slave_real_values(index, [vr[n] for n in reals], [float(row[n]) for n in reals])
    override.slave_integer_values(index, [vr["gear"]], [int(row["gear"])])
    override.slave_boolean_values(index, [vr["lockupClosed"]], [row["lockupClosed"] != "0"])
    assert execution.step(1)
    values = observer.last_real_values(index, [vr[n] for n in names])
    for name, value in zip(names, values):
        out[name].append(value)
print(json.dumps(out))
"""

NAMES = ["crankshaftTorque", "torque.gearboxInput", "referenceTorqueFiltered", "deviation"]


def test_libcosim_run_equals_the_rust_causal_chain(dvm_fmu, causal_reference, tmp_path):
    signal = drive_and_coast_signal(h=0.01, duration=3.0, seed=17)
    csv_path = tmp_path / "signal.csv"
    write_input_csv(csv_path, signal)
    result = subprocess.run(
        [sys.executable, "-c", RUN, str(dvm_fmu), str(csv_path), ",".join(NAMES)], capture_output=True, text=True
    )
    assert result.returncode == 0, result.stderr
    problems = [l for l in result.stderr.splitlines() if "[warning]" in l or "[error]" in l]
    assert problems == [], "\n".join(problems)
    got = json.loads(result.stdout.strip().splitlines()[-1])
    expected = causal_reference(signal)
    for name in NAMES:
        actual = np.array(got[name])
        want = expected[name][:-1]
        scale = np.maximum(np.abs(want), 1.0)
        error = np.abs(actual - want) / scale
        assert error.max() <= 1e-9, f"{name}: worst row {int(error.argmax())}"
    assert np.ptp(got["crankshaftTorque"]) > 100.0
