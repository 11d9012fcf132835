"""Shared fixtures of the Python test suite.

The FMUs are taken from $ETSMC_DIST (default: dist/ of this repository).  A missing FMU is a test
FAILURE, not a skip: the test command builds them first
(``cargo run --release -p packaging -- --out dist``), so a missing file means the build
is broken.  Tests of reference.py alone do not request these fixtures.

Long coupled runs are memoised per session (``ref_run`` / ``fmu_run``) so that several
tests can look at the same 30 s Section V-A run without paying for it twice.
"""

from __future__ import annotations

import os
import pathlib
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))

from etsmc_tools import master, reference  # noqa: E402


def _dist() -> pathlib.Path:
    return pathlib.Path(os.environ.get("ETSMC_DIST", str(ROOT / "dist")))


@pytest.fixture(scope="session")
def dist() -> pathlib.Path:
    return _dist()


def _require(path: pathlib.Path) -> pathlib.Path:
    if not path.is_file():
        pytest.fail(f"FMU {path} is missing: build it with "
                    f"`cargo run --release -p packaging -- --out dist` (or set ETSMC_DIST)",
                    pytrace=False)
    return path


@pytest.fixture(scope="session")
def etsmc_fmu(dist) -> pathlib.Path:
    p = _require(dist / "etsmc.fmu")
    os.environ["ETSMC_DIST"] = str(dist)
    return p


@pytest.fixture(scope="session")
def plant_fmu(dist) -> pathlib.Path:
    p = _require(dist / "lti_plant.fmu")
    os.environ["ETSMC_DIST"] = str(dist)
    return p


@pytest.fixture(scope="session")
def ref_run():
    """memoised reference.run_coupled(example, mode, coupling, T=None, h=None)."""
    cache = {}

    def get(example="va", mode="estimateSampling", coupling="derivative", T=None, h=None):
        key = (example, mode, coupling, T, h)
        if key not in cache:
            cache[key] = reference.run_coupled(example, mode, coupling, T=T, h=h)
        return cache[key]

    return get


@pytest.fixture(scope="session")
def fmu_run(etsmc_fmu, plant_fmu):
    """memoised master.run_coupled(example, mode, coupling, T=None, h=None) over the FMUs."""
    cache = {}

    def get(example="va", mode="estimateSampling", coupling="derivative", T=None, h=None):
        key = (example, mode, coupling, T, h)
        if key not in cache:
            cache[key] = master.run_coupled(example, mode, coupling, T=T, h=h,
                                            ctrl_path=etsmc_fmu, plant_path=plant_fmu)
        return cache[key]

    return get
