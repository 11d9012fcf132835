"""What a sweep ships to a Dask cluster: its Python code and the two FMUs.

A worker of someone else's cluster has the pinned third-party packages (``requirements.txt``)
and nothing of this repository: neither ``etsmc_sweep`` / ``etsmc_tools`` on its path nor the
FMU files at the client's paths.  The scheduler has neither, and it unpickles every task
(the function is named by module and name).  So a sweep registers two plugins:

* :class:`ShipCodePlugin` on the scheduler: the two packages as one zip of their ``.py``
  files, put first on the scheduler's ``sys.path`` (zipimport);
* :class:`ShipPlugin` on every worker, also one that joins later or is restarted by its
  nanny: the same zip, the FMUs as they are, and the native runner's one-file module
  ``etsmc_cosim`` when the client has it.  It writes them into the worker's local
  directory, content-addressed, puts the zip and the module's directory first on
  ``sys.path``, tells :mod:`etsmc_sweep.shipped` where the FMUs are (tasks name them by
  SHA-256, never by a path of the client's machine) and has :mod:`etsmc_sweep.runner` load
  them once.  Where the module does not import (another platform or CPython), the worker
  runs its points on the fmpy master, with the same results; :func:`engine_note` says so.

A worker drops any ``etsmc_*`` modules of another version it imported for an earlier sweep
(freeing their FMU instances), so that a long-lived cluster runs the code of the sweep that
uses it (one sweep at a time: two versions at once would take turns).  The plugin classes
must unpickle where this package is not (yet) importable, so the client registers this
module with ``cloudpickle.register_pickle_by_value`` (see :func:`plugins_for`): they travel
by value and need only the standard library and ``distributed``.
"""

from __future__ import annotations

import hashlib
import importlib
import io
import os
import pathlib
import sys
import tempfile
import zipfile

from distributed.diagnostics.plugin import SchedulerPlugin, WorkerPlugin

PACKAGES = ("etsmc_sweep", "etsmc_tools")
PLUGIN_NAME = "etsmc-ship"


def sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def code_zip(root: pathlib.Path | None = None) -> bytes:
    """The ``.py`` files of :data:`PACKAGES` as a deterministic zip (same code, same bytes)."""
    root = pathlib.Path(root or pathlib.Path(__file__).resolve().parents[1])
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for pkg in PACKAGES:
            for f in sorted((root / pkg).glob("*.py")):
                info = zipfile.ZipInfo(f"{pkg}/{f.name}", date_time=(1980, 1, 1, 0, 0, 0))
                info.compress_type = zipfile.ZIP_DEFLATED
                info.external_attr = 0o644 << 16
                z.writestr(info, f.read_bytes())
    return buf.getvalue()


def _write_once(path: pathlib.Path, data: bytes) -> None:
    """Write data to path unless it holds it already (atomically: a reader never sees half)."""
    if path.is_file() and path.stat().st_size == len(data) and sha256(path.read_bytes()) == sha256(data):
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".")
    with os.fdopen(fd, "wb") as f:
        f.write(data)
    os.replace(tmp, path)


def _loaded_code_sha() -> str | None:
    """The code version of the etsmc_* packages this process imported (None: none)."""
    pkg = next((sys.modules[p] for p in PACKAGES if p in sys.modules), None)
    if pkg is None:
        return None
    home = pathlib.Path(pkg.__file__).parents[1]     # a directory, or .../etsmc-code-<sha>.zip
    if home.name.startswith("etsmc-code-") and home.suffix == ".zip":
        return home.stem[len("etsmc-code-"):]
    return sha256(code_zip(home))[:16]


def _drop_modules() -> None:
    """Forget the etsmc_* modules of this process (an earlier sweep's), freeing its FMUs."""
    old_runner = sys.modules.get("etsmc_sweep.runner")
    if old_runner is not None:
        try:
            old_runner.free_all()
        except Exception:
            pass
    for name in [n for n in sys.modules if n.split(".")[0] in PACKAGES]:
        del sys.modules[name]


