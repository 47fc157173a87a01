"""The shared library exports exactly the 34 fmi2 functions and the pipe_isph_* C API."""

import pathlib
import re
import subprocess

ROOT = pathlib.Path(__file__).resolve().parents[2]

FMI2 = """GetTypesPlatform GetVersion SetDebugLogging Instantiate FreeInstance SetupExperiment
EnterInitializationMode ExitInitializationMode Terminate Reset GetReal GetInteger GetBoolean
GetString SetReal SetInteger SetBoolean SetString GetFMUstate SetFMUstate FreeFMUstate
SerializedFMUstateSize SerializeFMUstate DeSerializeFMUstate GetDirectionalDerivative
SetRealInputDerivatives GetRealOutputDerivatives DoStep CancelStep GetStatus GetRealStatus
GetIntegerStatus GetBooleanStatus GetStringStatus""".split()


def exported(so):
    out = subprocess.run(["nm", "-D", "--defined-only", so], capture_output=True, text=True, check=True)
    return {line.split()[-1] for line in out.stdout.splitlines() if line.split()[1] in "TtDdBbRrWwVvi"}


def c_api_functions():
    header = (ROOT / "include" / "pipe_isph.h").read_text()
    return set(re.findall(r"\b(pipe_isph_\w+)\(", header))


def test_exports_exactly_fmi2_and_c_api(unzipdir):
    names = exported(f"{unzipdir}/binaries/linux64/pipe_isph.so")
    fmi2 = {f"fmi2{n}" for n in FMI2}
    assert len(fmi2) == 34
    assert fmi2 <= names, f"missing: {sorted(fmi2 - names)}"
    capi = c_api_functions()
    assert capi, "no pipe_isph_ functions in the header"
    assert names - fmi2 == capi, f"unexpected: {sorted(names - fmi2 - capi)}, missing: {sorted(capi - names)}"


def test_fmu_layout(fmu_path):
    import zipfile

    with zipfile.ZipFile(fmu_path) as z:
        infos = z.infolist()
        names = {i.filename for i in infos}
        assert {"modelDescription.xml", "binaries/linux64/pipe_isph.so", "documentation/index.html"} <= names
        for i in infos:
            assert "\\" not in i.filename and not i.filename.startswith("/")
            mode = i.external_attr >> 16
            assert (mode & 0o170000) != 0o120000, f"{i.filename} is a symlink"
        assert z.testzip() is None
