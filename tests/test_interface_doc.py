"""docs/interface.md lists exactly the variables of each FMU's modelDescription."""

import re
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
FMUS = ["CrankshaftTorqueDVM", "DriverScenario", "EngineEcm", "Driveline"]


def documented_variables():
    """The first-column names of the variable tables, per FMU section of the doc."""
    names = {fmu: set() for fmu in FMUS}
    current = None
    for line in (ROOT / "docs" / "interface.md").read_text(encoding="utf-8").splitlines():
        heading = re.match(r"^#{2,3} `(\w+)(?:\.fmu)?`", line)
        if heading:
            current = heading.group(1) if heading.group(1) in FMUS else None
            continue
        if line.startswith("## "):
            current = None
        row = re.match(r"^\| `([^`]+)` \|", line)
        if current and row:
            names[current].add(row.group(1))
    return names


def model_variables(fmu):
    root = ET.parse(ROOT / "modelDescription" / f"{fmu}.xml").getroot()
    return {v.get("name") for v in root.find("ModelVariables")}


def test_every_variable_is_documented_and_nothing_else():
    documented = documented_variables()
    for fmu in FMUS:
        variables = model_variables(fmu)
        assert variables, fmu
        missing = sorted(variables - documented[fmu])
        extra = sorted(documented[fmu] - variables)
        assert not missing, f"{fmu}: not in docs/interface.md: {missing}"
        assert not extra, f"{fmu}: in docs/interface.md but not in the FMU: {extra}"
