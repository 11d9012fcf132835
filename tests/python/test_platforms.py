"""The FMUs' binaries for Windows x64 and Linux aarch64 beside Linux x86-64
(docs/platforms.md): where they are in the archives, what they export and import, that the
archives validate and fmpy here still loads their linux binary, and that each platform's
binary, driven by the C master built for that platform under Wine or qemu-user, gives the
bits of the Linux x86-64 build in every paper run (the fingerprint of etsmc_tools.digest)."""
import pathlib
import re
import struct
import subprocess
import zipfile

import pytest
from fmpy import read_model_description, simulate_fmu, supported_platforms
from fmpy.validation import validate_fmu

from etsmc_tools import cross_master, digest
from test_dimensions import FMI2_CS_FUNCTIONS, FMI2_ME_FUNCTIONS, FMI3_FUNCTIONS

ROOT = pathlib.Path(__file__).resolve().parents[2]
DIST = ROOT / "dist"
AARCH64_DIST = DIST / "aarch64-linux"
NAMES = ["etsmc", "lti_plant"]
FMI2_FUNCTIONS = FMI2_CS_FUNCTIONS | FMI2_ME_FUNCTIONS
# one library serves both versions
EXPORTED = FMI2_FUNCTIONS | FMI3_FUNCTIONS

EM_X86_64, EM_AARCH64 = 62, 183          # ELF e_machine
PE_MACHINE_AMD64 = 0x8664                # PE/COFF Machine


def fmu(directory, name):
    path = directory / f"{name}.fmu"
    assert path.is_file(), f"{path} is missing: run scripts/build-fmus"
    return path


def binary(directory, name, entry, tmp_path):
    with zipfile.ZipFile(fmu(directory, name)) as z:
        return pathlib.Path(z.extract(entry, tmp_path))


def elf_machine(path):
    head = path.read_bytes()[:20]
    assert head[:4] == b"\x7fELF" and head[4] == 2, f"{path} is not a 64-bit ELF file"
    return struct.unpack_from("<H", head, 18)[0]


def pe_machine(path):
    data = path.read_bytes()
    assert data[:2] == b"MZ", f"{path} is not a PE file"
    pe = struct.unpack_from("<I", data, 0x3C)[0]
    assert data[pe:pe + 4] == b"PE\0\0"
    return struct.unpack_from("<H", data, pe + 4)[0]


def binaries_in(path):
    with zipfile.ZipFile(path) as z:
        return sorted(n for n in z.namelist() if n.startswith("binaries/"))


@pytest.mark.parametrize("name", NAMES)
def test_multi_platform_archive_holds_linux64_and_win64(name):
    path = fmu(DIST, name)
    assert binaries_in(path) == [f"binaries/linux64/{name}.so", f"binaries/win64/{name}.dll"]
    assert sorted(supported_platforms(str(path))) == ["linux64", "win64"]


@pytest.mark.parametrize("name", NAMES)
def test_aarch64_archive_holds_its_binary_where_fmi2_importers_look(name):
    # fmpy (and OpenModelica) look in binaries/linux64 on aarch64 Linux as well
    assert binaries_in(fmu(AARCH64_DIST, name)) == [f"binaries/linux64/{name}.so"]


@pytest.mark.parametrize("name", NAMES)
def test_each_binary_is_built_for_its_platform(name, tmp_path):
    linux = binary(DIST, name, f"binaries/linux64/{name}.so", tmp_path / "x86_64")
    windows = binary(DIST, name, f"binaries/win64/{name}.dll", tmp_path)
    aarch64 = binary(AARCH64_DIST, name, f"binaries/linux64/{name}.so", tmp_path / "aarch64")
    assert elf_machine(linux) == EM_X86_64
    assert pe_machine(windows) == PE_MACHINE_AMD64
    assert elf_machine(aarch64) == EM_AARCH64


@pytest.mark.parametrize("directory", [DIST, AARCH64_DIST], ids=["multi-platform", "aarch64"])
@pytest.mark.parametrize("name", NAMES)
def test_archives_validate(directory, name):
    assert validate_fmu(str(fmu(directory, name))) == []


@pytest.mark.parametrize("directory", [DIST, AARCH64_DIST], ids=["multi-platform", "aarch64"])
def test_archives_share_one_model_description(directory):
    for name in NAMES:
        with zipfile.ZipFile(fmu(directory, name)) as z, zipfile.ZipFile(fmu(DIST, name)) as ref:
            assert z.read("modelDescription.xml") == ref.read("modelDescription.xml")


