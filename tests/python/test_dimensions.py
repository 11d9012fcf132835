"""Both FMUs built for several state dimensions validate cleanly, and their shared
libraries export nothing but the fmi2 functions and the fmi3 ones."""
import pathlib
import subprocess
import zipfile

import pytest
from fmpy.fmi3 import FMU3Model, FMU3Slave
from fmpy.validation import validate_fmu

DIST = pathlib.Path(__file__).resolve().parents[2] / "dist"

# The FMI 2.0 functions: the common ones and the Co-Simulation ones ...
FMI2_CS_FUNCTIONS = {
    "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate",
    "fmi2FreeInstance", "fmi2SetupExperiment", "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset", "fmi2GetReal", "fmi2GetInteger",
    "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean",
    "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative", "fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives",
    "fmi2DoStep", "fmi2CancelStep", "fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus", "fmi2GetStringStatus",
}
# ... and the Model Exchange ones (semantics section 10): both interfaces in one binary.
FMI2_ME_FUNCTIONS = {
    "fmi2EnterEventMode", "fmi2NewDiscreteStates", "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep", "fmi2SetTime", "fmi2SetContinuousStates", "fmi2GetDerivatives",
    "fmi2GetEventIndicators", "fmi2GetContinuousStates", "fmi2GetNominalsOfContinuousStates",
}

# ... and every FMI 3.0 function, as fmpy's importer looks them up (the same library serves
# the FMI 3.0 archives of dist/fmi3/: docs/fmi3.md)
FMI3_FUNCTIONS = {name for cls in (FMU3Model, FMU3Slave) for name in dir(cls)
                  if name.startswith("fmi3")}

CASES = [("lti_plant", n) for n in (1, 2, 3, 4, 6)] + [("etsmc", n) for n in (1, 2, 3, 6)]


def fmu_file(name, n):
    path = DIST / (f"{name}.fmu" if n == 2 else f"n{n}/{name}.fmu")
    assert path.exists(), f"{path} is missing: run scripts/build-fmus 1 3 4 6 2"
    return path


@pytest.mark.parametrize("name,n", CASES)
def test_validate_fmu_reports_no_problems(name, n):
    assert validate_fmu(str(fmu_file(name, n))) == []


@pytest.mark.parametrize("name,n", CASES)
def test_dimension_is_built_in(name, n):
    with zipfile.ZipFile(fmu_file(name, n)) as z:
        xml = z.read("modelDescription.xml").decode()
    assert f'name="x[{n}]"' in xml
    assert f'name="x[{n + 1}]"' not in xml


@pytest.mark.parametrize("name", ["etsmc", "lti_plant"])
def test_only_fmi_symbols_are_exported(name, tmp_path):
    with zipfile.ZipFile(fmu_file(name, 2)) as z:
        so = z.extract(f"binaries/linux64/{name}.so", tmp_path)
    out = subprocess.run(["nm", "-D", "--defined-only", so], check=True, capture_output=True, text=True).stdout
    symbols = [line.split()[-1] for line in out.splitlines() if line.strip()]
    assert set(symbols) == FMI2_CS_FUNCTIONS | FMI2_ME_FUNCTIONS | FMI3_FUNCTIONS
