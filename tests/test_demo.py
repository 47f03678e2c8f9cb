"""The end-to-end demo: the thesis test of `examples/thesis/` under `crankcheck cosim`, against
`fmpy.ssp.simulate_ssp` and libcosim on the same `.ssp`, and the accuracy figures the demo
promises.

Uses the packaged FMUs (`cargo xtask fmus`) and the release `crankcheck` (built here by cargo, so
it is never stale). A missing FMU or a failed build fails the tests; nothing is skipped.

Where fmpy.ssp (fmpy 0.3.32, `fmpy/ssp/simulation.py`) and crankcheck differ, by design:

1. rows: fmpy writes no row at t0; its row labelled t_n holds every connector's value *after*
   the step from t_n, i.e. crankcheck's row t_{n+1}; its time is summed (t += h), ours is
   t0 + n·h. The driver (no inputs) therefore agrees bit for bit with a one-row shift;
2. initialization: fmpy starts connected inputs at 0 and sets them only before each step, so
   the first step of the engine runs with torqueRequest = 0 and engineSpeed = 0, the
   driveline's with trueCrankshaftTorque = 0 (gearRequest 0 and lockupCommand false are noted
   and ignored by the driveline), and the DVM's with all inputs 0 (its filters start from 0 and
   its first crankshaftTorque is NaN: speed 0 makes the converter speed ratio undefined).
   crankcheck propagates the initial outputs before `fmi2ExitInitializationMode`. The
   difference is a transient: the engine's first-order lag and the DVM's 1 Hz filters forget it
   within seconds; the vehicle keeps the momentum lost while fmpy's engine recovers from the
   zero request (about 0.1 rad/s of engine speed, a relative 4e-4). Checked: the first rows
   differ, and from 5 s on every recorded signal agrees to 1e-3 of its range;
3. parameter bindings: fmpy ignores the SSD's bindings (the thesis system's equal the FMUs'
   defaults, so this shows only on a variant): on `thesis_ecm_plus8.ssd` fmpy's run equals the
   nominal system's, and equals crankcheck's once the bindings are passed to it as
   `parameter_set`;
4. parameter connectors: fmpy records them as its initial connector value 0 (it never reads
   them); crankcheck records outputs only.

Run from the repository root: `.venv/bin/python -m pytest tests/test_demo.py`.
"""

import re
import subprocess
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from scipy import signal

from conftest import ROOT, packaged_fmu, target_dir

THESIS = ROOT / "examples" / "thesis"
NOMINATION = THESIS / "vehicle.toml"
STEP = 0.01  # the fmpy comparisons
DEMO_STEP = 0.005  # the demo's runs (xtask/src/demo.rs: STEP_S)
FMUS = ["DriverScenario", "EngineEcm", "Driveline", "CrankshaftTorqueDVM"]
NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
}
# Scenario 1's plateau phases (crates/plant/src/driver.rs, documented in the DriverScenario
# FMU): requested level [N·m], phase start and end [s].
PLATEAUS = [(250.0, 2.0, 9.6), (300.0, 68.1, 74.3), (350.0, 132.6, 138.0)]
CAN_DELAY_S = 0.03


@pytest.fixture(scope="session")
def release_crankcheck() -> Path:
    build = subprocess.run(
        ["cargo", "build", "--release", "--quiet", "--bin", "crankcheck"], cwd=ROOT, capture_output=True, text=True
    )
    if build.returncode != 0:
        pytest.fail(f"building crankcheck failed:\n{build.stderr}")
    exe = target_dir() / "release" / "crankcheck"
    assert exe.is_file()
    return exe


@pytest.fixture(scope="session")
def fmus() -> dict:
    return {name: packaged_fmu(name) for name in FMUS}


def pack_ssp(ssd: Path, fmus: dict, out: Path) -> Path:
    """The SSP archive of `ssd`: SystemStructure.ssd with each FMU source as resources/<name>.fmu."""
    text = ssd.read_text()
    packed = re.sub(r'source="[^"]*/([A-Za-z0-9_]+)\.fmu"', r'source="resources/\1.fmu"', text)
    assert packed.count('source="resources/') == 4
    with zipfile.ZipFile(out, "w") as z:
        z.writestr("SystemStructure.ssd", packed)
        for name, path in fmus.items():
            z.write(path, f"resources/{name}.fmu")
    return out


