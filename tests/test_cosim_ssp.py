"""`crankcheck cosim` on an SSP archive against `fmpy.ssp.simulate_ssp` and libcosim.

The system: two DVM FMUs, `dvm1.crankshaftTorque → dvm2.referenceTorque`. The `.ssp` passes
fmpy's schema validation, so the same file runs in both masters. Their semantics differ in
documented ways, each checked here:

1. rows: fmpy writes no row at t0; its row labelled t_n holds the values *after* the step from
   t_n (our row t_{n+1}), and it sums its time (t += h). Unconnected components therefore agree
   sample for sample with a one-row shift;
2. initialization: fmpy starts connected inputs at 0 and does not set them during
   initialization, crankcheck propagates the source's initial output before
   `fmi2ExitInitializationMode`. dvm2's filtered reference torque therefore starts from 0 in
   fmpy (a filter transient) and is constant from the start in crankcheck;
3. parameter bindings: fmpy ignores the SSD's bindings, crankcheck applies them.

libcosim (the Open Simulation Platform's master, via libcosimpy) loads the same `.ssp`, applies
its bindings and propagates connected values during initialization like crankcheck, and steps
Jacobi-style: the values it observes after its step k equal crankcheck's row t_k bit for bit
(`--algorithm jacobi`), with and without bindings.

Run from the repository root: `.venv/bin/python -m pytest tests/test_cosim_ssp.py`.
"""

import zipfile
from pathlib import Path

import numpy as np
from fmpy.ssp.simulation import simulate_ssp
from fmpy.util import read_csv

from test_cosim_fmpy import crankcheck, fmu_path, run_cosim  # noqa: F401  (fixture)

SSD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    version="1.0" name="twoDvm">
  <ssd:System name="root">
    <ssd:Elements>
      <ssd:Component name="dvm1" type="application/x-fmu-sharedlibrary" source="resources/CrankshaftTorqueDVM.fmu">
        <ssd:Connectors>
          <ssd:Connector name="crankshaftTorque" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
{binding}      </ssd:Component>
      <ssd:Component name="dvm2" type="application/x-fmu-sharedlibrary" source="resources/CrankshaftTorqueDVM.fmu">
        <ssd:Connectors>
          <ssd:Connector name="referenceTorque" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="referenceTorqueFiltered" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="dvm1" startConnector="crankshaftTorque" endElement="dvm2" endConnector="referenceTorque"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="1"/>
</ssd:SystemStructureDescription>
"""

BINDING = """        <ssd:ParameterBindings>
          <ssd:ParameterBinding>
            <ssd:ParameterValues>
              <ssv:ParameterSet version="1.0" name="offsets">
                <ssv:Parameters>
                  <ssv:Parameter name="wheelOffset.left"><ssv:Real value="10"/></ssv:Parameter>
                </ssv:Parameters>
              </ssv:ParameterSet>
            </ssd:ParameterValues>
          </ssd:ParameterBinding>
        </ssd:ParameterBindings>
