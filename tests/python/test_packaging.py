"""pyproject.toml declares what the Python packages need (fmpy and numpy for a user of the
FMUs, the rest as extras); requirements.txt pins the set that scripts/setup installs. Every
requirement of the one is pinned by the other, at a version its specifier admits, and the
pinned set has nothing the project does not declare."""

from __future__ import annotations

import pathlib
import tomllib

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

ROOT = pathlib.Path(__file__).resolve().parents[2]
PROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]


def pinned() -> dict[str, str]:
    out = {}
    for line in (ROOT / "requirements.txt").read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            req = Requirement(line)
            (spec,) = req.specifier
            assert spec.operator == "==", f"requirements.txt pins exactly: {line}"
            out[canonicalize_name(req.name)] = spec.version
    return out


def declared() -> dict[str, list[Requirement]]:
    reqs = {"": [Requirement(r) for r in PROJECT["dependencies"]]}
    for extra, items in PROJECT["optional-dependencies"].items():
        reqs[extra] = [Requirement(r) for r in items]
    return reqs


def test_the_user_needs_fmpy_and_numpy_only():
    names = {canonicalize_name(r.name) for r in declared()[""]}
    assert names == {"fmpy", "numpy"}


def test_requirements_pin_what_pyproject_declares():
    pins = pinned()
    own = canonicalize_name(PROJECT["name"])
    seen = set()
    for extra, reqs in declared().items():
        for req in reqs:
            name = canonicalize_name(req.name)
            if name == own:
                assert req.extras <= set(PROJECT["optional-dependencies"]), req
                continue
            seen.add(name)
            assert name in pins, f"{req} ({extra or 'dependencies'}) is not pinned in requirements.txt"
            assert req.specifier.contains(pins[name]), f"requirements.txt pins {name}=={pins[name]}, outside {req}"
    assert set(pins) == seen, f"pinned but not declared in pyproject.toml: {set(pins) - seen}"