def read_csv(path: Path) -> dict:
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.genfromtxt(path, delimiter=",", skip_header=1, dtype=str)
    out = {}
    for k, name in enumerate(header):
        column = data[:, k]
        if name == "status":
            out[name] = column
            continue
        out[name] = np.array([1.0 if v == "true" else 0.0 if v == "false" else float(v) for v in column])
    return out


def run(args, expect=(0,)) -> subprocess.CompletedProcess:
    result = subprocess.run([str(a) for a in args], cwd=ROOT, capture_output=True, text=True)
    if result.returncode not in expect:
        pytest.fail(f"{' '.join(map(str, args))} exited {result.returncode}:\n{result.stdout}\n{result.stderr}")
    return result


def cosim(exe: Path, ssp: Path, out: Path, *extra, step: float = STEP) -> dict:
    run([exe, "cosim", ssp, "--step", step, "--algorithm", "jacobi", "--output", out, "--quiet", *extra])
    return read_csv(out)


def bindings(ssd: Path):
    """The SSD's component parameter bindings as an fmpy `parameter_set` (names
    `component.variable`, values typed)."""
    root = ET.parse(ssd).getroot()
    parameters = []
    for component in root.iterfind(".//ssd:Component", NS):
        for p in component.iterfind(".//ssv:Parameter", NS):
            (value,) = list(p)
            kind = value.tag.split("}")[1]
            raw = value.get("value")
            typed = {"Real": float, "Integer": int, "Boolean": lambda v: v == "true"}[kind](raw)
            parameters.append(SimpleNamespace(name=f"{component.get('name')}.{p.get('name')}", value=typed))
    return SimpleNamespace(parameters=parameters)


# --- crankcheck cosim against fmpy.ssp ---------------------------------------------------------

STOP = 12.0  # the first plateau and the full-load run-up


@pytest.fixture(scope="module")
def nominal_pair(release_crankcheck, fmus, tmp_path_factory):
    from fmpy.ssp.simulation import simulate_ssp

    work = tmp_path_factory.mktemp("pair")
    ssp = pack_ssp(THESIS / "thesis.ssd", fmus, work / "thesis.ssp")
    ours = cosim(release_crankcheck, ssp, work / "ours.csv", "--stop-time", STOP)
    theirs = simulate_ssp(str(ssp), stop_time=STOP, step_size=STEP)
    return ours, theirs


def test_fmpy_rows_are_ours_shifted_by_one_step(nominal_pair):
    ours, theirs = nominal_pair
    n = int(round(STOP / STEP))
    assert len(ours["time"]) == n + 1
    np.testing.assert_allclose(ours["time"], np.arange(n + 1) * STEP, rtol=0, atol=1e-12)
    # fmpy: no row at the stop time, labels t0 … t_{n-1} summed.
    assert len(theirs) in (n, n + 1)
    m = min(len(theirs), n)
    np.testing.assert_allclose(theirs["time"][:m], np.arange(m) * STEP, atol=1e-9)
    # The driver has no inputs: one row shifted, the commands bit-identical; the torque request
    # is bit-identical where it is held and equal to the rounding of fmpy's summed time on the
    # ramps (the driver evaluates its schedule at the time it is given).
    for name in ("driver.gearRequest", "driver.lockupCommand"):
        np.testing.assert_array_equal(theirs[name][:m].astype(float), ours[name][1 : m + 1], err_msg=name)
    a, b = ours["driver.torqueRequest"][1 : m + 1], theirs["driver.torqueRequest"][:m]
    assert np.mean(a == b) > 0.8
    np.testing.assert_allclose(b, a, rtol=1e-12, atol=0)
    assert np.any(b != a)  # the summed time shows on the ramps


