#!/usr/bin/env python3
"""Reference vectors for the signal-processing tests, computed with scipy and numpy.

Run from the repository root with the project's venv (scipy 1.16.3, numpy 2.3.5):

    .venv/bin/python tests/vectors/generate_filter_vectors.py

It writes, beside this script:

* ``signal.csv``      -- the deterministic test signal ``x`` (500 samples): offset, three
                         sines (0.7, 7 and 23 Hz), two steps and seeded Gaussian noise.
                         The Rust tests read ``x`` from here, so they never depend on
                         numpy's random generator.
* ``butter_sos.csv``  -- ``scipy.signal.butter(order, cutoff_hz, btype='low',
                         fs=sample_rate_hz, output='sos')`` per case and section, with
                         ``scipy.signal.sosfilt_zi`` of that section (zi0, zi1).
* ``sosfilt.csv``     -- ``sosfilt(sos, x, zi=sosfilt_zi(sos) * x[0])[0]``, one column per case.
* ``sosfiltfilt.csv`` -- ``sosfiltfilt(sos, x)`` (default arguments), one column per case.
* ``gradient.csv``    -- ``numpy.gradient(y, t)`` for a uniform and a non-uniform ``t``.
* ``spectrum.csv``    -- single-sided amplitude spectrum of ``x`` at 100 Hz with numpy's
                         ``rfft``: ``c_k * |rfft((x - mean(x)) * w)| / sum(w)``, ``c_k = 2``
                         except at 0 Hz and the Nyquist bin, for the rectangular window and
                         the periodic Hann window ``scipy.signal.get_window('hann', N)``.

Cases: orders 1..6 x cutoffs 0.5, 1, 5, 20 Hz at 100 Hz, and orders 1..6 x cutoffs
2, 150 Hz at 1000 Hz. A case is named ``o{order}_fs{fs}_fc{cutoff}``.
Numbers are written with 17 significant digits, so they round-trip exactly.
"""

import csv
import os

import numpy as np
from scipy import signal

HERE = os.path.dirname(os.path.abspath(__file__))
N = 500
FS_MAIN = 100.0


def fmt(v):
    return f"{float(v):.17g}"


def test_signal():
    rng = np.random.default_rng(20140)
    t = np.arange(N) / FS_MAIN
    x = (
        10.0
        + 3.0 * np.sin(2 * np.pi * 0.7 * t)
        + 1.5 * np.sin(2 * np.pi * 7.0 * t + 0.3)
        + 0.8 * np.sin(2 * np.pi * 23.0 * t)
        + 4.0 * (t >= 1.5)
        - 6.0 * (t >= 3.2)
        + rng.normal(0.0, 0.5, N)
    )
    return x


def cases():
    for fs, cutoffs in ((100.0, (0.5, 1.0, 5.0, 20.0)), (1000.0, (2.0, 150.0))):
        for order in range(1, 7):
            for fc in cutoffs:
                yield order, fs, fc


def name(order, fs, fc):
    return f"o{order}_fs{fmt(fs)}_fc{fmt(fc)}"


def write_columns(path, columns):
    names = list(columns)
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(names)
        for i in range(len(columns[names[0]])):
            w.writerow([fmt(columns[n][i]) for n in names])


def main():
    x = test_signal()
    write_columns(os.path.join(HERE, "signal.csv"), {"x": x})

    causal = {}
    zero_phase = {}
    with open(os.path.join(HERE, "butter_sos.csv"), "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["order", "sample_rate_hz", "cutoff_hz", "section",
                    "b0", "b1", "b2", "a0", "a1", "a2", "zi0", "zi1"])
        for order, fs, fc in cases():
            sos = signal.butter(order, fc, btype="low", fs=fs, output="sos")
            zi = signal.sosfilt_zi(sos)
            for s in range(sos.shape[0]):
                w.writerow([order, fmt(fs), fmt(fc), s]
                           + [fmt(v) for v in sos[s]] + [fmt(v) for v in zi[s]])
            y, _ = signal.sosfilt(sos, x, zi=zi * x[0])
            causal[name(order, fs, fc)] = y
            zero_phase[name(order, fs, fc)] = signal.sosfiltfilt(sos, x)
    write_columns(os.path.join(HERE, "sosfilt.csv"), causal)
    write_columns(os.path.join(HERE, "sosfiltfilt.csv"), zero_phase)

    # numpy.gradient: a smooth signal on a uniform grid and on a jittered, non-uniform one.
    rng = np.random.default_rng(7)
    n = 200
    t_uniform = np.arange(n) * 0.01
    t_nonuniform = np.cumsum(rng.uniform(0.005, 0.015, n))
    y_uniform = 100.0 * np.sin(2 * np.pi * 1.3 * t_uniform) + 5.0 * t_uniform**2
    y_nonuniform = 100.0 * np.sin(2 * np.pi * 1.3 * t_nonuniform) + 5.0 * t_nonuniform**2
    write_columns(os.path.join(HERE, "gradient.csv"), {
        "t_uniform": t_uniform,
        "y_uniform": y_uniform,
        "gradient_uniform": np.gradient(y_uniform, t_uniform),
        "t_nonuniform": t_nonuniform,
        "y_nonuniform": y_nonuniform,
        "gradient_nonuniform": np.gradient(y_nonuniform, t_nonuniform),
    })

    # Amplitude spectra of the test signal.
    freq = np.fft.rfftfreq(N, d=1.0 / FS_MAIN)
    spectra = {"frequency_hz": freq}
    for label, w in (("rectangular", np.ones(N)), ("hann", signal.get_window("hann", N))):
        c = np.full(freq.size, 2.0)
        c[0] = 1.0
        if N % 2 == 0:
            c[-1] = 1.0
        spectra[f"amplitude_{label}"] = c * np.abs(np.fft.rfft((x - x.mean()) * w)) / w.sum()
    write_columns(os.path.join(HERE, "spectrum.csv"), spectra)


if __name__ == "__main__":
    main()
