"""The Windows builds under Wine, compared with the Linux builds on the same inputs.

* Every FMU's `binaries/win64/<id>.dll` is loaded by `tests/wine/harness.c` built with mingw-w64
  (LoadLibrary/GetProcAddress) and run under Wine with a `file:///Z:/…/resources` location; the
  same harness source built with gcc (dlopen) runs `binaries/linux64/<id>.so`. Both print every
  output of every step as IEEE 754 bits, and a state taken mid-run, restored with
  fmi2SetFMUstate and with fmi2DeSerializeFMUstate, must continue exactly as the run did.
* `wine crankcheck.exe cosim` on the demo system `examples/thesis/thesis.ssd` writes the same
  CSV as `crankcheck cosim` on Linux.

Wine 8 has no `bcryptprimitives.dll` (Rust's standard library imports `ProcessPrng` from it);
`tests/wine/bcryptprimitives.c` is built here into a stand-in that only these tests use.

Without Wine or mingw-w64 the tests are skipped with a SKIPPED reason; with CI=true that is a
failure. `cargo xtask test` builds `crankcheck.exe` (`cargo xtask windows`) before pytest.
"""

import csv
import os
import shutil
import struct
import subprocess
import time
import zipfile
from pathlib import Path
from urllib.parse import quote

import numpy as np
import pytest

from conftest import DVM, ROOT, drive_and_coast_signal, expected_fmus, packaged_fmu, target_dir

WINE_DIR = ROOT / "tests" / "wine"
MINGW_GCC = "x86_64-w64-mingw32-gcc"
WINDOWS_TARGET = "x86_64-pc-windows-gnu"
# Relative difference allowed between the platforms where the bits differ (the C libraries'
# elementary functions may round differently in the last place).
RELATIVE_BOUND = 1e-12
STEP_S = 0.01


def _missing_tools() -> list[str]:
    return [tool for tool in ("wine", MINGW_GCC, "gcc") if shutil.which(tool) is None]


@pytest.fixture(scope="session")
def tools():
    missing = _missing_tools()
    if missing:
        message = (
            f"the Windows tests under Wine did not run: {', '.join(missing)} not installed "
            "(apt-get install wine wine64 gcc-mingw-w64-x86-64)"
        )
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(f"CI=true: {message}")
        pytest.skip(message)


def _compile(args: list[str]) -> None:
    result = subprocess.run(args, capture_output=True, text=True)
    if result.returncode != 0:
        pytest.fail(f"{' '.join(args)} failed:\n{result.stderr}")


@pytest.fixture(scope="session")
def wine(tools, tmp_path_factory):
    """`run(args) -> CompletedProcess` under Wine in a fresh prefix, with the
    bcryptprimitives stand-in on WINEPATH."""
    work = tmp_path_factory.mktemp("wine")
    shim_dir = work / "shim"
    shim_dir.mkdir()
    _compile([MINGW_GCC, "-O2", "-Wall", "-Wextra", "-Werror", "-shared", "-o",
              str(shim_dir / "bcryptprimitives.dll"), str(WINE_DIR / "bcryptprimitives.c"), "-ladvapi32"])
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    env.update(
        WINEPREFIX=str(work / "prefix"),
        WINEDEBUG="-all",
        WINEDLLOVERRIDES="mscoree,mshtml=",
        WINEPATH=windows_path(shim_dir),
    )
    started = time.monotonic()
    boot = subprocess.run(["wine", "wineboot", "--init"], env=env, capture_output=True, text=True)
    if boot.returncode != 0:
        pytest.fail(f"wineboot failed:\n{boot.stderr}")
    print(f"wine prefix created in {time.monotonic() - started:.1f} s")

    def run(args: list[str], **kwargs) -> subprocess.CompletedProcess:
        return subprocess.run(["wine", *args], env=env, capture_output=True, text=True, **kwargs)

    return run


@pytest.fixture(scope="session")
def harnesses(tools, tmp_path_factory) -> dict:
    work = tmp_path_factory.mktemp("harness")
    source = str(WINE_DIR / "harness.c")
    native, windows = work / "harness", work / "harness.exe"
    _compile(["gcc", "-std=c11", "-O2", "-Wall", "-Wextra", "-Werror", "-o", str(native), source, "-ldl"])
    _compile([MINGW_GCC, "-std=c11", "-O2", "-Wall", "-Wextra", "-Werror", "-o", str(windows), source])
    return {"linux64": native, "win64": windows}


