#!/usr/bin/env python3
"""Reference vectors for the causal filter under a changing sample step, with numpy/scipy.

Run from the repository root with the project's venv (scipy 1.16.3, numpy 2.3.5):

    .venv/bin/python tests/vectors/generate_step_filter_vectors.py

It writes ``step_filter.csv`` beside this script: a seeded sequence of 600 sample times
(runs of 10, 5 and 20 ms steps, single 1 us steps, and steps drawn log-uniformly from 1 us
to 2 s, some beyond the 1 Hz filter's Nyquist limit), a test signal ``x`` at those times,
and per case ``o{order}_fc{cutoff}``:

* ``y_<case>``     -- the Butterworth low-pass of ``x`` for the actual step of each sample;
* ``dydt_<case>``  -- its backward difference ``(y_k - y_{k-1}) / h_k``, 0 at sample 0.

The filter is written here from its definition, not from the Rust code: the analog
prototype is scipy's (``buttap`` -> ``zpk2ss``, one state-space for the whole filter, in
scipy's coordinates), its continuous state ``x`` starts in the steady state of ``x_0``, and
each sample advances it by the trapezoidal rule in the prototype's normalized time with the
step pre-warped at the cutoff:

    T = tan(min(pi * fc * h, 0.9 * pi / 2))
    (I - T A) x_{k+1} = (I + T A) x_k + T B (u_k + u_{k+1}),   y = C x + D u

For a constant step this is the bilinear transform of ``scipy.signal.butter(order, fc,
fs=1/h)``; the script checks that against ``butter`` + ``sosfilt`` (from ``sosfilt_zi *
x_0``) before writing anything. Numbers are written with 17 significant digits, so they
round-trip exactly; the steps are the differences of the written times.
"""

import csv
import os

import numpy as np
from scipy import signal

HERE = os.path.dirname(os.path.abspath(__file__))
N = 600
CASES = [(1, 1.0), (2, 1.0), (3, 1.0), (4, 1.0), (6, 1.0), (2, 5.0), (5, 0.3)]
PREWARP_LIMIT = 0.9


def fmt(v):
    return f"{float(v):.17g}"


def step_sequence(rng):
    """Runs of common steps, isolated 1 us steps and log-uniform random steps."""
    steps = []
    while len(steps) < N - 1:
        kind = rng.integers(0, 4)
        if kind == 0:
            steps += [float(rng.choice([0.01, 0.005, 0.02]))] * int(rng.integers(5, 40))
        elif kind == 1:
            steps.append(1e-6)
        else:
            steps += list(10.0 ** rng.uniform(-6.0, np.log10(2.0), int(rng.integers(1, 8))))
    return np.array(steps[: N - 1])


def times(rng):
    t = np.concatenate([[0.0], np.cumsum(step_sequence(rng))])
    # The written times, parsed back: the steps are their differences.
    return np.array([float(fmt(v)) for v in t])


def test_signal(t, rng):
    return (
        50.0
        + 20.0 * np.sin(2 * np.pi * 0.4 * t)
        + 5.0 * np.sin(2 * np.pi * 3.0 * t)
        + 30.0 * (t > 2.0)
        + rng.normal(0.0, 1.0, t.size)
    )


def filter_steps(order, fc, u, steps):
    """The trapezoidal rule on scipy's prototype state-space, pre-warped per step."""
    z, p, k = signal.buttap(order)
    a, b, c, d = signal.zpk2ss(z, p, k)
    b = b[:, 0]
    eye = np.eye(a.shape[0])
    x = -np.linalg.solve(a, b) * u[0]
    y = [c @ x + d[0, 0] * u[0]]
    limit = 0.5 * np.pi * PREWARP_LIMIT
    for i, h in enumerate(steps):
        tt = np.tan(min(np.pi * fc * h, limit))
        x = np.linalg.solve(eye - tt * a, (eye + tt * a) @ x + tt * b * (u[i] + u[i + 1]))
        y.append(c @ x + d[0, 0] * u[i + 1])
    return np.array(y).ravel()


def backward_difference(y, steps):
    return np.concatenate([[0.0], np.diff(y) / steps])


def check_constant_step_is_butter_sosfilt(u):
    """At a constant step the filter is butter + sosfilt at that rate."""
    for order, fc in CASES:
        for fs in (100.0, 1000.0):
            sos = signal.butter(order, fc, fs=fs, output="sos")
            ref = signal.sosfilt(sos, u, zi=signal.sosfilt_zi(sos) * u[0])[0]
            got = filter_steps(order, fc, u, np.full(u.size - 1, 1.0 / fs))
            err = np.max(np.abs(got - ref)) / np.max(np.abs(ref))
            # sosfilt itself rounds to ~5e-11 here at 0.3 Hz and 1000 Hz (poles near z = 1).
            assert err < 1e-9, (order, fc, fs, err)


def main():
    rng = np.random.default_rng(20141)
    t = times(rng)
    steps = np.diff(t)
    assert np.all(steps > 0.0)
    x = test_signal(t, rng)
    check_constant_step_is_butter_sosfilt(x)
    columns = {"t": t, "x": x}
    for order, fc in CASES:
        name = f"o{order}_fc{fc:g}"
        y = filter_steps(order, fc, x, steps)
        columns[f"y_{name}"] = y
        columns[f"dydt_{name}"] = backward_difference(y, steps)
    with open(os.path.join(HERE, "step_filter.csv"), "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(columns.keys())
        for row in zip(*columns.values()):
            w.writerow(fmt(v) for v in row)


if __name__ == "__main__":
    main()