def test_fmpy_zero_start_is_a_transient_then_agrees(nominal_pair):
    ours, theirs = nominal_pair
    m = min(len(theirs), int(round(STOP / STEP)))
    # The first step differs: fmpy's engine saw a zero request, its DVM zero inputs.
    assert theirs["engine.trueCrankshaftTorque"][0] != ours["engine.trueCrankshaftTorque"][1]
    assert np.isnan(theirs["dvm.crankshaftTorque"][0])
    assert np.isfinite(ours["dvm.crankshaftTorque"]).all()
    first = int(round(1.0 / STEP))
    start_gap = np.abs(theirs["dvm.referenceTorqueFiltered"][1:first] - ours["dvm.referenceTorqueFiltered"][2 : first + 1])
    assert np.max(start_gap) > 1.0  # fmpy's DVM filters start from 0
    # From 5 s on, every recorded signal agrees (to 1e-3 of its range; the CAN-held ones and the
    # DVM's outputs computed from them to one frame, below).
    start = int(round(5.0 / STEP))
    compared = 0
    for name in theirs.dtype.names:
        if name == "time" or name not in ours:
            continue
        a = ours[name][start + 1 : m + 1]
        b = theirs[name][start:m].astype(float)
        scale = max(1.0, float(np.max(np.abs(a))))
        if name == "dvm.deviation":
            # A difference of torques of the reference's size: the torques' tolerance.
            scale = max(scale, float(np.max(np.abs(ours["engine.referenceTorque"][start + 1 : m + 1]))))
        if name == "engine.referenceTorque":
            # Quantized to ecm.canResolution (0.5 N·m): the transient's residue moves the few
            # samples that sit on a rounding boundary by one quantum.
            assert np.mean(np.abs(b - a) > 1e-3 * scale) < 0.05, name
            np.testing.assert_allclose(b, a, rtol=0, atol=0.5 + 1e-9, err_msg=name)
        elif name.startswith("driveline.can"):
            # Held between 10 ms CAN frames, sampled here every 5 ms: fmpy's summed time puts
            # a communication point on the other side of a frame now and then, one frame.
            frame = int(round(0.01 / STEP))
            one_frame = float(np.max(np.abs(a[frame:] - a[:-frame]))) if len(a) > frame else 0.0
            np.testing.assert_allclose(b, a, rtol=0, atol=max(1e-3 * scale, one_frame + 1e-9), err_msg=name)
        elif name.startswith("dvm."):
            # The DVM reads those speeds: a frame's shift moves its acceleration estimate and
            # with it the inertia terms, by up to 1 N·m (0.3 % of the torque).
            np.testing.assert_allclose(b, a, rtol=0, atol=4e-3 * scale, err_msg=name)
        else:
            np.testing.assert_allclose(b, a, rtol=0, atol=1e-3 * scale, err_msg=name)
        compared += 1
    assert compared >= 15


def test_fmpy_records_parameter_connectors_as_zero(nominal_pair):
    ours, theirs = nominal_pair
    for name in ("driver.scenario", "driveline.truth.inertiaScale", "engine.ecm.canDelay"):
        assert name not in ours
        assert np.all(theirs[name] == 0)


def test_fmpy_ignores_bindings_unless_passed(release_crankcheck, fmus, tmp_path):
    from fmpy.ssp.simulation import simulate_ssp

    stop = 6.0
    ssd = THESIS / "thesis_ecm_plus8.ssd"
    ssp = pack_ssp(ssd, fmus, tmp_path / "plus8.ssp")
    nominal = pack_ssp(THESIS / "thesis.ssd", fmus, tmp_path / "thesis.ssp")
    ours = cosim(release_crankcheck, ssp, tmp_path / "ours.csv", "--stop-time", stop)
    ignored = simulate_ssp(str(ssp), stop_time=stop, step_size=STEP)
    plain = simulate_ssp(str(nominal), stop_time=stop, step_size=STEP)
    bound = simulate_ssp(str(ssp), stop_time=stop, step_size=STEP, parameter_set=bindings(ssd))
    ref = "engine.referenceTorque"
    np.testing.assert_array_equal(ignored[ref], plain[ref])
    # With the bindings passed, fmpy's run is crankcheck's up to the zero-start transient (2.).
    m = min(len(bound), int(round(stop / STEP)))
    start = int(round(5.0 / STEP))
    np.testing.assert_allclose(bound[ref][start:m], ours[ref][start + 1 : m + 1], rtol=1e-3)
    # And the bindings matter: at 250 N·m this ECM reads 270 N·m, the nominal one 258 N·m.
    k = int(round(5.0 / STEP))
    assert ours[ref][k + 1] > plain[ref][k] + 0.04 * 250.0


# --- crankcheck cosim against libcosim -----------------------------------------------------------

LIBCOSIM_RECORD = [
    "driver.torqueRequest",
    "engine.trueCrankshaftTorque",
    "engine.referenceTorque",
    "driveline.wheelTorqueLeft",
    "driveline.wheelTorqueRight",
    "driveline.engineSpeed",
    "driveline.oilTemperature",
    "driveline.vehicleSpeed",
    "dvm.crankshaftTorque",
    "dvm.referenceTorqueFiltered",
]


