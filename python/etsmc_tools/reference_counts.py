"""Table I's reference columns: the event counts of the independent implementation
(:mod:`etsmc_tools.reference`) over the paper's 16 runs (V-A and V-B, four modes, the
'derivative' and 'hold' couplings), cached by content in ``reference_counts.json`` beside this
file so that the main job fills those columns without running reference.py (40-74 s per V-B
run).

The cache holds the counts and the key they were computed under: a digest of the code that
produces them (reference.py, examples.py) and of the numpy and scipy versions.  :func:`load`
returns the counts only while the key matches; the test command checks that it does, that
the FMUs give the same counts, and (``tests/python/test_reference_counts.py``) the V-B event
times against the reference's, which it runs once per content key and keeps in
``out/reference_cache/`` (the test command's cross-check, cached by content).
``python -m etsmc_tools.reference_counts --refresh`` recomputes the file (the 16 reference
runs, ``--jobs`` processes, through that local cache).
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import hashlib
import json
import os
import pathlib
import sys

CACHE = pathlib.Path(__file__).with_name("reference_counts.json")
# the event times of the reference runs, per content key (local, not committed)
RUN_CACHE = pathlib.Path(__file__).resolve().parents[2] / "out" / "reference_cache"
SOURCES = ("reference.py", "examples.py")
MODES = ("periodic", "outputSampling", "estimateSampling", "intermittent")
RUNS = [(ex, mode, coupling) for ex in ("va", "vb") for coupling in ("derivative", "hold") for mode in MODES]


def content_key() -> str:
    """Digest of what the counts depend on: the reference's code and its numerical libraries."""
    import numpy
    import scipy
    h = hashlib.sha256()
    here = pathlib.Path(__file__).parent
    for name in SOURCES:
        h.update(name.encode() + b"\0" + (here / name).read_bytes() + b"\0")
    h.update(f"numpy {numpy.__version__} scipy {scipy.__version__}".encode())
    return h.hexdigest()


def run_name(example: str, mode: str, coupling: str) -> str:
    return f"{example}/{mode}/{coupling}"


def load(path: pathlib.Path = CACHE) -> dict | None:
    """{run name: event count} if the cache was computed under the current content key."""
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if data.get("key") != content_key():
        return None
    return {k: int(v) for k, v in data["counts"].items()}


def event_times(example: str, mode: str, coupling: str, cache: pathlib.Path = RUN_CACHE):
    """The reference's event times of one run, from ``cache`` (local, by content key) or run
    and stored there."""
    import numpy as np
    f = cache / content_key()[:16] / f"{example}-{mode}-{coupling}.npy"
    if f.is_file():
        return np.load(f)
    from .reference import run_coupled
    et = np.asarray(run_coupled(example, mode, coupling)["event_times"])
    f.parent.mkdir(parents=True, exist_ok=True)
    tmp = f.with_suffix(f".{os.getpid()}.tmp.npy")
    np.save(tmp, et)
    os.replace(tmp, f)
    return et


def _count(run):
    return run_name(*run), int(event_times(*run).size)


def compute(jobs: int = 1, log=print) -> dict:
    """Runs the 16 reference runs (or takes their event times from the local cache); returns
    {run name: event count}."""
    counts = {}
    with cf.ProcessPoolExecutor(max_workers=jobs) as pool:
        # V-B first: the longest
        for name, n in pool.map(_count, sorted(RUNS, key=lambda r: r[0] != "vb")):
            counts[name] = n
            log(f"  reference {name}: {n} events")
    return counts


def write(counts: dict, path: pathlib.Path = CACHE) -> None:
    path.write_text(json.dumps({"key": content_key(), "counts": dict(sorted(counts.items()))}, indent=1) + "\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m etsmc_tools.reference_counts", description=__doc__.split("\n\n")[0])
    ap.add_argument("--refresh", action="store_true", help="recompute the cache (16 reference runs)")
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args(argv)
    if a.refresh:
        write(compute(a.jobs))
        print(f"wrote {CACHE}")
    counts = load()
    print("cache matches the current code" if counts is not None else
          "cache is stale or missing: run with --refresh")
    return 0 if counts is not None else 1


if __name__ == "__main__":
    sys.exit(main())