def windows_path(path: Path) -> str:
    """The path as Wine's drive Z: (the Unix root) shows it to a Windows program."""
    return "Z:" + str(path).replace("/", "\\")


def windows_uri(path: Path) -> str:
    """`file:///Z:/…` with the path percent-encoded, as a Windows importer writes it."""
    return "file:///Z:" + quote(str(path))


def real_bits(value: float) -> str:
    return f"{struct.unpack('<Q', struct.pack('<d', float(value)))[0]:016x}"


def bits_real(text: str) -> float:
    return struct.unpack("<d", struct.pack("<Q", int(text, 16)))[0]


TYPE_CODES = {"Real": "r", "Integer": "i", "Boolean": "b"}


def plan_value(code: str, value) -> str:
    return real_bits(value) if code == "r" else str(int(value))


def unpack(name: str, into: Path) -> Path:
    """The FMU unpacked into a folder whose name has a space and a non-ASCII letter (so the
    resource URI carries percent escapes); checks that both platforms' binaries are there."""
    folder = into / f"unpacked {name} é"
    with zipfile.ZipFile(packaged_fmu(name)) as archive:
        names = set(archive.namelist())
        for binary in (f"binaries/linux64/{name}.so", f"binaries/win64/{name}.dll"):
            assert binary in names, f"{name}.fmu has no {binary}: run `cargo xtask fmus` with mingw-w64 installed"
        archive.extractall(folder)
    return folder


def inputs_of(name: str, variables: list) -> tuple[list, np.ndarray]:
    """The input variables and one row of values per step: the DVM on a drive-and-coast signal,
    the plant FMUs on their reference inputs, the driver scenario (no inputs) for 6 s."""
    if name == DVM:
        signal = drive_and_coast_signal(h=STEP_S, duration=6.0)
        columns = {n: signal[n] for n in signal.dtype.names}
        steps = len(signal)
    else:
        path = ROOT / "fmus" / name / f"{name}_in.csv"
        if path.is_file():
            with open(path, newline="") as f:
                rows = list(csv.DictReader(f))
            columns = {key: np.array([float(r[key]) for r in rows]) for key in rows[0]}
            steps = len(rows)
        else:
            columns, steps = {}, 600
    inputs = [v for v in variables if v.causality == "input"]
    # An input the reference run does not drive (the DriverScenario's closed-loop inputs) is
    # held at its start value.
    for v in inputs:
        if v.name not in columns:
            assert v.start is not None, f"{name}: no input values and no start value for {v.name}"
            start = {"true": 1.0, "false": 0.0}.get(str(v.start).lower(), v.start)
            columns[v.name] = np.full(steps, float(start))
    rows = np.column_stack([columns[v.name] for v in inputs]) if inputs else np.zeros((steps, 0))
    return inputs, rows


def write_plan(path: Path, guid: str, location: str, inputs: list, outputs: list,
               rows: np.ndarray, snapshot: int) -> None:
    lines = [
        f"guid {guid}",
        f"resources {location}",
        f"start {real_bits(0.0)} step {real_bits(STEP_S)}",
        f"steps {len(rows)} snapshot {snapshot}",
        "parameters 0",
        f"inputs {len(inputs)}",
        *(f"{TYPE_CODES[v.type]} {v.valueReference}" for v in inputs),
        f"outputs {len(outputs)}",
        *(f"{TYPE_CODES[v.type]} {v.valueReference}" for v in outputs),
        "rows",
    ]
    codes = [TYPE_CODES[v.type] for v in inputs]
    for row in rows:
        lines.append(" ".join(plan_value(c, x) for c, x in zip(codes, row)))
    path.write_text("\n".join(lines) + "\n")


def parse_run(stdout: str) -> dict:
    """{'platform': line, 'serialized': (size, hash), 'P'/'R'/'D': {step: [tokens]}}."""
    run = {"P": {}, "R": {}, "D": {}}
    for line in stdout.splitlines():
        tokens = line.split()
        if tokens[0] in run:
            run[tokens[0]][int(tokens[1])] = tokens[2:]
        elif tokens[0] == "platform":
            run["platform"] = line
        elif tokens[0] == "serialized":
            run["serialized"] = (int(tokens[1]), tokens[2])
    assert stdout.rstrip().endswith("end"), f"the harness did not finish:\n{stdout[-2000:]}"
    return run