def libcosim_rows(ssp: Path, steps: int) -> dict:
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_ssp_file(str(ssp), step_size=int(round(STEP * 1e9)))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    index = {s.name.decode(): s.index for s in execution.slave_infos()}
    refs = {}
    for name in LIBCOSIM_RECORD:
        component, variable = name.split(".", 1)
        vr = {v.name.decode(): v.reference for v in execution.slave_variables(index[component])}
        refs[name] = (index[component], vr[variable])
    rows = {name: [] for name in LIBCOSIM_RECORD}
    for _ in range(steps):
        assert execution.step(1)
        for name, (slave, vr) in refs.items():
            rows[name].append(observer.last_real_values(slave, [vr])[0])
    return {k: np.array(v) for k, v in rows.items()}


@pytest.mark.parametrize("ssd", ["thesis.ssd", "thesis_ecm_plus8.ssd"])
def test_libcosim_agrees_with_crankcheck_sample_for_sample(release_crankcheck, fmus, tmp_path, ssd):
    """libcosim (libcosimpy) applies the bindings and propagates initial values as crankcheck
    does; its values after step k are crankcheck's row t_k. They agree to the last bits: libcosim
    keeps time in integer nanoseconds, so the driver's ramps are evaluated at times that differ
    from t0 + n·h by rounding."""
    stop = 6.0
    steps = int(round(stop / STEP))
    ssp = pack_ssp(THESIS / ssd, fmus, tmp_path / "system.ssp")
    ours = cosim(release_crankcheck, ssp, tmp_path / "ours.csv", "--stop-time", stop)
    theirs = libcosim_rows(ssp, steps)
    for name, values in theirs.items():
        np.testing.assert_allclose(values, ours[name][1 : steps + 1], rtol=1e-12, atol=1e-12, err_msg=name)
    # The bindings are applied: the +8 % ECM reads 270 N·m at 250 N·m, the nominal one 258 N·m.
    k = int(round(5.0 / STEP))
    expected = 270.0 if "plus8" in ssd else 258.0
    assert abs(theirs["engine.referenceTorque"][k] - expected) < 0.5


def scenario_ssd(tmp_path: Path, scenario: int, start_speed_m_s: float) -> Path:
    """The nominal system with the driver's `scenario` and the car starting at
    `start_speed_m_s`, as the demo's second part runs it."""
    text = (THESIS / "thesis.ssd").read_text()
    seed_connector = '<ssd:Connector name="seed" kind="parameter"><ssc:Integer/></ssd:Connector>'
    seed = '<ssv:Parameter name="seed"><ssv:Integer value="1"/></ssv:Parameter>'
    choice = '<ssv:Parameter name="scenario"><ssv:Integer value="1"/></ssv:Parameter>'
    for part in (seed_connector, seed, choice):
        assert text.count(part) == 1, part
    text = text.replace(choice, choice.replace('value="1"', f'value="{scenario}"'))
    text = text.replace(
        seed_connector,
        seed_connector + '\n<ssd:Connector name="initialVehicleSpeed" kind="parameter"><ssc:Real unit="m/s"/></ssd:Connector>',
    )
    text = text.replace(
        seed, seed + f'\n<ssv:Parameter name="initialVehicleSpeed"><ssv:Real value="{start_speed_m_s}"/></ssv:Parameter>'
    )
    path = tmp_path / f"scenario_{scenario}.ssd"
    path.write_text(text)
    return path


def launch_ssd(tmp_path: Path) -> Path:
    """Scenario 5 (launches from standstill with 1→2→3→4 upshifts, converter open)."""
    return scenario_ssd(tmp_path, 5, 0.0)


# (scenario, start speed [m/s]) of the demo's second part.
SCENARIO_STARTS = [(3, 4.32), (4, 0.0), (5, 0.0), (6, 8.4), (7, 0.0)]


