"""A bitwise fingerprint of the paper's runs, for changes that must not move a bit (speed-ups).

``PYTHONPATH=python .venv/bin/python -m etsmc_tools.digest [DIST]`` runs the 16 paper runs
(Sections V-A and V-B, the four trigger modes, the semantics section 4 master and the hold-u
master) and the 8 with the plant's output derivatives handed to the controller, through the
native runner with the FMUs in DIST (default ``dist``), and prints per run its event count and
the first 16 hex digits of a SHA-256 over every recorded array, then ``TOTAL`` over all of them.
Compare the TOTAL line before and after a change: equal means every recorded value of every
run has the same bits.

``--platform win64`` or ``--platform aarch64-linux`` runs the same loops with the C master
built for that platform and the FMUs' binaries for it, under Wine or qemu-user
(:mod:`etsmc_tools.cross_master`): the same TOTAL as on Linux x86-64 means the platforms'
binaries compute the same bits.
"""

from __future__ import annotations

import argparse
import hashlib
import pathlib
import sys

import numpy as np

from . import cross_master, native
from .examples import ALL_MODES

COUPLINGS = [("derivative", False), ("hold", False), ("derivative", True)]


def run_digests(dist: pathlib.Path, engine=None):
    """Yields (example, mode, coupling, ctrl_derivatives, events, sha256 digest) per run;
    ``engine`` as for :func:`etsmc_tools.native.run` (None: this process's native runner)."""
    for example in ("va", "vb"):
        for mode in ALL_MODES:
            for coupling, ctrl_der in COUPLINGS:
                r = native.run_coupled(example, mode, coupling, ctrl_derivatives=ctrl_der,
                                       ctrl_path=str(dist / "etsmc.fmu"),
                                       plant_path=str(dist / "lti_plant.fmu"), engine=engine)
                h = hashlib.sha256()
                for key in sorted(r):
                    if isinstance(r[key], np.ndarray):
                        h.update(key.encode())
                        h.update(np.ascontiguousarray(r[key]).tobytes())
                yield example, mode, coupling, ctrl_der, r["event_times"].size, h.digest()


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="python -m etsmc_tools.digest")
    parser.add_argument("dist", nargs="?", default="dist", type=pathlib.Path)
    parser.add_argument("--platform", choices=sorted(cross_master.PLATFORMS),
                        help="run the FMUs' binaries for this platform with its C master")
    args = parser.parse_args(argv)
    engine = None
    if args.platform:
        engine = cross_master.Engine(cross_master.PLATFORMS[args.platform])
    total = hashlib.sha256()
    for example, mode, coupling, ctrl_der, events, digest in run_digests(args.dist, engine):
        total.update(digest)
        extra = " ctrl_derivatives" if ctrl_der else ""
        print(f"{example} {mode} {coupling}{extra}: {events} events, {digest.hex()[:16]}", flush=True)
    print("TOTAL", total.hexdigest())
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
