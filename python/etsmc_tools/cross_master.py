"""The native runner's coupling loops on the FMUs' other platforms: the C master
``platforms/loop_master.c`` built for Windows x64 (MinGW-w64, run under Wine) or Linux
aarch64 (the GNU cross toolchain, run under qemu-user) drives the FMUs' binaries for that
platform.

:class:`Engine` is an ``engine`` for :func:`etsmc_tools.native.run`: it takes the same run
configuration as the native runner, resolves names to value references from the
modelDescription (fmpy's reader), writes the plan the C master reads and returns the recorded
signals as the native runner does.  ``python -m etsmc_tools.digest --platform NAME`` uses it.

Where the binaries are (docs/platforms.md): ``win64`` in the multi-platform archives of
``dist/``; for Linux aarch64, FMI 2.0 importers (fmpy) look in ``binaries/linux64`` on that
machine too, so its binaries are in their own archives under ``dist/aarch64-linux/``.
``linux64`` runs the C master on this machine (to show it gives the native runner's bits).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import pathlib
import shutil
import struct
import subprocess
import tempfile
import tomllib
import zipfile

from fmpy import read_model_description

ROOT = pathlib.Path(__file__).resolve().parents[2]
SOURCE = ROOT / "platforms" / "loop_master.c"
AARCH64_SYSROOT = "/usr/aarch64-linux-gnu"
WINE = "/usr/lib/wine/wine64"   # Debian's wine64 (not on PATH)
WINESERVER = "/usr/lib/wine/wineserver"


@dataclasses.dataclass(frozen=True)
class Platform:
    """One platform the FMUs ship binaries for, and how this machine runs its programs."""
    name: str
    binaries: str           # the FMU's binaries/ directory holding this platform's library
    suffix: str             # shared library file suffix
    compiler: list          # C compiler command for the master
    emulator: list          # command prefix that runs the platform's programs here
    windows_paths: bool     # programs see host paths through Wine's Z: drive

    def path(self, p) -> str:
        """``p`` as the platform's programs name it."""
        p = str(pathlib.Path(p).resolve())
        return "Z:" + p.replace("/", "\\") if self.windows_paths else p

    def uri(self, p) -> str:
        """file URI of directory ``p`` as the platform's programs name it."""
        p = str(pathlib.Path(p).resolve())
        return "file:///Z:" + p if self.windows_paths else "file://" + p


PLATFORMS = {
    # the C master on this machine: shows that it reproduces the native runner's bits
    "linux64": Platform("linux64", "linux64", ".so", ["cc"], [], False),
    "win64": Platform("win64", "win64", ".dll", ["x86_64-w64-mingw32-gcc", "-static"],
                      [WINE], True),
    "aarch64-linux": Platform("aarch64-linux", "linux64", ".so",
                              ["aarch64-linux-gnu-gcc"], ["qemu-aarch64", "-L", AARCH64_SYSROOT],
                              False),
}


def fmi2_headers() -> pathlib.Path:
    """The FMI 2.0 headers of the fmi-sys release in Cargo.lock (the ones the FMUs are built
    against), in cargo's registry sources."""
    lock = tomllib.loads((ROOT / "Cargo.lock").read_text())
    version = next(p["version"] for p in lock["package"] if p["name"] == "fmi-sys")
    cargo_home = pathlib.Path(os.environ.get("CARGO_HOME", pathlib.Path.home() / ".cargo"))
    for src in sorted(cargo_home.glob(f"registry/src/*/fmi-sys-{version}")):
        if (src / "fmi-standard2" / "headers" / "fmi2Functions.h").is_file():
            return src / "fmi-standard2" / "headers"
    raise FileNotFoundError(f"fmi-sys {version} sources are not in {cargo_home}/registry/src "
                            "(cargo fetches them in any build of the workspace)")


def build_master(platform: Platform, out_dir: pathlib.Path) -> pathlib.Path:
    """Compiles the C master for ``platform`` into ``out_dir``."""
    exe = out_dir / ("loop_master.exe" if platform.windows_paths else "loop_master")
    libs = [] if platform.windows_paths else ["-ldl"]
    subprocess.run(platform.compiler + ["-O2", "-std=c99", "-Wall", "-Wextra", "-Werror",
                                        "-I", str(fmi2_headers()), str(SOURCE), "-o", str(exe)]
                   + libs, check=True)
    return exe


def wine_environment(prefix: pathlib.Path) -> dict:
    """Environment for Wine with its own prefix, quiet, without the Mono/Gecko installers."""
    return dict(os.environ, WINEPREFIX=str(prefix), WINEDEBUG="-all",
                WINEDLLOVERRIDES="mscoree,mshtml=")


def _bits(v: float) -> str:
    return "%016x" % struct.unpack("<Q", struct.pack("<d", v))[0]


def _real(value) -> float:
    """A Real start value of the run configuration (non-finite ones come as strings)."""
    if isinstance(value, str):
        v = float(value)
        if math.isfinite(v):
            raise ValueError(f"{value!r} is not a Real value")
        return v
    return float(value)


