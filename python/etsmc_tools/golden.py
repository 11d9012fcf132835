"""Regenerate the golden regression CSVs: ``python -m etsmc_tools.golden [--out DIR]``.

One file per trigger mode, ``va_<mode>.csv``: the Section V-A run over the FMUs (semantics section 4
derivative master, 30 s, h = 1 ms), decimated to every ``--every`` steps (default 100:
0.1 s), columns t, x[1], x[2], y, u, yhat, shat, omega, eventCount.  Header lines start
with '#' and record the generator, the FMUs' GUIDs and SHA-256 and the decimation.

Regenerate ON PURPOSE only, after a change of the FMUs' numerics was reviewed; the test
(tests/python/test_golden.py) says which column moved first, and when.
"""

from __future__ import annotations

import argparse
import datetime
import hashlib
import pathlib
import sys
import time

import numpy as np

from . import master
from .examples import ALL_MODES

COLUMNS = ["t", "x[1]", "x[2]", "y", "u", "yhat", "shat", "omega", "eventCount"]
DEFAULT_OUT = pathlib.Path(__file__).resolve().parents[2] / "tests" / "python" / "golden"


def columns_of(run, every: int) -> np.ndarray:
    idx = np.arange(0, run["meta"]["N"] + 1, every)
    return np.column_stack([run["t"][idx], run["x"][idx, 0], run["x"][idx, 1], run["y"][idx],
                            run["u"][idx], run["yhat"][idx], run["shat"][idx], run["omega"][idx],
                            run["eventCount"][idx].astype(float)])


def read(path) -> tuple[dict, dict]:
    """(header fields, {column: array}) of a golden CSV."""
    meta, rows, names = {}, [], None
    with open(path) as f:
        for line in f:
            if line.startswith("#"):
                if ":" in line:
                    k, v = line[1:].split(":", 1)
                    meta[k.strip()] = v.strip()
            elif names is None:
                names = line.strip().split(",")
            elif line.strip():
                rows.append([float(v) for v in line.split(",")])
    data = np.array(rows)
    return meta, {n: data[:, i] for i, n in enumerate(names)}


def _sha(path):
    return hashlib.sha256(pathlib.Path(path).read_bytes()).hexdigest()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=pathlib.Path, default=DEFAULT_OUT)
    ap.add_argument("--every", type=int, default=100)
    ap.add_argument("--modes", nargs="*", default=ALL_MODES)
    a = ap.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)
    ctrl, plant = master.fmu_path("etsmc"), master.fmu_path("lti_plant")
    md_c, _ = master.load(ctrl)
    md_p, _ = master.load(plant)
    for mode in a.modes:
        t0 = time.perf_counter()
        run = master.run_coupled("va", mode, "derivative")
        data = columns_of(run, a.every)
        path = a.out / f"va_{mode}.csv"
        header = [
            f"generator: python -m etsmc_tools.golden (decimation every {a.every} steps)",
            f"date: {datetime.datetime.now(datetime.timezone.utc).isoformat(timespec='seconds')}",
            f"example: va; mode: {mode}; coupling: derivative; T: {run['meta']['T']}; h: {run['meta']['h']}",
            f"etsmc: {md_c.guid} sha256 {_sha(ctrl)}",
            f"lti_plant: {md_p.guid} sha256 {_sha(plant)}",
            f"events: {int(run['eventCount'][-1])}",
        ]
        with open(path, "w") as f:
            for line in header:
                f.write(f"# {line}\n")
            f.write(",".join(c.replace("[", "").replace("]", "") for c in COLUMNS) + "\n")
            for row in data:
                f.write(",".join(f"{v:.17g}" for v in row) + "\n")
        print(f"{path}: {len(data)} rows, {int(run['eventCount'][-1])} events "
              f"({time.perf_counter() - t0:.1f} s)", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
