"""A model that ends the run itself: `crankcheck cosim` against `fmpy.simulate_fmu`.

The FMU is the C fixture `crates/fmi2-import/tests/fixtures/stair.c` (interface `stair.xml`),
which ends its run as the Modelica Reference FMU `Stair` does: the step reaching t = 9 s returns
fmi2Discard and fmi2Terminated is then true. fmpy then records the outputs once more at
fmi2LastSuccessfulTime and ends normally; crankcheck must give the same rows, exit 0, and mark
that last row with status 2 (fmi2Discard).

Run from the repository root: `.venv/bin/python -m pytest tests/test_cosim_stair.py`.
"""

import csv
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu

from conftest import ROOT, target_dir

FIXTURES = ROOT / "crates" / "fmi2-import" / "tests" / "fixtures"


@pytest.fixture(scope="module")
def crankcheck() -> Path:
    """The debug `crankcheck` binary, built (or found up to date) by cargo right here."""
    build = subprocess.run(
        ["cargo", "build", "--quiet", "--bin", "crankcheck"], cwd=ROOT, capture_output=True, text=True
    )
    if build.returncode != 0:
        pytest.fail(f"building crankcheck failed:\n{build.stderr}")
    exe = target_dir() / "debug" / "crankcheck"
    assert exe.is_file()
    return exe


@pytest.fixture(scope="module")
def stair_fmu(tmp_path_factory) -> Path:
    """Stair.fmu compiled from the fixture with gcc."""
    work = tmp_path_factory.mktemp("stair")
    library = work / "Stair.so"
    subprocess.run(
        ["gcc", "-shared", "-fPIC", "-O1", "-Wall", "-o", str(library), str(FIXTURES / "stair.c"), "-lm"],
        check=True,
    )
    fmu = work / "Stair.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        z.write(FIXTURES / "stair.xml", "modelDescription.xml")
        z.write(library, "binaries/linux64/Stair.so")
    return fmu


def test_a_terminating_model_gives_fmpys_rows(crankcheck, stair_fmu, tmp_path):
    reference = simulate_fmu(str(stair_fmu), output=["counter"])
    out = tmp_path / "out.csv"
    proc = subprocess.run(
        [str(crankcheck), "cosim", str(stair_fmu), "--record", "counter", "--quiet", "--output", str(out)],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
    assert 'component "Stair" ended the run' in proc.stdout, proc.stdout
    with out.open(newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["time", "Stair.counter", "status"]
    time = np.array([float(r[0]) for r in rows[1:]])
    counter = np.array([int(r[1]) for r in rows[1:]])
    status = [r[2] for r in rows[1:]]
    # The same samples as fmpy: 0, 0.2, …, 8.8 s, then the forced sample at 9 s.
    assert len(time) == len(reference)
    np.testing.assert_allclose(time, reference["time"], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(counter, reference["counter"])
    assert counter[-1] == 10
    assert status == ["0"] * (len(status) - 1) + ["2"]
