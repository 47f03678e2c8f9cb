"""`crankcheck cosim` on re-packed copies of the DVM FMU, as third-party tools would ship it.

* vendor annotations, `<Annotations>` inside variables and unknown attributes: accepted, and the
  results are identical to the original FMU's;
* a modelDescription GUID that differs from the binary's: `fmi2Instantiate` returns NULL, the
  FMU's own log message is forwarded with the instance name, exit code 2;
* an archive entry `../…`: refused with the entry named, nothing written outside, exit code 2.

Run from the repository root: `.venv/bin/python -m pytest tests/test_cosim_repack.py`.
"""

import re
import tempfile
import uuid
import zipfile
from pathlib import Path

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
