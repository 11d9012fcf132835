"""``scripts/sweep STUDY.toml [--out DIR] [--workers N] [--scheduler ADDRESS] [--resume]``

Runs the points of a study (see :mod:`etsmc_sweep.study`) as Dask tasks of a few points
each (:mod:`etsmc_sweep.dispatch`): by default on an embedded ``LocalCluster`` (worker processes, one thread each, one per core), or on an
existing cluster given by ``--scheduler tcp://HOST:PORT``.  Either way the workers need only
the pinned third-party packages: the code and the FMU files travel with the sweep
(:mod:`etsmc_sweep.shipping`).  Results are written to
``DIR/results.csv`` as they arrive (``as_completed``), each group of rows that arrived
together in one fsync-ed write; an interrupted sweep continues with ``--resume``.  At the end: ``DIR/pareto.png`` (events
against the integral of y^2 per trigger mode, Pareto fronts marked) and ``DIR/summary.txt``.

Before any point is submitted, every start value is checked against both FMUs'
modelDescription.xml (:mod:`etsmc_sweep.variables`) and the output folder against the
study record (:mod:`etsmc_sweep.identity`: a folder holds one study's results).

Exit status: 0 every point of the study is ok; 3 the sweep ran but some points failed
(their rows, with the error, are in the table); 2 the study could not run (a bad study
file or option, a missing FMU, a start value the FMUs refuse, a folder of another study,
workers that could not be prepared); 130 interrupted (continue with --resume).
"""

from __future__ import annotations

import argparse
import os
import pathlib
import resource
import shutil
import signal
import sys
import time

from etsmc_tools import master

from . import dispatch, me_points, report, runner, shipping
from .identity import FolderError, file_sha256, make_record
from .store import TAIL_COLUMNS, ResultStore, StoreError, read_table
from .study import Study, StudyError
from .variables import FmuVariables, check_points

EXIT_OK = 0
EXIT_CANNOT_RUN = 2
EXIT_POINTS_FAILED = 3
EXIT_INTERRUPTED = 130

# The embedded LocalCluster's Dask settings, for a machine whose cores the workers fill,
# where every wake-up of a Dask process is taken from the points (docs/sweeps.md):
# * a worker's statistical profiler samples the stacks of its threads 100 times a second
#   for a dashboard this cluster does not have: off;
# * every process's event loop ticks 50 times a second to notice when it was blocked: once a
#   second (at 20 ms an idle cluster of 2 workers spent 4 to 7 % of a core in the client
#   with the scheduler and 2 to 3 % in each worker; at 1 s, about 1 % and 0.5 %).
# Workers of a cluster started elsewhere keep their own settings.
LOCAL_CLUSTER_CONFIG = {"distributed.worker.profile.enabled": False,
                        "distributed.admin.tick.interval": "1s"}


