"""Points to tasks and results to rows: several points per Dask task, rows committed in groups.

A point of the V-A example takes about 10 ms on the native runner, the same order as what
one Dask task costs around it (scheduling, a round trip, the result's transfer) and as one
``fsync`` of the table.  So the sweep sends the points in batches that shrink as the sweep
goes (:func:`batch_sizes`, guided self-scheduling: each task takes a fixed share of the
points left, so the first tasks are large and the last ones small enough that every worker
is busy to the end) and commits every group of results that arrived together with one write
and one ``fsync`` (:meth:`etsmc_sweep.store.ResultStore.append_rows`).

Crash safety is unchanged: a row reaches the table only once its point has finished, in
one write with the other rows of its group, so a crash loses no point that is in the table;
what a killed client loses are points computed but not yet written, which ``--resume``
runs (once).  A batch whose task fails as a whole (a point that kills its worker: Dask's
``KilledWorker``) is split into single-point tasks, run one at a time, so that only the
point that crashes becomes an error row.

A continuous-monitoring point (both FMUs in Model Exchange) takes about a second, far more
than a task's overhead: each is a task of its own (:func:`chunks`), and its tasks are
interleaved with the batches of the Co-Simulation points so that both kinds spread over the
workers to the end.
"""

from __future__ import annotations

import collections
import math

from . import me_points, shipping

MAX_BATCH = 128            # points per task at most (about 1.3 s of V-A work)
SHARE = 4                  # a task takes at most 1 / (SHARE x workers) of the points left
MIN_TASK_STEPS = 120_000   # a batch steps at least this much (about 40 ms) while points last


def batch_sizes(n_points: int, n_workers: int, steps_per_point: int) -> list[int]:
    """The sizes of the batches of ``n_points`` Co-Simulation points, in submission order:
    each the points left over ``SHARE`` times the workers, at most ``MAX_BATCH`` and at least
    what steps ``MIN_TASK_STEPS`` (so that a task's cost around it stays small against its
    work), but never so large that a worker gets fewer than two tasks (a small study of
    short points still spreads over the workers, one of long points gets a task per point)."""
    workers = max(n_workers, 1)
    smallest = max(1, min(MIN_TASK_STEPS // max(steps_per_point, 1), n_points // (2 * workers)))
    share = workers * SHARE
    sizes, left = [], n_points
    while left > 0:
        k = min(left, max(smallest, min(MAX_BATCH, left // share)))
        sizes.append(k)
        left -= k
    return sizes


def chunks(todo: list[dict], n_workers: int, steps_per_point: int) -> list[list[dict]]:
    """The tasks' points: the Co-Simulation points in batches of :func:`batch_sizes`, every
    continuous point alone, the two kinds interleaved."""
    cs = [p for p in todo if p.get("coupling") != me_points.CONTINUOUS]
    me = [[p] for p in todo if p.get("coupling") == me_points.CONTINUOUS]
    batches, start = [], 0
    for k in batch_sizes(len(cs), n_workers, steps_per_point):
        batches.append(cs[start:start + k])
        start += k
    out = []
    for i in range(max(len(batches), len(me))):
        out.extend(kind[i] for kind in (me, batches) if i < len(kind))
    return out


def _task_point(p: dict) -> dict:
    return {"id": p["id"], "coupling": p.get("coupling"), "overrides": p["overrides"]}


def _failed_row(pid: str, exc: BaseException) -> dict:
    return {"id": pid, "status": "error", "wall": math.nan, "cpu": math.nan, "worker": "",
            "error": f"{type(exc).__name__}: {exc}"}


def run_points(client, todo: list[dict], settings: dict, store, n_workers: int,
               written: set, on_rows=None) -> None:
    """Run ``todo`` on ``client``'s cluster into ``store``, adding the ids written to
    ``written`` as they are committed; ``on_rows(rows)`` after each group (progress).
    Interrupted, it cancels what it submitted."""
    from distributed import as_completed

    batches = {}
    futures = []

    def submit(chunk, key):
        fut = client.submit(shipping.run_tasks, [_task_point(p) for p in chunk], settings,
                            key=key, pure=False)
        batches[fut.key] = chunk
        futures.append(fut)
        return fut

    steps = int(round(settings["T"] / settings["h"]))
    for chunk in chunks(todo, n_workers, steps):
        submit(chunk, f"etsmc-points-{chunk[0]['id']}-{len(chunk)}")
    done = as_completed(list(futures))
    # the points of failed batches, run one task at a time: a worker that one of them kills
    # holds no other of them, so each death is charged to the point that caused it
    suspects: collections.deque = collections.deque()
    suspect_key = None
    try:
        for group in done.batches():
            rows = []
            for fut in group:
                chunk = batches.pop(fut.key)
                if fut.key == suspect_key:
                    suspect_key = None
                try:
                    results = fut.result()
                except Exception as exc:   # e.g. KilledWorker: a point crashed its worker
                    if len(chunk) > 1:     # find which: one task per point
                        suspects.extend(chunk)
                        fut.release()
                        continue
                    results = [_failed_row(chunk[0]["id"], exc)]
                fut.release()
                for p, row in zip(chunk, results):
                    row.update(p["params"])
                    rows.append(row)
            if suspect_key is None and suspects:
                p = suspects.popleft()
                suspect = submit([p], f"etsmc-point-{p['id']}")
                suspect_key = suspect.key
                done.add(suspect)
            if rows:
                store.append_rows(rows)
                written.update(r["id"] for r in rows)
                if on_rows is not None:
                    on_rows(rows)
    finally:
        client.cancel(futures)