@pytest.mark.parametrize("scenario, start_speed", SCENARIO_STARTS, ids=[f"scenario {s}" for s, _ in SCENARIO_STARTS])
def test_fmpy_and_crankcheck_run_each_scenario_alike(release_crankcheck, fmus, tmp_path, scenario, start_speed):
    """The first 30 s of scenarios 3-7 in fmpy.ssp (bindings passed) and in crankcheck cosim.
    fmpy starts the connected inputs at 0 (the driveline sees gear request 0 for a step, the
    driver a car at rest), so the first seconds differ; from 5 s on the vehicle speeds agree
    within 3 % of the highest and the same gears are engaged."""
    from fmpy.ssp.simulation import simulate_ssp

    stop = 30.0
    ssd = scenario_ssd(tmp_path, scenario, start_speed)
    ssp = pack_ssp(ssd, fmus, tmp_path / "system.ssp")
    ours = cosim(release_crankcheck, ssp, tmp_path / "ours.csv", "--stop-time", stop)
    theirs = simulate_ssp(str(ssp), stop_time=stop, step_size=STEP, parameter_set=bindings(ssd))
    m = min(len(theirs), int(round(stop / STEP)))
    k = int(round(5.0 / STEP))
    v_ours = ours["driveline.vehicleSpeed"][k + 1 : m + 1]
    v_theirs = theirs["driveline.vehicleSpeed"][k:m].astype(float)
    assert np.max(np.abs(v_ours - v_theirs)) < 0.03 * max(1.0, np.max(v_ours)), scenario
    gears_ours = set(ours["driveline.gear"][k + 1 : m + 1].astype(int))
    gears_theirs = set(theirs["driveline.gear"][k:m].astype(int))
    assert gears_ours == gears_theirs, (gears_ours, gears_theirs)


def test_libcosim_and_crankcheck_run_the_launch_alike(release_crankcheck, fmus, tmp_path):
    """Scenario 5's first launch (converter open, 1→2→3 upshifts by the schedule, the torque
    intervention and the brake connected) in libcosim and in crankcheck cosim. Starting from
    standstill with the converter open, the initialization has a loop (the driver's idle
    governor reads the engine speed, the driveline's engine speed at rest follows from the
    engine's torque, which follows the driver's request), and the two masters resolve it
    differently: the first second differs (our engine starts at 110 rad/s, libcosim's at
    86 rad/s). From there the runs agree: the engine speed within 2 % of its range after 3 s,
    the vehicle speed within 0.5 % at 15 s."""
    stop = 15.0
    steps = int(round(stop / STEP))
    ssp = pack_ssp(launch_ssd(tmp_path), fmus, tmp_path / "launch.ssp")
    ours = cosim(release_crankcheck, ssp, tmp_path / "ours.csv", "--stop-time", stop)
    gears = set(ours["driveline.gear"][: steps + 1])
    assert {1.0, 2.0, 3.0} <= gears, gears
    assert np.any(ours["driveline.lockupClosed"] == 0)
    assert np.any(ours["driveline.torqueIntervention"] > 0)
    theirs = libcosim_rows(ssp, steps)
    w_ours, w_theirs = ours["driveline.engineSpeed"][1 : steps + 1], theirs["driveline.engineSpeed"]
    settled = int(round(3.0 / STEP))
    assert np.max(np.abs(w_ours[settled:] - w_theirs[settled:])) < 0.02 * np.max(w_ours)
    v_ours, v_theirs = ours["driveline.vehicleSpeed"][steps], theirs["driveline.vehicleSpeed"][-1]
    assert v_ours > 10.0
    assert abs(v_ours - v_theirs) < 0.005 * v_ours, (v_ours, v_theirs)


# --- the accuracy the demo promises -----------------------------------------------------------

VARIANTS = {
    "nominal": "thesis.ssd",
    "offnominal": "thesis_offnominal.ssd",
    "ecm_plus4": "thesis_ecm_plus4.ssd",
    "ecm_plus8": "thesis_ecm_plus8.ssd",
}


@pytest.fixture(scope="module")
def demo(release_crankcheck, fmus, tmp_path_factory):
    """Every variant, as `cargo xtask demo` runs it: cosim, calibrate on the coast-downs, verify
    with the calibrated residual loss. Returns {variant: (log, processed, verify result)}."""
    results = {}
    for variant, ssd in VARIANTS.items():
        work = tmp_path_factory.mktemp(variant)
        ssp = pack_ssp(THESIS / ssd, fmus, work / "thesis.ssp")
        log = work / "cosim.csv"
        cosim(release_crankcheck, ssp, log, step=DEMO_STEP)
        residual = work / "residual.csv"
        run([release_crankcheck, "calibrate", log, "--vehicle", NOMINATION, "--out", residual])
        vehicle = work / "vehicle.toml"
        text = NOMINATION.read_text()
        for table in ("gearbox_loss", "oil_pump_loss", "converter"):
            text = text.replace(f'"../vehicle/{table}.csv"', f'"{ROOT / "examples" / "vehicle" / table}.csv"')
        text = text.replace('"../vehicle/residual_loss.csv"', f'"{residual}"')
        vehicle.write_text(text)
        out = work / "verify"
        verdict = run([release_crankcheck, "verify", log, "--vehicle", vehicle, "--out", out, "--no-plots"], expect=(0, 1))
        results[variant] = (read_csv(log), read_csv(out / "processed.csv"), verdict)
    return results


