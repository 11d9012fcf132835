"""Which study an output folder's results belong to: the study record ``DIR/study.json``.

A point's id (:func:`etsmc_sweep.study.point_id`) hashes everything that determines its
result: the :data:`etsmc_sweep.runner.POINT_SEMANTICS` of the runner, the example, T, h,
the coupling, the two FMUs' SHA-256, every fixed and swept value and the start values they
resolve to on each FMU.  A study is its table's columns and its set of point ids; its
fingerprint is the SHA-256 of both.  The first run into a folder records the fingerprint,
with the study's definition (to explain a refusal), in ``study.json``; every later run
compares before it writes anything:

* the same fingerprint: ``--resume`` continues the table; a plain run is refused (the
  table exists);
* another fingerprint, or a table with no record at all (``results.csv`` without
  ``study.json``, as sweeps that did not record their study left it): refused, with what
  differs and how to start a new folder.  The folder is not touched.
"""

from __future__ import annotations

import hashlib
import json
import os
import pathlib
import tempfile

RECORD = "study.json"
RESULTS = "results.csv"


class FolderError(RuntimeError):
    """The output folder holds results that are not this study's (or needs --resume)."""


def file_sha256(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def canonical_json(value) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"))


def make_record(definition: dict, columns: list[str], point_ids) -> dict:
    """The study record: fingerprint, number of points, columns, definition."""
    ids = sorted(point_ids)
    fingerprint = hashlib.sha256(canonical_json({"columns": list(columns),
                                                 "points": ids}).encode()).hexdigest()
    return {"fingerprint": fingerprint, "points": len(ids), "columns": list(columns),
            "definition": definition}


def read_record(directory) -> dict | None:
    path = pathlib.Path(directory) / RECORD
    if not path.is_file():
        return None
    try:
        rec = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise FolderError(f"{path} is not a readable study record ({exc}); "
                          f"start a new folder with --out NEW_DIR") from None
    if not isinstance(rec, dict) or "fingerprint" not in rec:
        raise FolderError(f"{path} is not a study record (no fingerprint); "
                          f"start a new folder with --out NEW_DIR")
    return rec


def _short(v) -> str:
    text = canonical_json(v)
    return text if len(text) <= 120 else text[:117] + "..."


def differences(recorded: dict, current: dict) -> list[str]:
    """What differs between two records, one line per setting (the definition's entries,
    one level deep, then the columns)."""
    old, new = recorded.get("definition", {}), current["definition"]
    lines = []
    for key in sorted(set(old) | set(new)):
        a, b = old.get(key), new.get(key)
        if isinstance(a, dict) and isinstance(b, dict):
            for sub in sorted(set(a) | set(b)):
                if a.get(sub) != b.get(sub):
                    lines.append(f"{key} {sub}: {_short(a.get(sub))} there, "
                                 f"{_short(b.get(sub))} here")
        elif a != b:
            lines.append(f"{key}: {_short(a)} there, {_short(b)} here")
    if recorded.get("columns") != current["columns"]:
        lines.append(f"columns: {_short(recorded.get('columns'))} there, "
                     f"{_short(current['columns'])} here")
    if not lines:
        lines.append("the points' start values (the example's defaults this code resolves "
                     "them to)")
    return lines


def check_folder(directory, record: dict, resume: bool) -> bool:
    """Read-only check of the folder against this study's record; raises FolderError.
    Returns True when the folder already holds this study's record."""
    d = pathlib.Path(directory)
    results = d / RESULTS
    has_rows = results.is_file() and results.stat().st_size > 0
    recorded = read_record(d)
    new_folder = f"start a new folder with --out NEW_DIR (or move {d} away to discard it)"
    if recorded is None:
        if has_rows:
            raise FolderError(
                f"{results} has no study record ({d / RECORD}): its rows cannot be matched "
                f"to this study (another study's, or a sweep that did not record its study); "
                f"{new_folder}")
        return False
    if recorded["fingerprint"] != record["fingerprint"]:
        what = "; ".join(differences(recorded, record))
        raise FolderError(
            f"{d} holds the results of another study ({recorded.get('points', '?')} points, "
            f"fingerprint {str(recorded['fingerprint'])[:16]}; this study: {record['points']} "
            f"points, {record['fingerprint'][:16]}). It differs in: {what}. Its rows are not "
            f"this study's results: {new_folder}")
    if has_rows and not resume:
        raise FolderError(f"{results} already holds results of this study: pass --resume "
                          f"to continue it, or {new_folder}")
    return True


def write_record(directory, record: dict) -> None:
    """Write study.json atomically and durably (before the first row of the table)."""
    d = pathlib.Path(directory)
    fd, tmp = tempfile.mkstemp(dir=d, prefix=f".{RECORD}.")
    with os.fdopen(fd, "w") as f:
        json.dump(record, f, indent=1, sort_keys=True)
        f.write("\n")
        f.flush()
        os.fsync(f.fileno())
    os.chmod(tmp, 0o644)
    os.replace(tmp, d / RECORD)
    dfd = os.open(d, os.O_RDONLY)
    try:
        os.fsync(dfd)
    finally:
        os.close(dfd)