def _install_code(base: pathlib.Path, code: bytes, code_sha: str) -> pathlib.Path:
    """Make the shipped code the etsmc_* packages of this process; returns the files' directory."""
    root = base / "etsmc"
    loaded = _loaded_code_sha()
    if loaded == code_sha:     # this code already: a second sweep, or a worker of the client's
        return root
    zip_path = root / f"etsmc-code-{code_sha}.zip"
    _write_once(zip_path, code)
    if loaded is not None:
        _drop_modules()
    sys.path[:] = [p for p in sys.path if not os.path.basename(p).startswith("etsmc-code-")]
    sys.path.insert(0, str(zip_path))
    importlib.invalidate_caches()
    return root


def _local_directory(server) -> pathlib.Path:
    return pathlib.Path(getattr(server, "local_directory", None) or tempfile.gettempdir())


class ShipCodePlugin(SchedulerPlugin):
    """Puts the code zip on the scheduler's path, so that it can unpickle the tasks."""

    name = "etsmc-code"
    idempotent = True   # registered once per scheduler: see start

    def __init__(self, code: bytes):
        self.code = code
        self.code_sha = sha256(code)[:16]

    def start(self, scheduler=None):
        # any version names the task function alike: never replace the modules a scheduler
        # has (a LocalCluster's scheduler runs in the client's own process)
        if _loaded_code_sha() is None:
            _install_code(_local_directory(scheduler), self.code, self.code_sha)


class ShipPlugin(WorkerPlugin):
    """Ships the code zip and the FMUs; prepares each worker (see the module docstring)."""

    name = PLUGIN_NAME

    def __init__(self, code: bytes, fmus: dict[str, tuple[str, bytes]],
                 native: tuple[str, bytes] | None = None):
        self.code = code
        self.code_sha = sha256(code)[:16]
        # role ('ctrl', 'plant') -> (file name, bytes, sha256)
        self.fmus = {role: (name, data, sha256(data)) for role, (name, data) in fmus.items()}
        # the native runner's module file (name, bytes, sha256), if the client has one
        self.native = None if native is None else (native[0], native[1], sha256(native[1]))

    def setup(self, worker=None):
        root = _install_code(_local_directory(worker), self.code, self.code_sha)
        if self.native is not None:
            # before etsmc_tools.native is imported: it imports etsmc_cosim once
            name, data, digest = self.native
            module = root / "native" / digest[:16] / name
            _write_once(module, data)
            if str(module.parent) not in sys.path:
                sys.path.insert(0, str(module.parent))
                importlib.invalidate_caches()
        files = {}
        for role, (name, data, digest) in self.fmus.items():
            path = root / digest[:16] / name
            _write_once(path, data)
            files[role] = (digest, path)
        shipped = importlib.import_module("etsmc_sweep.shipped")
        shipped.register({digest: str(path) for digest, path in files.values()})
        shipped.runner.warm(files["ctrl"][1], files["plant"][1])

    def teardown(self, worker=None):
        runner = sys.modules.get("etsmc_sweep.runner")
        if runner is not None:
            runner.free_all()


def plugins_for(ctrl_path, plant_path) -> tuple[ShipCodePlugin, ShipPlugin, dict]:
    """The scheduler and worker plugins for these FMUs, and the task settings naming them."""
    import cloudpickle

    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    code = code_zip()
    ctrl_path, plant_path = pathlib.Path(ctrl_path), pathlib.Path(plant_path)
    from etsmc_tools import native

    module = pathlib.Path(native.MODULE_PATH) if native.MODULE_PATH else None
    worker = ShipPlugin(code, {"ctrl": (ctrl_path.name, ctrl_path.read_bytes()),
                               "plant": (plant_path.name, plant_path.read_bytes())},
                        native=(module.name, module.read_bytes()) if module else None)
    settings = {"ctrl_sha": worker.fmus["ctrl"][2], "plant_sha": worker.fmus["plant"][2]}
    return ShipCodePlugin(code), worker, settings

def run_tasks(points: list[dict], settings: dict) -> list[dict]:
    """The task a sweep submits: :func:`etsmc_sweep.shipped.run_points` of the shipped code."""
    from etsmc_sweep import shipped

    return shipped.run_points(points, settings)


def engine_note(continuous: bool = False) -> str:
    """On a worker: why it runs points on the fmpy master ('' when the native runner imports
    and, for ``continuous`` points, has its Model Exchange loop)."""
    from etsmc_sweep import me_points, runner

    return runner.ENGINE_NOTE or (me_points.ENGINE_NOTE if continuous else "")