class Engine:
    """Runs native-runner configurations with the C master on ``platform``."""

    def __init__(self, platform: Platform, work_dir=None):
        self.platform = platform
        self._own_dir = work_dir is None
        self.dir = pathlib.Path(work_dir or tempfile.mkdtemp(prefix=f"cross-{platform.name}-"))
        self.dir.mkdir(parents=True, exist_ok=True)
        self.exe = build_master(platform, self.dir)
        self.env = None
        if platform.windows_paths:
            # a new prefix, and its server kept up until close() (else every program pays
            # for its start); Wine's services hold the stdio they inherit, so none is given
            self.env = wine_environment(self.dir / "wineprefix")
            quiet = dict(stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL, env=self.env)
            (self.dir / "wineprefix").mkdir(exist_ok=True)
            subprocess.run([WINESERVER, "-p"], check=True, **quiet)
            subprocess.run([WINE, "wineboot", "--init"], check=True, **quiet)
        self._fmus: dict = {}

    def close(self):
        if self.env is not None:
            subprocess.run([WINESERVER, "-k"], env=self.env, check=False)
        if self._own_dir:
            shutil.rmtree(self.dir, ignore_errors=True)

    def command(self, *args) -> list:
        """The command line that runs ``args[0]`` (a program built for the platform) here."""
        return self.platform.emulator + [str(a) for a in args]

    def _fmu(self, path):
        """(variables by name, library, GUID, resource URI) of an FMU, extracted once."""
        path = pathlib.Path(path).resolve()
        st = path.stat()
        key = (str(path), st.st_mtime_ns, st.st_size)
        if key not in self._fmus:
            md = read_model_description(str(path))
            identifier = md.coSimulation.modelIdentifier
            out = self.dir / f"fmu{len(self._fmus)}"
            with zipfile.ZipFile(path) as z:
                z.extractall(out)
            library = out / "binaries" / self.platform.binaries / (identifier + self.platform.suffix)
            if not library.is_file():
                raise FileNotFoundError(f"{path} has no {self.platform.name} binary "
                                        f"(binaries/{self.platform.binaries}/{library.name})")
            variables = {v.name: v for v in md.modelVariables}
            self._fmus[key] = (variables, library, md.guid, out / "resources")
        return self._fmus[key]

    def plan(self, cfg: dict, ctrl_path, plant_path) -> str:
        """The C master's plan for the run configuration ``cfg`` (see loop_master.c)."""
        if cfg.get("changes"):
            raise ValueError("the C master applies no changes during a run")
        fmus = [self._fmu(ctrl_path), self._fmu(plant_path)]
        roles = {"controller": 0, "plant": 1}

        def lookup(full):
            role, _, name = full.partition(".")
            if role not in roles or name not in fmus[roles[role]][0]:
                raise ValueError(f"{full!r}: no such variable")
            return roles[role], fmus[roles[role]][0][name]

        lines = []
        for role, (_, library, guid, resources) in enumerate(fmus):
            lines.append(f"fmu {role} {self.platform.path(library)} {guid} "
                         f"{self.platform.uri(resources)}")
        lines.append(f"grid {_bits(cfg['t0'])} {_bits(cfg['h'])} {cfg['steps']} "
                     f"{int(cfg['set_stop_time'])}")
        lines.append(f"coupling {int(cfg['coupling'] == 'derivative')} "
                     f"{int(cfg['ctrl_derivatives'])}")
        for src, dst in cfg["connections"]:
            (_, vs), (rd, vd) = lookup(src), lookup(dst)
            if vs.type != "Real" or vd.type != "Real":
                raise ValueError(f"{src} -> {dst}: the C master connects Real variables only")
            lines.append(f"link {rd} {vs.valueReference} {vd.valueReference}")
        for full, value in cfg["start"]:
            role, v = lookup(full)
            if v.type == "Real":
                lines.append(f"start {role} r {v.valueReference} {_bits(_real(value))}")
            elif v.type in ("Integer", "Enumeration"):
                lines.append(f"start {role} i {v.valueReference} {int(value)}")
            elif v.type == "Boolean":
                lines.append(f"start {role} b {v.valueReference} {int(bool(value))}")
            else:
                raise ValueError(f"{full}: the C master sets Real, Integer and Boolean only")
        for full in cfg["record"]:
            role, v = lookup(full)
            kind = {"Real": "r", "Integer": "i", "Enumeration": "i", "Boolean": "b"}.get(v.type)
            if kind is None:
                raise ValueError(f"{full}: {v.type} variables are not recorded")
            lines.append(f"record {role} {kind} {v.valueReference}")
        return "\n".join(lines) + "\n"

    def run(self, cfg_json: str, ctrl_path, plant_path) -> dict:
        """Runs one configuration; returns {"status", "error", "signals": {name: bytes}}
        as ``etsmc_cosim.Runner.run`` does."""
        cfg = json.loads(cfg_json)
        cfg.setdefault("t0", 0.0)
        plan = self.dir / "plan.txt"
        out = self.dir / "signals.bin"
        plan.write_text(self.plan(cfg, ctrl_path, plant_path))
        log = self.dir / "stderr.txt"
        with open(log, "w") as err:
            proc = subprocess.run(self.command(self.exe, self.platform.path(plan),
                                               self.platform.path(out)),
                                  env=self.env, stdin=subprocess.DEVNULL,
                                  stdout=subprocess.DEVNULL, stderr=err)
        message = log.read_text().strip()
        if proc.returncode not in (0, 1):
            raise RuntimeError(f"loop_master on {self.platform.name} failed "
                               f"({proc.returncode}): {message}")
        data = out.read_bytes()
        points = cfg["steps"] + 1
        size = 8 * points
        signals = {name: data[k * size:(k + 1) * size] for k, name in enumerate(cfg["record"])}
        return {"status": "ok" if proc.returncode == 0 else "error",
                "error": message, "signals": signals}
