"""The fmpy tools' unzip directories (etsmc_tools.master.load) go with the process that made
them, also while its instances are alive; the pendulum's child, which leaves with os._exit,
removes them itself.  Each child gets a temporary directory of its own (TMPDIR), which must be
empty once it has ended."""

import json
import os
import pathlib
import subprocess
import sys

from etsmc_tools import pendulum

ROOT = pathlib.Path(__file__).resolve().parents[2]

CHILD = """
import json, os, sys
from etsmc_tools import master
ctrl = master.Slave(sys.argv[1], "controller")        # alive at exit
dirs = [master.load(p)[1] for p in sys.argv[1:]]
assert all(os.path.isdir(d) for d in dirs)
print(json.dumps([str(d) for d in dirs]))
"""


def test_unzip_directories_are_removed_at_exit(etsmc_fmu, plant_fmu, tmp_path):
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    env = dict(os.environ, PYTHONPATH=str(ROOT / "python"), TMPDIR=str(tmp))
    proc = subprocess.run([sys.executable, "-c", CHILD, str(etsmc_fmu), str(plant_fmu)],
                          capture_output=True, text=True, timeout=120, env=env)
    assert proc.returncode == 0, proc.stderr
    dirs = json.loads(proc.stdout.splitlines()[-1])
    assert [pathlib.Path(d).parent for d in dirs] == [tmp, tmp]
    assert list(tmp.iterdir()) == []


def test_the_pendulum_child_removes_its_unzip_directories(tmp_path, monkeypatch):
    fmu = pendulum.build_fmu(tmp_path / "fmu")
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setenv("TMPDIR", str(tmp))
    res = pendulum.run_in_child({"u": 0.5, "x0": [0.1, 0.0], "T": 0.1, "h": 1e-2,
                                 "plant_fmu": str(fmu)})
    assert res["ok"], res
    assert len(res["t"]) == 11
    assert list(tmp.iterdir()) == []