def run_both(name: str, tmp_path: Path, wine, harnesses) -> tuple[dict, dict, list]:
    """Runs the FMU's .so natively and its .dll under Wine on the same plan."""
    from fmpy import read_model_description

    folder = unpack(name, tmp_path)
    md = read_model_description(str(folder))
    variables = md.modelVariables
    inputs, rows = inputs_of(name, variables)
    outputs = [v for v in variables if v.causality == "output"]
    assert outputs, f"{name} has no outputs"
    snapshot = len(rows) // 2
    resources = folder / "resources"
    linux_plan, windows_plan = tmp_path / "linux.plan", tmp_path / "windows.plan"
    write_plan(linux_plan, md.guid, resources.as_uri(), inputs, outputs, rows, snapshot)
    write_plan(windows_plan, md.guid, windows_uri(resources), inputs, outputs, rows, snapshot)
    linux = subprocess.run([str(harnesses["linux64"]), str(folder / "binaries" / "linux64" / f"{name}.so"),
                            str(linux_plan)], capture_output=True, text=True)
    assert linux.returncode == 0, f"{name} on Linux:\n{linux.stderr}"
    started = time.monotonic()
    windows = wine([windows_path(harnesses["win64"]),
                    windows_path(folder / "binaries" / "win64" / f"{name}.dll"), windows_path(windows_plan)])
    assert windows.returncode == 0, f"{name} under Wine:\n{windows.stderr}"
    print(f"{name}: {len(rows)} steps under Wine in {time.monotonic() - started:.1f} s")
    return parse_run(linux.stdout), parse_run(windows.stdout), outputs


def compare_steps(name: str, linux: dict, windows: dict, outputs: list) -> tuple[int, int, float]:
    """Compares the two platforms' outputs step by step: integers and booleans equal, reals
    bit-identical or within RELATIVE_BOUND of the output's largest magnitude. Returns (values,
    values whose bits differ, largest relative difference)."""
    assert linux["P"].keys() == windows["P"].keys()
    codes = [TYPE_CODES[v.type] for v in outputs]
    total = differing = 0
    worst = 0.0
    for index, (code, variable) in enumerate(zip(codes, outputs)):
        a = [linux["P"][k][index] for k in sorted(linux["P"])]
        b = [windows["P"][k][index] for k in sorted(windows["P"])]
        total += len(a)
        if code != "r":
            assert a == b, f"{name}.{variable.name}: integer or boolean outputs differ"
            continue
        x = np.array([bits_real(t) for t in a])
        y = np.array([bits_real(t) for t in b])
        assert np.array_equal(np.isnan(x), np.isnan(y)), f"{name}.{variable.name}: NaN differs"
        differing += sum(p != q for p, q in zip(a, b))
        finite = ~np.isnan(x)
        scale = max(np.max(np.abs(x[finite]), initial=0.0), np.finfo(float).tiny)
        relative = float(np.max(np.abs(x[finite] - y[finite]), initial=0.0) / scale)
        worst = max(worst, relative)
        assert relative <= RELATIVE_BOUND, (
            f"{name}.{variable.name}: Linux and Windows differ by {relative:.3g} of the output's "
            f"largest magnitude (bound {RELATIVE_BOUND})"
        )
    return total, differing, worst


def test_windows_dll_under_wine_equals_the_linux_so(fmu_name, tmp_path, wine, harnesses):
    linux, windows, outputs = run_both(fmu_name, tmp_path, wine, harnesses)
    assert linux["platform"] == windows["platform"] == "platform default version 2.0"
    total, differing, worst = compare_steps(fmu_name, linux, windows, outputs)
    print(f"{fmu_name}: {total} output values, {differing} with different bits, "
          f"largest relative difference {worst:.3g}")
    for run, platform in ((linux, "Linux"), (windows, "Windows")):
        for tag, how in (("R", "fmi2SetFMUstate"), ("D", "fmi2DeSerializeFMUstate")):
            resumed = {k: run["P"][k] for k in run[tag]}
            assert run[tag] == resumed, f"{fmu_name} on {platform}: the run after {how} differs"
            assert run[tag], f"{fmu_name} on {platform}: nothing ran after {how}"
    assert linux["serialized"][0] == windows["serialized"][0], "serialized state sizes differ"
    if differing == 0:
        assert linux["serialized"] == windows["serialized"], "serialized states differ"


