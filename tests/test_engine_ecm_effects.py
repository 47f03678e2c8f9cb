"""The EngineEcm FMU's ECM errors through fmpy, against numpy and hand values:

* the ECM's own model lag (`ecm.modelTimeConstant`): the reference is the first-order response
  with that time constant to the target the truth's lag reveals (numpy reconstructs it);
* the friction-model error: `referenceTorque − trueCrankshaftTorque = e0 + slope·engineSpeed`
  fired and in fuel cut;
* the spark intervention: a 80 N·m request takes `80·(1 − e^(−t/20 ms))` off the truth and
  `1.15×` that off the reference;
* the CAN resolution: every reference value is on the 0.5 N·m grid, within 0.25 N·m of the
  unquantized one.

Inputs are `fmus/EngineEcm/EngineEcm_in.csv` (scenario 1, 0–20 s, h = 0.01 s) or built here.
Run from the repository root: `.venv/bin/python -m pytest tests/test_engine_ecm_effects.py`.
"""

import numpy as np
from fmpy import simulate_fmu
from fmpy.util import read_csv

from conftest import ROOT, packaged_fmu

STEP = 0.01
INPUTS = ROOT / "fmus" / "EngineEcm" / "EngineEcm_in.csv"
# No gain error, VVT step, delay, model lag or quantization: each test switches on its effect.
PLAIN = {
    "ecm.gainError": 0.0,
    "ecm.vvtStep": 0.0,
    "ecm.canDelay": 0.0,
    "ecm.modelTimeConstant": 0.0,
    "ecm.canResolution": 0.0,
}


def run(start_values: dict, inputs=None, stop: float = 20.0) -> np.ndarray:
    return simulate_fmu(
        str(packaged_fmu("EngineEcm")),
        start_time=0.0,
        stop_time=stop,
        output_interval=STEP,
        input=read_csv(str(INPUTS)) if inputs is None else inputs,
        start_values=start_values,
    )


def test_the_model_lag_is_a_first_order_response_to_the_revealed_target():
    result = run({**PLAIN, "ecm.modelTimeConstant": 0.06})
    truth = result["trueCrankshaftTorque"]
    ref = result["referenceTorque"]
    a = np.exp(-STEP / 0.1)
    b = np.exp(-STEP / 0.06)
    # τ_k = τ*_k + (τ_(k−1) − τ*_k)·a  ⇒  τ*_k = (τ_k − a·τ_(k−1))/(1 − a).
    target = (truth[1:] - a * truth[:-1]) / (1.0 - a)
    expected = np.empty_like(ref)
    expected[0] = truth[0]
    for k, t in enumerate(target, start=1):
        expected[k] = t + (expected[k - 1] - t) * b
    np.testing.assert_allclose(ref, expected, rtol=0, atol=1e-9 * np.max(np.abs(truth)))
    # The reference leads: during the tip-in to the 250 N·m plateau it is ahead of the truth.
    rising = np.diff(truth, prepend=truth[0]) > 1.0
    assert rising.sum() > 10
    assert np.all(ref[rising] > truth[rising])
    assert np.max(ref - truth) > 10.0  # 18.1 N·m on the scenario-1 tip-in


def test_the_friction_error_shows_fired_and_in_fuel_cut():
    e0, slope = 3.0, 0.02
    result = run({**PLAIN, "ecm.frictionError": e0, "ecm.frictionErrorSlope": slope})
    speed = read_csv(str(INPUTS))["engineSpeed"]
    request = read_csv(str(INPUTS))["torqueRequest"]
    # Sample k uses the speed held over the step ending at t_k: row k − 1 (row 0 at t_0).
    held = np.concatenate([[speed[0]], speed[:-1]])
    held_request = np.concatenate([[request[0]], request[:-1]])
    error = result["referenceTorque"] - result["trueCrankshaftTorque"]
    np.testing.assert_allclose(error, e0 + slope * held, rtol=0, atol=1e-9)
    assert (held_request <= 0).sum() > 100 and (held_request > 0).sum() > 100


def test_an_intervention_step_by_hand():
    time = np.array([0.0, 0.095, 0.1, 1.0])
    inputs = np.array(
        [(t, 200.0, 2000 * np.pi / 30, 0.0 if t < 0.1 else 80.0) for t in time],
        dtype=[("time", float), ("torqueRequest", float), ("engineSpeed", float), ("torqueIntervention", float)],
    )
    result = run(PLAIN, inputs=inputs, stop=0.5)
    t = result["time"]
    j = np.round((t - 0.1) / STEP)
    delta = np.where(j > 0, 80.0 * (1.0 - np.exp(-np.maximum(j, 0) * STEP / 0.02)), 0.0)
    np.testing.assert_allclose(result["trueCrankshaftTorque"], 200.0 - delta, rtol=0, atol=1e-9)
    np.testing.assert_allclose(result["referenceTorque"], 200.0 - 1.15 * delta, rtol=0, atol=1e-9)
    # After one spark time constant: 200 − 80·(1 − e^(−1)) = 149.43 N·m.
    k = int(np.argmin(np.abs(t - 0.12)))
    assert abs(result["trueCrankshaftTorque"][k] - 149.4304) < 1e-3


def test_the_reference_is_on_the_can_grid():
    quantized = run({"ecm.modelTimeConstant": 0.0})
    exact = run({"ecm.modelTimeConstant": 0.0, "ecm.canResolution": 0.0})
    ref = quantized["referenceTorque"]
    np.testing.assert_array_equal(ref, np.round(ref / 0.5) * 0.5)
    error = np.abs(ref - exact["referenceTorque"])
    assert error.max() <= 0.25 + 1e-9
    assert error.max() > 0.2  # the error fills its bound
    assert np.array_equal(quantized["trueCrankshaftTorque"], exact["trueCrankshaftTorque"])