def plateau_figures(log: dict, processed: dict) -> list[dict]:
    """Per scenario plateau: the evaluated samples where the filtered true torque is within
    ±1 % of the requested level (the engine delivers the plateau), with the errors of the
    processed torque against the truth and against the ECM's filtered reference.

    At least 0.5 s of samples per plateau: the scenario is timed for the nominal car, and the
    off-nominal car (more loss and inertia) coasts down further, so its 350 N·m plateau starts
    late and is short (under 1 s)."""
    np.testing.assert_array_equal(log["time"], processed["time"])
    sos = signal.butter(2, 1.0, fs=1.0 / DEMO_STEP, output="sos")
    truth = signal.sosfiltfilt(sos, log["engine.trueCrankshaftTorque"])
    crank = processed["crankshaftTorque"]
    ref = processed["referenceTorqueFiltered"]
    valid = processed["evaluationValid"] != 0
    t = log["time"]
    figures = []
    for level, start, end in PLATEAUS:
        k = valid & (t >= start) & (t < end) & (np.abs(truth - level) <= 0.01 * level)
        assert k.sum() >= round(0.5 / DEMO_STEP), f"{level} N·m: only {k.sum()} evaluated plateau samples"
        figures.append(
            {
                "level": level,
                "mean_vs_truth": np.mean(crank[k] - truth[k]) / level,
                "rms_vs_truth": np.sqrt(np.mean((crank[k] - truth[k]) ** 2)) / level,
                "ecm_reported": (np.mean(ref[k]) - np.mean(crank[k])) / np.mean(crank[k]),
            }
        )
    return figures


def reported_delay_ms(verdict: subprocess.CompletedProcess) -> float:
    match = re.search(r"delay of the reference: (-?[0-9.]+) ms", verdict.stdout)
    assert match, verdict.stdout
    return float(match.group(1))


def test_nominal_car_within_one_percent_mean_and_one_and_a_half_percent_rms(demo):
    # The DVM's tables are what the rig measured from the car (+2 % + 0.2 N·m rig bias, noise)
    # and it takes the final drive's efficiency as constant: its error against this car's truth
    # is a few tenths of a per cent (measured: +0.4 to +0.5 %).
    log, processed, verdict = demo["nominal"]
    for f in plateau_figures(log, processed):
        assert abs(f["mean_vs_truth"]) <= 0.01, f
        assert f["rms_vs_truth"] <= 0.015, f
    # The ECM as shipped (+2 %, +3 N·m below the VVT point) stays inside the band ±5 %, at least
    # ±5 N·m, at every plateau, the 20 and 60 N·m cruise plateaus included.
    assert verdict.returncode == 0, verdict.stdout
    assert re.search(r"PASS: 0 of \d+ plateaus outside ±5\.0 % of the reference, at least ±5\.0 N·m", verdict.stdout), verdict.stdout


def test_cruise_plateaus_judged_against_the_absolute_floor(demo):
    # The low cruise plateaus (≈ 23 and 64 N·m) deviate by 3–4.3 N·m: more than ±5 % of their
    # level, less than the 5 N·m floor; each is listed and passes.
    _, _, verdict = demo["nominal"]
    rows = [
        line.split()
        for line in verdict.stdout.split("plateaus, reference advanced")[0].splitlines()
        if re.match(r"^\d+\s+-?[0-9.]+\s", line)
    ]
    low = [r for r in rows if 0.0 < float(r[1]) < 100.0]
    assert low, verdict.stdout
    for r in low:
        level, mean_dev = float(r[1]), float(r[4])
        assert 0.05 * level < abs(mean_dev) <= 5.0, r
        assert r[-1] == "pass", r


def test_off_nominal_car_within_two_percent_after_calibration(demo):
    log, processed, _ = demo["offnominal"]
    for f in plateau_figures(log, processed):
        assert abs(f["mean_vs_truth"]) <= 0.02, f