"""

H = 0.01
RECORD = "dvm1.crankshaftTorque,dvm2.referenceTorque,dvm2.referenceTorqueFiltered"


def make_ssp(path: Path, fmu: Path, binding: str = "") -> Path:
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", SSD.format(binding=binding))
        z.write(fmu, "resources/CrankshaftTorqueDVM.fmu")
    return path


def ours(exe, ssp, out):
    proc = run_cosim(exe, ssp, out, "--step", str(H), "--algorithm", "jacobi", "--record", RECORD)
    assert proc.returncode == 0, proc.stderr
    return read_csv(str(out))


def test_same_ssp_in_fmpy_and_crankcheck(crankcheck, tmp_path):  # noqa: F811
    fmu = fmu_path("CrankshaftTorqueDVM")
    plain = make_ssp(tmp_path / "plain.ssp", fmu)
    bound = make_ssp(tmp_path / "bound.ssp", fmu, BINDING)

    a = ours(crankcheck, plain, tmp_path / "plain.csv")
    b = ours(crankcheck, bound, tmp_path / "bound.csv")
    f_plain = simulate_ssp(str(plain), stop_time=1.0, step_size=H)
    f_bound = simulate_ssp(str(bound), stop_time=1.0, step_size=H)

    # 1. Row convention: fmpy's row n is our row n + 1 (no t0 row in fmpy); 100 or 101 rows
    #    depending on fmpy's summed time, our grid has 101 rows at t0 + n*h.
    assert len(a) == 101
    n = len(f_plain)
    assert n in (100, 101)
    np.testing.assert_allclose(f_plain["time"], np.arange(n) * H, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(a["time"], np.arange(101) * H)
    np.testing.assert_array_equal(
        a["dvm1.crankshaftTorque"][1 : n + 1], f_plain["dvm1.crankshaftTorque"][: min(n, 100)]
    )

    # 2. Initialization: crankcheck sets dvm2.referenceTorque to dvm1's initial output before
    #    leaving initialization, so the filtered reference is constant from the first row.
    c = a["dvm1.crankshaftTorque"][0]
    assert c != 0.0
    np.testing.assert_array_equal(a["dvm2.referenceTorque"], np.full(101, c))
    np.testing.assert_allclose(a["dvm2.referenceTorqueFiltered"], c, rtol=1e-12)
    #    fmpy's dvm2 sees 0 in its first step: its filtered reference starts near 0 and only
    #    approaches c through the filter's transient.
    ff = f_plain["dvm2.referenceTorqueFiltered"]
    assert abs(ff[0] - c) > 0.5 * abs(c)
    assert abs(ff[-1] - c) < abs(ff[0] - c)
    assert f_plain["dvm2.referenceTorque"][0] == c  # the connection is applied after the step

    # 3. Bindings: crankcheck applies wheelOffset.left = 10 to dvm1 (the processed torque
    #    changes), fmpy ignores it (its result equals the unbound system's).
    assert b["dvm1.crankshaftTorque"][0] != c
    np.testing.assert_array_equal(f_bound["dvm1.crankshaftTorque"], f_plain["dvm1.crankshaftTorque"])


def libcosim_rows(ssp: Path, steps: int) -> dict:
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_ssp_file(str(ssp), step_size=int(round(H * 1e9)))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    index = {s.name.decode(): s.index for s in execution.slave_infos()}
    names = [n.split(".", 1) for n in RECORD.split(",")]
    refs = {}
    for component, variable in names:
        vr = {v.name.decode(): v.reference for v in execution.slave_variables(index[component])}
        refs[(component, variable)] = vr[variable]
    rows = {f"{c}.{v}": [] for c, v in names}
    for _ in range(steps):
        assert execution.step(1)
        for (component, variable), vr in refs.items():
            rows[f"{component}.{variable}"].append(observer.last_real_values(index[component], [vr])[0])
    return {k: np.array(v) for k, v in rows.items()}


def test_same_ssp_in_libcosim_and_crankcheck(crankcheck, tmp_path):  # noqa: F811
    fmu = fmu_path("CrankshaftTorqueDVM")
    for binding in ("", BINDING):
        ssp = make_ssp(tmp_path / f"sys{len(binding)}.ssp", fmu, binding)
        a = ours(crankcheck, ssp, tmp_path / f"sys{len(binding)}.csv")
        lc = libcosim_rows(ssp, 100)
        for name, values in lc.items():
            np.testing.assert_array_equal(a[name][1:], values, err_msg=f"{name} (binding: {bool(binding)})")
    # The bound run is a different run (the binding is applied by both masters).
    assert a["dvm1.crankshaftTorque"][1] != ours(crankcheck, make_ssp(tmp_path / "p.ssp", fmu), tmp_path / "p.csv")[
        "dvm1.crankshaftTorque"
    ][1]