def parse_args(argv=None):
    ap = argparse.ArgumentParser(prog="scripts/sweep", description=__doc__.split("\n\n")[1],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("study", help="study file (TOML)")
    ap.add_argument("--out", help="output directory (default out/sweeps/<study name>)")
    ap.add_argument("--workers", type=int, default=None,
                    help="LocalCluster worker processes (default: one per core)")
    ap.add_argument("--scheduler", help="address of an existing Dask scheduler to use instead")
    ap.add_argument("--resume", action="store_true",
                    help="continue the table in --out: run only the points not in it yet")
    ap.add_argument("--limit", type=int, default=None,
                    help="run only the first N points of the study (a subset; same ids)")
    ap.add_argument("--dist", default=None,
                    help="directory of etsmc.fmu and lti_plant.fmu (default $ETSMC_DIST or dist/)")
    ap.add_argument("--reuse", choices=("reset", "instantiate"), default="reset",
                    help="between points: fmi2Reset the cached instances (default) or make new ones")
    ap.add_argument("--engine", choices=runner.ENGINES, default=None,
                    help="what runs a point: the native runner (default where it is built: "
                         "scripts/build-cosim) or the fmpy master (the reference)")
    ap.add_argument("--png", action="append", default=[],
                    help="also copy the Pareto PNG here (repeatable)")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    return ap.parse_args(argv)


def _fmu_paths(args):
    if args.dist:
        d = pathlib.Path(args.dist)
        return (d / "etsmc.fmu").resolve(), (d / "lti_plant.fmu").resolve()
    return master.fmu_path("etsmc").resolve(), master.fmu_path("lti_plant").resolve()


class WorkerSetupError(RuntimeError):
    def __init__(self, address, exc):
        super().__init__(f"preparing the workers of {address} failed: "
                         f"{' '.join(f'{type(exc).__name__}: {exc}'.split())}")


def _sigterm(signum, frame):
    raise KeyboardInterrupt


def _refuse(*messages) -> int:
    for m in messages:
        print(f"sweep: {m}", file=sys.stderr)
    return EXIT_CANNOT_RUN


def peak_rss_kb() -> int:
    """The peak resident memory of this process (kB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


def main(argv=None, timings: dict | None = None) -> int:
    """The command; ``timings``, when given, gets the run's figures (for
    :mod:`etsmc_sweep.efficiency`): workers, points run, cluster_s, points_s, wall_s, the
    CPU seconds of the workers and of this process (client and, on a LocalCluster, the
    scheduler) while the points ran, and the peak resident memory of each worker and of this
    process."""
    args = parse_args(argv)
    try:
        study = Study.load(args.study)
    except (OSError, StudyError) as exc:
        return _refuse(exc)
    ctrl_path, plant_path = _fmu_paths(args)
    for p in (ctrl_path, plant_path):
        if not p.is_file():
            return _refuse(f"FMU {p} is missing (build: cargo run --release -q -p packaging "
                           f"-- --out dist)")
    fmus = {"controller": file_sha256(ctrl_path), "plant": file_sha256(plant_path)}
    try:
        all_points = study.points(fmus)
        variables = {"controller": FmuVariables(ctrl_path), "plant": FmuVariables(plant_path)}
    except (StudyError, KeyError) as exc:
        return _refuse(exc)
    except Exception as exc:   # an FMU whose modelDescription.xml does not read
        return _refuse(f"reading the FMUs' model descriptions failed: {type(exc).__name__}: "
                       f"{exc}")
    problems = check_points(all_points, variables)
    if problems:
        return _refuse(*problems, f"{len(problems)} start value problem(s) in {args.study}: "
                                  f"no point was run")
    points = all_points
    if args.limit is not None:
        points = points[: max(args.limit, 0)]
    out = pathlib.Path(args.out or pathlib.Path("out") / "sweeps" / study.name)
    param_cols = list(study.swept) + [k for k in study.fixed if k not in study.swept]
    columns = ["id"] + param_cols + study.metrics + TAIL_COLUMNS
    record = make_record(study.definition(fmus), columns, [p["id"] for p in all_points])
    try:
        store = ResultStore(out, columns, record, resume=args.resume)
    except (StoreError, FolderError) as exc:
        return _refuse(exc)
    info = store.info
    if info["torn_bytes"] or info["bad_lines"] or info["duplicates"]:
        print(f"sweep: resume: dropped a torn last line of {info['torn_bytes']} bytes, "
              f"{info['bad_lines']} unreadable and {info['duplicates']} duplicate rows",
              file=sys.stderr)
    if store.new_record:   # the study file as it was started, beside its record
        (out / "study.toml").write_bytes(pathlib.Path(args.study).read_bytes())
    todo = [p for p in points if p["id"] not in store.done]
    default_mode = "estimateSampling" if "controller.trigger" not in study.fixed \
        else study.fixed["controller.trigger"]
    engine = args.engine or runner.default_engine()
    if engine == "fmpy" and args.engine is None and runner.ENGINE_NOTE:
        print(f"sweep: {runner.ENGINE_NOTE}", file=sys.stderr)
    continuous = me_points.CONTINUOUS in study.couplings
    if engine == "native" and continuous and me_points.ENGINE_NOTE:
        print(f"sweep: continuous points: {me_points.ENGINE_NOTE}", file=sys.stderr)
    print(f"sweep {study.name}: {len(points)} points ({len(points) - len(todo)} already in "
          f"{store.path}), example {study.example}, T = {study.T:g} s, h = {study.h:g} s, "
          f"coupling {' and '.join(study.couplings)}, engine {engine}", flush=True)

    code_plugin, fmu_plugin, fmu_settings = shipping.plugins_for(ctrl_path, plant_path)
    settings = dict(study.settings, **fmu_settings, reuse=args.reuse, engine=engine)
    old_term = signal.signal(signal.SIGTERM, _sigterm)
    cluster = client = None
    interrupted = False
    setup_error = None
    t_start = time.perf_counter()
    t_cluster = 0.0
    submitted = set()
    try:
        if todo:
            import dask
            from distributed import Client, LocalCluster
            if args.scheduler:
                client = Client(args.scheduler)
            else:
                n = args.workers or os.cpu_count() or 1
                with dask.config.set(LOCAL_CLUSTER_CONFIG):   # the nannies pass it on
                    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                           dashboard_address=None, host="127.0.0.1",
                                           silence_logs=40)
                client = Client(cluster)
            try:
                client.register_plugin(code_plugin)
                client.register_plugin(fmu_plugin)
            except Exception as exc:   # e.g. an FMU that does not load on a worker's platform
                raise WorkerSetupError(client.scheduler.address, exc) from exc
            nworkers = len(client.scheduler_info(n_workers=-1)["workers"])
            if engine == "native":   # a worker where etsmc_cosim does not import uses fmpy
                notes = client.run(shipping.engine_note, continuous)
                for address, note in sorted(notes.items()):
                    if note:
                        print(f"sweep: worker {address}: {note}", file=sys.stderr)
            t_cluster = time.perf_counter() - t_start
            print(f"cluster: {client.scheduler.address}, {nworkers} workers "
                  f"(ready in {t_cluster:.1f} s)", flush=True)
            t_run = time.perf_counter()
            bar = None
            if not args.no_progress:
                from tqdm import tqdm
                bar = tqdm(total=len(points), initial=len(points) - len(todo), unit="pt",
                           dynamic_ncols=True, smoothing=0.05)
            n_err = 0

            def progress(rows):
                nonlocal n_err
                n_err += sum(r["status"] != "ok" for r in rows)
                if bar is not None:
                    bar.update(len(rows))
                    bar.set_postfix(failed=n_err, refresh=False)

            if timings is not None:   # CPU seconds of the workers and of this process
                cpu0 = client.run(time.process_time), time.process_time()
            dispatch.run_points(client, todo, settings, store, nworkers, submitted, progress)
            if bar is not None:
                bar.close()
            t_sweep = time.perf_counter() - t_run
            if timings is not None:
                cpu1 = client.run(time.process_time), time.process_time()
                timings.update(worker_cpu_s=sum(v - cpu0[0].get(k, 0.0)
                                                for k, v in cpu1[0].items()),
                               client_cpu_s=cpu1[1] - cpu0[1],
                               worker_peak_rss_kb=sorted(client.run(peak_rss_kb).values()),
                               client_peak_rss_kb=peak_rss_kb())
        else:
            t_sweep = 0.0
    except KeyboardInterrupt:
        interrupted = True
    except WorkerSetupError as exc:
        setup_error = exc
    finally:
        signal.signal(signal.SIGTERM, old_term)
        store.close()
        if client is not None:
            try:
                client.close(timeout=10)
            except Exception:
                pass
        if cluster is not None:
            try:
                cluster.close(timeout=10)
            except Exception:
                pass
    wall = time.perf_counter() - t_start
    if timings is not None and todo and not interrupted and setup_error is None:
        timings.update(workers=nworkers, points=len(todo), cluster_s=t_cluster,
                       points_s=t_sweep, wall_s=wall)
    if setup_error is not None:
        return _refuse(setup_error)
    if interrupted:
        print(f"\nsweep: interrupted; {len(submitted)} points written this run, "
              f"{len(store.done)} in {store.path}. Continue with --resume.", file=sys.stderr)
        return EXIT_INTERRUPTED

    header, rows, _ = read_table(store.path)
    ids = {p["id"] for p in points}
    png = out / "pareto.png"
    made = report.pareto_png([r for r in rows if r["id"] in ids], png,
                             f"{study.name}: example {study.example}, T = {study.T:g} s, "
                             f"h = {study.h:g} s, {' and '.join(study.couplings)} coupling",
                             default_mode)
    for extra in args.png:
        if made:
            pathlib.Path(extra).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(png, extra)
    lines = report.summary_lines(rows, ids, study.swept, default_mode, wall_s=wall,
                                 submitted=submitted)
    if todo:
        lines.insert(1, f"workers: {nworkers}; cluster start {t_cluster:.1f} s, points "
                        f"{t_sweep:.1f} s ({t_sweep / max(len(todo), 1):.3f} s/point)")
    lines.append(f"results: {store.path}" + (f"; plot: {png}" if made else ""))
    text = "\n".join(lines)
    print(text)
    (out / "summary.txt").write_text(text + "\n")
    failed = sum(r["status"] != "ok" for r in rows if r["id"] in ids)
    return EXIT_POINTS_FAILED if failed else EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
