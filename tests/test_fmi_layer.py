"""The shared FMI 2.0 export layer, through every packaged FMU: fmpy's validation, the GUID
check, the state machine, and the FMU state functions, from Python with fmpy's low-level
`FMU2Slave` (a C importer's view: ctypes calls and a native logger proxy)."""

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from fmpy import extract
from fmpy.validation import validate_fmu
from fmpy.fmi1 import FMICallException

from conftest import DVM, ROOT, Slave, packaged_fmu


def test_every_fmu_validates(fmu_name):
    assert validate_fmu(str(packaged_fmu(fmu_name))) == []


def test_fmpy_command_line_validation_prints_no_problems(dvm_fmu):
    result = subprocess.run(
        [sys.executable, "-m", "fmpy", "validate", str(dvm_fmu)], capture_output=True, text=True, cwd=ROOT
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert result.stdout.strip() == "No problems found.", result.stdout


@pytest.fixture
def unzipped(fmu_name, tmp_path):
    return extract(str(packaged_fmu(fmu_name)), unzipdir=str(tmp_path / "fmu"))


def test_wrong_guid_fails_to_instantiate_with_both_guids_logged(fmu_name, unzipped):
    slave = Slave(unzipped, guid="{00000000-0000-0000-0000-000000000000}")
    with pytest.raises(Exception, match="Failed to instantiate"):
        slave.instantiate()
    text = slave.text()
    assert "GUID" in text and slave.md.guid in text and "{00000000-0000-0000-0000-000000000000}" in text, text


def test_do_step_before_initialization_is_an_error(fmu_name, unzipped):
    slave = Slave(unzipped).instantiate()
    with pytest.raises(FMICallException):
        slave.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
    assert "fmi2DoStep: expected state stepComplete, was instantiated" in slave.text()
    # after fmi2Error only what the standard allows: no initialization, but fmi2Reset
    with pytest.raises(FMICallException):
        slave.fmu.enterInitializationMode()
    assert "expected state instantiated, was error" in slave.text()
    slave.fmu.reset()
    slave.fmu.setupExperiment(startTime=0.0)
    slave.fmu.enterInitializationMode()
    slave.fmu.exitInitializationMode()
    slave.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
    slave.fmu.terminate()
    slave.free()


def test_exit_initialization_twice_and_set_after_terminate_are_refused(fmu_name, unzipped):
    slave = Slave(unzipped).instantiate()
    slave.initialize()
    with pytest.raises(FMICallException):
        slave.fmu.exitInitializationMode()
    assert "fmi2ExitInitializationMode: expected state initializationMode, was stepComplete" in slave.text()
    slave.fmu.reset()
    slave.initialize()
    slave.fmu.terminate()
    inputs = [v for v in slave.md.modelVariables if v.causality == "input" and v.type == "Real"]
    if inputs:
        with pytest.raises(FMICallException):
            slave.fmu.setReal([inputs[0].valueReference], [1.0])
        assert "fmi2SetReal: expected state" in slave.text()
    slave.free()


def test_fixed_parameter_cannot_be_set_after_initialization(fmu_name, unzipped):
    slave = Slave(unzipped).instantiate()
    fixed = [v for v in slave.md.modelVariables if v.causality == "parameter" and v.variability == "fixed"]
    if not fixed:
        pytest.fail(f"{fmu_name} has no fixed parameter to test with")
    parameter = fixed[0]
    slave.initialize()
    value = {"Real": 1.0, "Integer": 1, "Boolean": True, "String": "x"}[parameter.type]
    with pytest.raises(FMICallException):
        slave.set(parameter.name, value)
    assert f'"{parameter.name}"' in slave.text() and "stepComplete" in slave.text()
    slave.free()


def test_unsupported_function_logs_and_returns_error(fmu_name, unzipped):
    slave = Slave(unzipped).instantiate()
    slave.initialize()
    with pytest.raises(FMICallException):
        slave.fmu.cancelStep()
    assert "fmi2CancelStep: not supported" in slave.text()
    slave.free()


def fnv1a_64(data: bytes) -> int:
    """FNV-1a 64 (offset basis 0xcbf29ce484222325, prime 0x100000001b3)."""
    value = 0xCBF29CE484222325
    for byte in data:
        value = ((value ^ byte) * 0x100000001B3) % 2**64
    return value


def serialized_state(slave, steps=5) -> bytes:
    slave.initialize()
    for k in range(steps):
        slave.fmu.doStep(currentCommunicationPoint=k * 0.01, communicationStepSize=0.01)
    state = slave.fmu.getFMUstate()
    data = bytes(slave.fmu.serializeFMUstate(state))
    slave.fmu.freeFMUstate(state)
    return data


def test_serialized_state_ends_with_an_fnv1a_checksum_of_the_bytes_before_it(fmu_name, unzipped):
    slave = Slave(unzipped).instantiate()
    data = serialized_state(slave)
    assert data[:8] == b"CCFMI2ST" and int.from_bytes(data[8:12], "little") == 2
    assert int.from_bytes(data[-8:], "little") == fnv1a_64(data[:-8])
    slave.free()


def test_serialized_state_with_any_byte_flipped_is_refused(fmu_name, unzipped):
    slave = Slave(unzipped).instantiate()
    data = serialized_state(slave)
    outputs = [v.valueReference for v in slave.md.modelVariables if v.causality == "output" and v.type == "Real"]
    before = slave.fmu.getReal(outputs)
    for position in range(len(data)):
        corrupted = bytearray(data)
        corrupted[position] ^= 0xFF
        with pytest.raises(FMICallException):
            slave.fmu.deSerializeFMUstate(bytes(corrupted))
        last = slave.messages[-1][2]
        expected = (
            "bad header" if position < 8 else "format version" if position < 12 else "serialized state is corrupted"
        )
        assert last.startswith("fmi2DeSerializeFMUstate: ") and expected in last, (position, last)
    checksum = int.from_bytes(data[-8:], "little")
    assert f"the buffer holds 0x{checksum ^ 0xFF << 56:016x}" in slave.messages[-1][2]
    assert f"expected checksum 0x{checksum:016x}" in slave.messages[-1][2]
    # the intact bytes still restore the state (from the error state the refusals left)
    state = slave.fmu.deSerializeFMUstate(data)
    slave.fmu.setFMUstate(state)
    assert slave.fmu.getReal(outputs) == before
    slave.fmu.freeFMUstate(state)
    slave.free()


def test_serialized_state_of_another_fmu_is_refused(fmu_name, unzipped):
    slave = Slave(unzipped).instantiate()
    data = bytearray(serialized_state(slave))
    data[20] ^= 0x55  # inside the GUID; the checksum recomputed so that only the GUID is wrong
    data[-8:] = fnv1a_64(bytes(data[:-8])).to_bytes(8, "little")
    with pytest.raises(FMICallException):
        slave.fmu.deSerializeFMUstate(bytes(data))
    assert "belongs to another FMU" in slave.text() and slave.md.guid in slave.text()
    slave.free()


def test_getters_are_refused_before_initialization_mode(fmu_name, unzipped):
    md = Slave(unzipped).md
    getters = {"Real": "getReal", "Integer": "getInteger", "Boolean": "getBoolean", "String": "getString"}
    types = sorted({v.type for v in md.modelVariables})
    assert types, fmu_name
    for type_name in types:
        name = getters[type_name]
        variable = next(v for v in md.modelVariables if v.type == type_name)
        slave = Slave(unzipped).instantiate()
        with pytest.raises(FMICallException):
            getattr(slave.fmu, name)([variable.valueReference])
        assert (
            f"fmi2{name[0].upper()}{name[1:]}: expected state initializationMode or stepComplete or stepFailed or "
            "stepCanceled or terminated or error, was instantiated"
        ) in slave.text()
        slave.fmu.reset()
        slave.fmu.setupExperiment(startTime=0.0)
        slave.fmu.enterInitializationMode()
        getattr(slave.fmu, name)([variable.valueReference])  # allowed in initialization mode
        slave.free()


def test_version_and_types_platform(fmu_name, unzipped):
    slave = Slave(unzipped)
    assert slave.fmu.getVersion() == "2.0"
    assert slave.fmu.getTypesPlatform() == "default"


def test_dvm_is_among_the_packaged_fmus():
    assert packaged_fmu(DVM).is_file()


def fmutool_check(path) -> str:
    fmutool = Path(sys.executable).parent / "fmutool"
    result = subprocess.run([str(fmutool), "-input", str(path), "-check"], capture_output=True, text=True)
    return result.stdout + result.stderr


def test_fmu_manipulation_toolbox_check_is_clean(fmu_name):
    output = fmutool_check(packaged_fmu(fmu_name))
    assert "compliant with FMI-2.0" in output and "No semantic error" in output, output
    assert "ERROR" not in output, output


def test_fmu_manipulation_toolbox_check_detects_a_broken_description(dvm_fmu, tmp_path):
    # the check above can fail: the same tool on a copy with one wrong causality
    with zipfile.ZipFile(dvm_fmu) as source, zipfile.ZipFile(tmp_path / "broken.fmu", "w") as target:
        for item in source.infolist():
            data = source.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = data.replace(b'causality="output"', b'causality="outptu"', 1)
            target.writestr(item, data)
    output = fmutool_check(tmp_path / "broken.fmu")
    assert "ERROR" in output and "outptu" in output, output


LIBCOSIM_LOAD = """
import sys
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimSlave import CosimLocalSlave
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
log_output_level(CosimLogLevel.DEBUG)
execution = CosimExecution.from_step_size(10_000_000)
execution.add_local_slave(CosimLocalSlave(fmu_path=sys.argv[1], instance_name="instance"))
print("stepped", execution.step(20), flush=True)
"""


def test_libcosim_loads_and_steps_without_parser_messages(fmu_name):
    """libcosim (Open Simulation Platform) reads the FMU with the FMI Library's strict parser."""
    result = subprocess.run(
        [sys.executable, "-c", LIBCOSIM_LOAD, str(packaged_fmu(fmu_name))], capture_output=True, text=True
    )
    log = result.stdout + result.stderr
    assert result.returncode == 0 and "stepped True" in log, log
    assert "Parsing finished successfully" in log, log
    problems = [line for line in log.splitlines() if "[warning]" in line or "[error]" in line or "[fatal]" in line]
    assert problems == [], "\n".join(problems)


FMI2_CS_FUNCTIONS = """
fmi2GetTypesPlatform fmi2GetVersion fmi2SetDebugLogging fmi2Instantiate fmi2FreeInstance
fmi2SetupExperiment fmi2EnterInitializationMode fmi2ExitInitializationMode fmi2Terminate fmi2Reset
fmi2GetReal fmi2GetInteger fmi2GetBoolean fmi2GetString fmi2SetReal fmi2SetInteger fmi2SetBoolean
fmi2SetString fmi2GetFMUstate fmi2SetFMUstate fmi2FreeFMUstate fmi2SerializedFMUstateSize
fmi2SerializeFMUstate fmi2DeSerializeFMUstate fmi2GetDirectionalDerivative
fmi2SetRealInputDerivatives fmi2GetRealOutputDerivatives fmi2DoStep fmi2CancelStep fmi2GetStatus
fmi2GetRealStatus fmi2GetIntegerStatus fmi2GetBooleanStatus fmi2GetStringStatus
""".split()


def test_every_fmi2_co_simulation_function_is_exported(fmu_name, unzipped):
    import ctypes

    assert len(FMI2_CS_FUNCTIONS) == 34
    library = ctypes.CDLL(str(Path(unzipped) / "binaries" / "linux64" / f"{fmu_name}.so"))
    missing = [name for name in FMI2_CS_FUNCTIONS if not hasattr(library, name)]
    assert missing == []
