"""The demo system (driver, engine + ECM, driveline, DVM) through `fmpy.ssp`.

    .venv/bin/python examples/fmpy/demo_system_ssp.py [--ssd examples/thesis/thesis.ssd]
        [--step 0.01] [--stop-time 190.3] [--out demo_system.png]

`fmpy.ssp.simulate_ssp` runs an SSP archive, so the script packs the SSD and the four FMUs
(`cargo xtask fmus`) into one. `crankcheck cosim examples/thesis/thesis.ssd` runs the same system;
the two masters differ by design in ways that show in the results:

1. rows: fmpy writes no row at t0, its row labelled t_n holds the values after the step from t_n
   (crankcheck's row t_(n+1)), and it sums its time (t += h) where crankcheck computes t0 + n·h;
2. initialization: fmpy starts connected inputs at 0 and sets them only before each step, so the
   first steps are a transient (the engine sees a zero torque request, the DVM's filters start
   from 0); crankcheck propagates the initial outputs before leaving initialization;
3. parameter bindings: fmpy ignores the SSD's bindings; pass them as a `parameter_set` as below
   (crankcheck applies them itself);
4. parameter connectors: fmpy records them as 0.
After the first seconds the torques agree to within the transient's after-effect.
"""

import argparse
import re
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path
from types import SimpleNamespace

from fmpy.ssp.simulation import simulate_ssp

ROOT = Path(__file__).resolve().parents[2]
NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
}


def pack_ssp(ssd: Path, out: Path) -> Path:
    """An SSP archive of `ssd`: SystemStructure.ssd with each FMU as resources/<name>.fmu."""
    text = ssd.read_text(encoding="utf-8")
    sources = re.findall(r'source="([^"]+\.fmu)"', text)
    with zipfile.ZipFile(out, "w") as z:
        for source in sources:
            name = Path(source).name
            z.write((ssd.parent / source).resolve(), f"resources/{name}")
            text = text.replace(f'source="{source}"', f'source="resources/{name}"')
        z.writestr("SystemStructure.ssd", text)
    return out


def bindings(ssd: Path):
    """The SSD's inline parameter bindings as an fmpy `parameter_set` (difference 3)."""
    typed = {"Real": float, "Integer": int, "Boolean": lambda v: v == "true", "String": str}
    parameters = []
    for component in ET.parse(ssd).getroot().iterfind(".//ssd:Component", NS):
        for p in component.iterfind(".//ssv:Parameter", NS):
            (value,) = list(p)
            kind = value.tag.split("}")[1]
            parameters.append(
                SimpleNamespace(name=f"{component.get('name')}.{p.get('name')}", value=typed[kind](value.get("value")))
            )
    return SimpleNamespace(parameters=parameters)


def run(ssd: Path, step: float, stop_time: float):
    with tempfile.TemporaryDirectory() as work:
        ssp = pack_ssp(ssd, Path(work) / "system.ssp")
        return simulate_ssp(str(ssp), stop_time=stop_time, step_size=step, parameter_set=bindings(ssd))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--ssd", type=Path, default=ROOT / "examples/thesis/thesis.ssd")
    parser.add_argument("--step", type=float, default=0.01)
    parser.add_argument("--stop-time", type=float, default=190.3)
    parser.add_argument("--out", default="demo_system.png")
    args = parser.parse_args()
    result = run(args.ssd, args.step, args.stop_time)

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(10, 4.5))
    ax.plot(result["time"], result["engine.trueCrankshaftTorque"], lw=0.8, label="true crankshaft torque")
    ax.plot(result["time"], result["dvm.crankshaftTorque"], lw=0.8, label="DVM processed torque")
    ax.plot(result["time"], result["engine.referenceTorque"], lw=0.8, label="ECM torque")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("torque [N·m]")
    ax.legend(loc="upper right")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"{len(result)} rows; plot written to {args.out}")


if __name__ == "__main__":
    main()