@pytest.mark.parametrize(
    "form",
    [
        "file:///Z:{path}",
        "file:/Z:{path}",
        "file://localhost/Z:{path}",
        "file:///z:{backslashed}",
        "file:Z:{backslashed}",
        "file:///Z%3A{path}",
    ],
)
def test_windows_resource_location_forms_reach_the_tables(form, tmp_path, wine, harnesses):
    """The DVM reads its tables from the resource location at initialization: each Windows form
    must reach them, and without them the error names the mapped Windows path."""
    from fmpy import read_model_description

    folder = unpack(DVM, tmp_path)
    md = read_model_description(str(folder))
    inputs, rows = inputs_of(DVM, md.modelVariables)
    outputs = [v for v in md.modelVariables if v.name == "crankshaftTorque"]
    resources = folder / "resources"
    location = form.format(path=quote(str(resources)), backslashed=quote(str(resources)).replace("/", "\\"))
    plan = tmp_path / "forms.plan"
    write_plan(plan, md.guid, location, inputs, outputs, rows[:3], 1)
    dll = folder / "binaries" / "win64" / f"{DVM}.dll"
    result = wine([windows_path(harnesses["win64"]), windows_path(dll), windows_path(plan)])
    assert result.returncode == 0, f"{location}:\n{result.stderr}"
    assert "P 2 " in result.stdout


def test_windows_resource_location_without_tables_names_the_mapped_path(tmp_path, wine, harnesses):
    """A location with no tables fails initialization, naming the table's path as Windows reads
    it (drive, backslashes, the decoded space and é)."""
    from fmpy import read_model_description

    folder = unpack(DVM, tmp_path)
    md = read_model_description(str(folder))
    inputs, rows = inputs_of(DVM, md.modelVariables)
    outputs = [v for v in md.modelVariables if v.name == "crankshaftTorque"]
    resources = folder / "resources"
    plan = tmp_path / "missing.plan"
    write_plan(plan, md.guid, windows_uri(resources), inputs, outputs, rows[:3], 1)
    shutil.rmtree(resources)
    dll = folder / "binaries" / "win64" / f"{DVM}.dll"
    result = wine([windows_path(harnesses["win64"]), windows_path(dll), windows_path(plan)])
    assert result.returncode == 1
    expected = windows_path(resources / "gearbox_loss.csv")
    assert f"cannot read {expected}" in result.stderr, result.stderr


@pytest.fixture(scope="session")
def linux_crankcheck() -> Path:
    build = subprocess.run(["cargo", "build", "--release", "--quiet", "--locked", "-p", "crankcheck-cli", "--bin",
                            "crankcheck"], cwd=ROOT, capture_output=True, text=True)
    if build.returncode != 0:
        pytest.fail(f"building crankcheck failed:\n{build.stderr}")
    return target_dir() / "release" / "crankcheck"


def test_crankcheck_exe_cosim_under_wine_writes_the_linux_csv(tmp_path, wine, linux_crankcheck):
    exe = target_dir() / WINDOWS_TARGET / "release" / "crankcheck.exe"
    if not exe.is_file():
        pytest.fail(f"{exe} is missing: run `cargo xtask windows` (or `cargo xtask test`, which does)")
    for name in expected_fmus():
        packaged_fmu(name)
    system = ROOT / "examples" / "thesis" / "thesis.ssd"
    linux_csv, windows_csv = tmp_path / "linux.csv", tmp_path / "windows.csv"
    linux = subprocess.run([str(linux_crankcheck), "cosim", str(system), "--output", str(linux_csv)],
                           cwd=ROOT, capture_output=True, text=True)
    assert linux.returncode == 0, linux.stderr
    started = time.monotonic()
    windows = wine([windows_path(exe), "cosim", windows_path(system), "--output", windows_path(windows_csv)])
    assert windows.returncode == 0, windows.stderr
    print(f"crankcheck.exe cosim under Wine in {time.monotonic() - started:.1f} s")
    a, b = linux_csv.read_bytes(), windows_csv.read_bytes()
    assert len(a.splitlines()) > 1000, "the demo system recorded too few rows"
    if a != b:
        # Not `assert a == b`: pytest would diff two files of megabytes byte by byte.
        pytest.fail(_csv_difference(linux_csv, windows_csv))


def _csv_difference(a: Path, b: Path) -> str:
    """Where two CSV files first differ and their largest relative difference."""
    rows_a = list(csv.reader(open(a, newline="")))
    rows_b = list(csv.reader(open(b, newline="")))
    if rows_a[0] != rows_b[0] or len(rows_a) != len(rows_b):
        return f"headers or row counts differ: {len(rows_a)} vs {len(rows_b)} rows"
    first = next(i for i, (p, q) in enumerate(zip(rows_a, rows_b)) if p != q)
    return f"the CSVs first differ at line {first + 1}:\n{rows_a[first]}\n{rows_b[first]}"
