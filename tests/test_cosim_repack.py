"""`crankcheck cosim` on re-packed copies of the DVM FMU, as third-party tools would ship it.

* vendor annotations, `<Annotations>` inside variables and unknown attributes: accepted, and the
  results are identical to the original FMU's;
* a modelDescription GUID that differs from the binary's: `fmi2Instantiate` returns NULL, the
  FMU's own log message is forwarded with the instance name, exit code 2;
* an archive entry `../…`: refused with the entry named, nothing written outside, exit code 2;
* a container FMU built around the DVM by fmu-manipulation-toolbox (another exporter): the same
  samples as fmpy.

Run from the repository root: `.venv/bin/python -m pytest tests/test_cosim_repack.py`.
"""

import re
import subprocess
import tempfile
import uuid
import zipfile
from pathlib import Path

import numpy as np
from fmpy import read_model_description

from test_cosim_fmpy import crankcheck, fmu_path, run_cosim  # noqa: F401  (fixture)

VENDOR_BLOCK = (
    '<VendorAnnotations><Tool name="SomeVendorTool"><Settings mode="fast">'
    '<Nested depth="2"><Deeper/></Nested></Settings></Tool></VendorAnnotations>\n  '
)
VARIABLE_ANNOTATION = (
    '<Annotations><Tool name="SomeVendorTool"><Widget kind="slider" min="0"/></Tool></Annotations>'
)


def repack(source: Path, target: Path, edit_xml=None, extra=()) -> Path:
    with zipfile.ZipFile(source) as zin, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            data = zin.read(info.filename)
            if info.filename == "modelDescription.xml" and edit_xml is not None:
                data = edit_xml(data.decode("utf-8")).encode("utf-8")
            zout.writestr(info.filename, data)
        for name, data in extra:
            zout.writestr(name, data)
    return target


def add_vendor_content(xml: str) -> str:
    xml = xml.replace("<fmiModelDescription", '<fmiModelDescription vendorBuild="4711"', 1)
    xml = xml.replace("<CoSimulation", '<CoSimulation vendorFastPath="true"', 1)
    xml = xml.replace("<ModelVariables>", VENDOR_BLOCK + "<ModelVariables>", 1)
    xml = xml.replace("<ScalarVariable ", '<ScalarVariable vendorHint="x" ')
    xml = xml.replace("</ScalarVariable>", VARIABLE_ANNOTATION + "</ScalarVariable>")
    return xml


def test_vendor_annotations_are_accepted_with_identical_results(crankcheck, tmp_path):  # noqa: F811
    original = fmu_path("CrankshaftTorqueDVM")
    vendor = repack(original, tmp_path / "CrankshaftTorqueDVM.fmu", add_vendor_content)
    with zipfile.ZipFile(vendor) as z:
        xml = z.read("modelDescription.xml").decode()
    assert xml.count(VARIABLE_ANNOTATION) > 50 and "VendorAnnotations" in xml
    # fmpy reads it too (without schema validation, as tools do).
    assert read_model_description(str(vendor), validate=False).guid

    a = tmp_path / "original.csv"
    b = tmp_path / "vendor.csv"
    for fmu, out in ((original, a), (vendor, b)):
        proc = run_cosim(crankcheck, fmu, out, "--stop-time", "0.5", "--step", "0.01")
        assert proc.returncode == 0, proc.stderr
    assert a.read_text() == b.read_text()
    assert len(a.read_text().splitlines()) == 52


def test_wrong_guid_fails_instantiation_with_the_fmus_message(crankcheck, tmp_path):  # noqa: F811
    original = fmu_path("CrankshaftTorqueDVM")
    wrong = "{00000000-1111-2222-3333-444444444444}"
    fmu = repack(
        original,
        tmp_path / "CrankshaftTorqueDVM.fmu",
        lambda xml: re.sub(r'guid="[^"]*"', f'guid="{wrong}"', xml, count=1),
    )
    out = tmp_path / "out.csv"
    proc = run_cosim(crankcheck, fmu, out)
    assert proc.returncode == 2
    assert "fmi2Instantiate returned NULL" in proc.stderr
    assert wrong in proc.stderr
    # The FMU's own log line, forwarded with the instance name.
    assert any(
        line.startswith("[CrankshaftTorqueDVM]") and "GUID" in line for line in proc.stderr.splitlines()
    ), proc.stderr
    assert not out.exists()


def test_archive_entry_escaping_the_unpack_folder_is_refused(crankcheck, tmp_path):  # noqa: F811
    original = fmu_path("CrankshaftTorqueDVM")
    name = f"crankcheck-escape-{uuid.uuid4().hex}.txt"
    entry = f"resources/../../{name}"
    fmu = repack(original, tmp_path / "evil.fmu", extra=[(entry, b"escaped")])
    proc = run_cosim(crankcheck, fmu, tmp_path / "out.csv")
    assert proc.returncode == 2
    assert f'refused entry "{entry}"' in proc.stderr
    # The unpack folder is a fresh folder in the temporary directory: the entry would have
    # landed in the temporary directory itself, or one of its subfolders.
    tmp = Path(tempfile.gettempdir())
    assert not (tmp / name).exists()
    assert not list(tmp.glob("*/" + name))
    assert not (tmp_path / name).exists()


def test_container_fmu_from_another_exporter_matches_fmpy(crankcheck, tmp_path):  # noqa: F811
    """fmu-manipulation-toolbox's `fmucontainer` wraps the DVM in an FMI 2.0 container FMU with
    its own C binary and modelDescription: a third-party FMU. crankcheck and fmpy drive it with
    the same inputs and must read the same samples."""
    import shutil
    import sys

    from fmpy import simulate_fmu
    from fmpy.util import read_csv

    from conftest import drive_and_coast_signal
    from test_cosim_fmpy import write_input_csv

    shutil.copy(fmu_path("CrankshaftTorqueDVM"), tmp_path / "CrankshaftTorqueDVM.fmu")
    (tmp_path / "box.csv").write_text("rule;from_fmu;from_port;to_fmu;to_port\nFMU;CrankshaftTorqueDVM.fmu;;;\n")
    tool = Path(sys.executable).parent / "fmucontainer"
    build = subprocess.run(
        [str(tool), "-container", "box.csv:0.01", "-fmu-directory", str(tmp_path)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    box = tmp_path / "box.fmu"
    assert box.is_file(), build.stdout + build.stderr
    md = read_model_description(str(box))
    assert md.generationTool != "crankcheck"
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    assert "crankshaftTorque" in outputs

    signal = drive_and_coast_signal(h=0.01, duration=1.5, seed=11)
    inputs = tmp_path / "in.csv"
    write_input_csv(inputs, signal)
    reference = simulate_fmu(str(box), stop_time=1.5, output_interval=0.01, input=signal, output=outputs)
    out = tmp_path / "out.csv"
    proc = run_cosim(crankcheck, box, out, "--stop-time", "1.5", "--step", "0.01", "--input", str(inputs))
    assert proc.returncode == 0, proc.stderr
    ours = read_csv(str(out))
    assert len(ours) == len(reference) == 151
    for name in outputs:
        np.testing.assert_array_equal(ours["box." + name], reference[name].astype(float), err_msg=name)
    assert np.ptp(ours["box.crankshaftTorque"]) > 50.0  # the torque rises ≈ 95 N·m over the run
