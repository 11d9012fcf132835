"""The results table: an append-only CSV, one physical line per finished point.

Crash safety: the rows that arrived together (a group: see :meth:`ResultStore.append_rows`)
are formatted completely in memory and written with ONE ``os.write`` on an ``O_APPEND``
descriptor, then ``fsync``-ed, before the next results are taken; the error message is
folded to one line, so every complete line is one complete row.  What a crash can leave is
therefore at most a torn LAST line (no final newline).  Reading ignores it;
opening for ``--resume`` cuts it off (so the point is run again, once).  A complete line
that does not parse (wrong number of fields, no id) is ignored and reported as well.  Each
point's id is a hash of everything that determines its result (``study.point_id``), so
resuming submits exactly the ids not yet in the table.  The folder is one study's: before
anything is written, :func:`etsmc_sweep.identity.check_folder` compares the study record
``study.json`` with this study's and refuses another study's folder untouched; a new
folder gets the record before its first row.  A lock file keeps two sweeps from writing
one table.
"""

from __future__ import annotations

import csv
import fcntl
import io
import math
import os
import pathlib

from .identity import check_folder, write_record

TAIL_COLUMNS = ["status", "error", "wall", "cpu", "worker"]


class StoreError(RuntimeError):
    pass


def _fmt(v) -> str:
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ("nan" if math.isnan(v) else ("inf" if v > 0 else "-inf"))
    if isinstance(v, list):
        return repr(v)
    if v is None:
        return ""
    return " ".join(str(v).split())   # one physical line


def read_table(path) -> tuple[list[str] | None, list[dict], dict]:
    """(header, rows, info) of a table; info: torn_bytes, bad_lines, duplicates, valid_end."""
    path = pathlib.Path(path)
    info = {"torn_bytes": 0, "bad_lines": 0, "duplicates": 0, "valid_end": 0}
    if not path.exists():
        return None, [], info
    data = path.read_bytes()
    end = data.rfind(b"\n") + 1          # everything after the last newline is a torn row
    info["torn_bytes"] = len(data) - end
    info["valid_end"] = end
    lines = data[:end].decode("utf-8", "replace").splitlines()
    if not lines:
        return None, [], info
    header = next(csv.reader([lines[0]]))
    rows, seen = [], set()
    for line in lines[1:]:
        try:
            fields = next(csv.reader([line]))
        except (csv.Error, StopIteration):
            info["bad_lines"] += 1
            continue
        if len(fields) != len(header) or not fields[0]:
            info["bad_lines"] += 1
            continue
        row = dict(zip(header, fields))
        if row.get("status") not in ("ok", "error"):
            info["bad_lines"] += 1
            continue
        if row["id"] in seen:
            info["duplicates"] += 1
            continue
        seen.add(row["id"])
        rows.append(row)
    return header, rows, info


class ResultStore:
    def __init__(self, directory, columns: list[str], record: dict, resume: bool = False):
        """Open DIR's table for this study (``record``: :func:`etsmc_sweep.identity.make_record`);
        raises :class:`etsmc_sweep.identity.FolderError` before touching DIR when it holds
        another study's results (or this study's, without ``resume``)."""
        self.dir = pathlib.Path(directory)
        self._lock = None
        check_folder(self.dir, record, resume)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.path = self.dir / "results.csv"
        self.columns = list(columns)
        self._lock = open(self.dir / ".lock", "a")
        try:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self._lock.close()
            self._lock = None
            raise StoreError(f"{self.dir}: another sweep is writing this table") from None
        try:   # again under the lock: a sweep that started meanwhile may have recorded its study
            self.new_record = not check_folder(self.dir, record, resume)
        except Exception:
            self.close()
            raise
        if self.new_record:
            write_record(self.dir, record)
        self.info = {"torn_bytes": 0, "bad_lines": 0, "duplicates": 0}
        self.done: dict[str, dict] = {}
        if self.path.exists() and self.path.stat().st_size > 0:
            header, rows, info = read_table(self.path)
            self.info = info
            if header is not None and header != self.columns:
                self.close()
                raise StoreError(f"{self.path}: its columns {header} are not this study's "
                                 f"{self.columns}")
            if info["torn_bytes"]:
                with open(self.path, "r+b") as f:     # cut the torn last line off
                    f.truncate(info["valid_end"])
                    os.fsync(f.fileno())
            self.done = {r["id"]: r for r in rows}
        self.fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        if os.fstat(self.fd).st_size == 0:
            self._write(self.columns)

    def _write(self, *lines):
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        for values in lines:
            writer.writerow([_fmt(v) for v in values])
        data = buf.getvalue().encode("utf-8")
        while data:   # one write for a regular file; the loop only guards a short write
            data = data[os.write(self.fd, data):]
        os.fsync(self.fd)

    def append(self, row: dict):
        return self.append_rows([row]) == 1

    def append_rows(self, rows: list[dict]) -> int:
        """Commit a group of rows: one write, one fsync; a row whose id the table holds
        already (or that the group repeats) is skipped.  Returns the number written."""
        new = []
        for row in rows:
            if row["id"] in self.done:        # never write a point twice
                continue
            self.done[row["id"]] = {c: _fmt(row.get(c, "")) for c in self.columns}
            new.append([row.get(c, "") for c in self.columns])
        if new:
            self._write(*new)
        return len(new)

    def close(self):
        if getattr(self, "fd", None) is not None:
            os.close(self.fd)
            self.fd = None
        if self._lock is not None:
            try:
                fcntl.flock(self._lock, fcntl.LOCK_UN)
            finally:
                self._lock.close()
                self._lock = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