def test_fmpy_here_loads_the_linux_binary_of_the_multi_platform_archive():
    path = fmu(DIST, "lti_plant")
    md = read_model_description(str(path))
    # x' = A x + B u with u = 0 and d = 0: the plant's own exact solution
    r = simulate_fmu(str(path), stop_time=0.1, output_interval=0.01, output=["x[1]"],
                     start_values={"dAmplitude": 0.0})
    assert md.coSimulation.modelIdentifier == "lti_plant"
    assert len(r) == 11 and r["x[1]"][0] == 1.0 and r["x[1]"][-1] < 1.0


def exported_elf(path, nm):
    out = subprocess.run([nm, "-D", "--defined-only", str(path)], check=True,
                         capture_output=True, text=True).stdout
    return {line.split()[-1] for line in out.splitlines() if line.strip()}


def pe_table(path, section):
    """Lines of ``section`` in objdump's private headers of a PE file."""
    out = subprocess.run(["x86_64-w64-mingw32-objdump", "-p", str(path)], check=True,
                         capture_output=True, text=True).stdout
    return out.split(section, 1)[1] if section in out else ""


def exported_pe(path):
    table = pe_table(path, "[Ordinal/Name Pointer] Table")
    return set(re.findall(r"^\s*\[\s*\d+\]\s+(\S+)\s*$", table.split("\n\n", 1)[0], re.M))


@pytest.mark.parametrize("name", NAMES)
def test_windows_binary_exports_the_fmi_functions_and_one_stray_symbol(name, tmp_path):
    # fmi-sys defines #[no_mangle] callback_log (its importer-side logger); rustc lists every
    # such symbol in the .def file it hands MinGW's ld, which exports all of it and has no
    # version script to hide one (docs/platforms.md)
    exports = exported_pe(binary(DIST, name, f"binaries/win64/{name}.dll", tmp_path))
    assert exports == EXPORTED | {"callback_log"}


@pytest.mark.parametrize("name", NAMES)
def test_aarch64_binary_exports_only_fmi_functions(name, tmp_path):
    so = binary(AARCH64_DIST, name, f"binaries/linux64/{name}.so", tmp_path)
    assert exported_elf(so, "aarch64-linux-gnu-nm") == EXPORTED


@pytest.mark.parametrize("name", NAMES)
def test_windows_binary_needs_only_system_libraries(name, tmp_path):
    # no MinGW runtime DLL (libgcc_s_seh-1.dll, libwinpthread-1.dll) that a Windows machine lacks
    dll = binary(DIST, name, f"binaries/win64/{name}.dll", tmp_path)
    imported = set(re.findall(r"DLL Name: (\S+)", pe_table(dll, "The Import Tables")))
    system = re.compile(r"(kernel32|ntdll|msvcrt|advapi32|bcrypt|userenv|ws2_32|api-ms-win-.*)\.dll",
                        re.I)
    assert imported and all(system.fullmatch(d) for d in imported), imported


@pytest.mark.parametrize("name", NAMES)
def test_aarch64_binary_needs_only_the_c_runtime(name, tmp_path):
    so = binary(AARCH64_DIST, name, f"binaries/linux64/{name}.so", tmp_path)
    out = subprocess.run(["aarch64-linux-gnu-readelf", "-d", str(so)], check=True,
                         capture_output=True, text=True).stdout
    needed = set(re.findall(r"\(NEEDED\)\s+Shared library: \[(\S+)\]", out))
    assert needed and needed <= {"libc.so.6", "libm.so.6", "libgcc_s.so.1",
                                 "ld-linux-aarch64.so.1"}, needed


def test_macos_build_fails_with_what_it_takes():
    r = subprocess.run([str(ROOT / "scripts/build-cross"), "aarch64-apple-darwin"],
                       capture_output=True, text=True)
    assert r.returncode == 1
    assert "Apple" in r.stderr and "macOS" in r.stderr and "darwin64" in r.stderr


@pytest.fixture(scope="module")
def linux_digests():
    """The per-run fingerprints of the Linux x86-64 build, through the native runner."""
    return list(digest.run_digests(DIST))


# linux64: the C master itself, on this machine, reproduces the native runner's bits, so that
# a difference on another platform is that platform's binary
@pytest.mark.parametrize("platform,directory",
                         [("linux64", DIST), ("win64", DIST), ("aarch64-linux", AARCH64_DIST)])
def test_paper_runs_are_bit_identical_on_the_platform(platform, directory, linux_digests,
                                                      tmp_path):
    engine = cross_master.Engine(cross_master.PLATFORMS[platform], tmp_path)
    try:
        runs = list(digest.run_digests(directory, engine))
    finally:
        engine.close()
    assert len(runs) == len(linux_digests) == 24
    for got, want in zip(runs, linux_digests):
        # (example, mode, coupling, ctrl_derivatives, event count, SHA-256 of every array)
        assert got == want, f"{platform}: {got[:4]} differs from Linux x86-64"