def test_ecm_four_percent_high_is_reported_and_passes(demo):
    log, processed, verdict = demo["ecm_plus4"]
    # ±1 %: the DVM's own error against the truth (a few tenths of a per cent) is in its reading.
    for f in plateau_figures(log, processed):
        assert abs(f["ecm_reported"] - 0.04) <= 0.01, f
    assert verdict.returncode == 0, verdict.stdout


def test_ecm_eight_percent_high_fails(demo):
    log, processed, verdict = demo["ecm_plus8"]
    assert verdict.returncode == 1, verdict.stdout
    assert "FAIL" in verdict.stdout
    for f in plateau_figures(log, processed):
        assert f["ecm_reported"] > 0.05, f


def true_delay_ms(log: dict, processed: dict) -> float:
    """The delay of the ECM's filtered signal against the filtered true torque, here in numpy:
    the first differences on the longest evaluated stretch, their normalized cross-correlation
    over ±0.5 s, the peak refined by a parabola through its neighbours."""
    sos = signal.butter(2, 1.0, fs=1.0 / DEMO_STEP, output="sos")
    truth = signal.sosfiltfilt(sos, log["engine.trueCrankshaftTorque"])
    ref = processed["referenceTorqueFiltered"]
    valid = np.concatenate([[False], processed["evaluationValid"] != 0, [False]])
    edges = np.flatnonzero(np.diff(valid.astype(int)))
    starts, ends = edges[::2], edges[1::2]
    k = int(np.argmax(ends - starts))
    a = np.diff(ref[starts[k] : ends[k]])
    b = np.diff(truth[starts[k] : ends[k]])
    a, b = a - a.mean(), b - b.mean()
    m = int(round(0.5 / DEMO_STEP))
    y = b[m : len(b) - m]
    r = np.array([np.dot(a[m + lag : m + lag + len(y)], y) for lag in range(-m, m + 1)])
    r /= np.linalg.norm(y) * np.array([np.linalg.norm(a[m + lag : m + lag + len(y)]) for lag in range(-m, m + 1)])
    p = int(np.argmax(r))
    assert 0 < p < len(r) - 1, "the delay is at the search limit"
    delta = 0.5 * (r[p - 1] - r[p + 1]) / (r[p - 1] - 2 * r[p] + r[p + 1])
    return 1000.0 * (p - m + delta) * DEMO_STEP


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_can_delay_estimated_within_5_ms(demo, variant):
    """The DVM finds the delay the ECM's signal has against the truth. That is not
    ecm.canDelay (30 ms): the ECM models the torque build-up with its own, shorter time
    constant, so in transients its signal leads."""
    log, processed, verdict = demo[variant]
    truth = true_delay_ms(log, processed)
    assert abs(truth - 1000.0 * CAN_DELAY_S) > 5.0  # the model lag shows
    assert abs(reported_delay_ms(verdict) - truth) <= 5.0, (truth, verdict.stdout)


def test_variants_differ_from_the_nominal_system_only_in_their_bindings():
    def without_comments(path):
        root = ET.parse(path).getroot()
        params = {}
        for component in root.iterfind(".//ssd:Component", NS):
            for p in component.iterfind(".//ssv:Parameter", NS):
                params[f"{component.get('name')}.{p.get('name')}"] = list(p)[0].get("value")
        for p in root.iterfind(".//ssv:Parameter", NS):
            list(p)[0].set("value", "")
        root.find("ssd:System", NS).set("description", "")
        return ET.tostring(root), params

    base, nominal = without_comments(THESIS / "thesis.ssd")
    expected = {
        "thesis_offnominal.ssd": {
            "driveline.truth.gearboxLossScale": "1.25",
            "driveline.truth.oilPumpLossScale": "1.25",
            "driveline.truth.inertiaScale": "1.1",
            "driveline.accessoryTorque": "5",
        },
        "thesis_ecm_plus4.ssd": {"engine.ecm.gainError": "0.04", "engine.ecm.vvtStep": "0"},
        "thesis_ecm_plus8.ssd": {"engine.ecm.gainError": "0.08", "engine.ecm.vvtStep": "0"},
    }
    for ssd, changes in expected.items():
        structure, params = without_comments(THESIS / ssd)
        assert structure == base, ssd
        assert {k: v for k, v in params.items() if nominal[k] != v} == changes, ssd
