"""Continuous monitoring studies: ``python -m etsmc_tools.continuous_study --out docs/results``.

Writes ``continuous_monitoring.md`` and ``continuous_monitoring.json`` (the committed copy is
under docs/results, made with ``--full``).  Every run is cached in ``--cache`` (default
``out/continuous_cache``) by its parameters, so the report can be rebuilt and the study
resumed.  Without ``--full`` the study leaves out section 3's independent references and the
h = 1e-7 co-simulation (see :func:`long_run`); their cells come from the cache or are '-'.

1. **Tolerance**: the closed-loop Model Exchange loop (natively, :mod:`etsmc_tools.native_me`,
   when it is built; else the fmpy master :mod:`etsmc_tools.me_master`) on both
   examples over their full horizons, all four modes, tauMin = 1e-3 and 1e-4 (and 0 for
   outputSampling; periodic with samplePeriod = 10 ms), at
   CVODE tolerances 1e-6, 1e-8, 1e-10 (V-B also 1e-12): the event counts.
2. **Against Co-Simulation**: the semantics section 4 master (u ramp, the plant's x', y' also handed to the
   controller) at h = 1e-3, 1e-4, 1e-5 (and 1e-6 for intermittent, 1e-7 for V-B intermittent) under the same tauMin, over
   the same horizons, against the Model Exchange count at the tightest tolerance.  Uses the
   native runner (:mod:`etsmc_tools.native`) when it is built, else the fmpy master.
3. **Against the independent reference** (:mod:`etsmc_tools.continuous`): event times over all
   of V-B and the first 2 s of V-A, for the Model Exchange master with each of its solvers
   (CVODE at its tightest tolerance, Radau), and the reference against itself at a looser
   tolerance (how far it is converged).
4. **Zeno under continuous monitoring** (Theorem 3): estimate sampling and the intermittent
   schedule in Model Exchange against tauMin = 1e-3, 1e-4, 1e-5, and the Co-Simulation counts
   (tauMin = 0, the old default) against h = 1e-3, 1e-4, 1e-5, with the events that the
   condition g |e(t_k)| > gamma re-fires and the intervals the schedule makes near yhat_k = 0.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import hashlib
import json
import math
import pathlib
import time

import numpy as np

from .examples import ALL_MODES, EXAMPLES, example_params

ME_TOLS = (1e-6, 1e-8, 1e-10, 1e-12)
ME_TOLS_VA = ME_TOLS[:3]    # V-A's counts have settled by 1e-10; V-B's intermittent ones need 1e-12
ME_CMP_RTOL = 1e-10         # the Model Exchange count that section 2 compares with
TAUS = (1e-3, 1e-4)
CS_H = (1e-3, 1e-4, 1e-5)
CS_H_FINE = (1e-6, 1e-7)   # intermittent only (1e-7: V-B at tauMin = 1e-3 only)
ZENO_TAUS = (1e-3, 1e-4, 1e-5)
# section 3: (solver, rtol, atol) of the Model Exchange runs; the reference and its check.
# atol is far below rtol x |state|: the trigger and the schedule resolve e = y - yhat, which
# is 1e-5 of yhat in V-B, and an atol of 1e-16 leaves CVODE a global error in yhat that the
# V-B intermittent schedule amplifies to 2.6e-6 s in its event times by 44 s.
REF_ME = (("cvode", 1e-14, 1e-18), ("radau", 1e-12, 1e-18))
# ... with the solver's step at most 1 ms: a threshold excursion shorter than a step is stepped
# over (V-A output sampling, 1.764 s: f > 0 for 0.5 ms; me_master.run_me_params)
REF_MAX_STEP = 1e-3
REF, REF_CHECK = (1e-13, 1e-15), (1e-12, 1e-14)
ZENO_RTOL = 1e-10          # V-B needs rtol <= 1e-10 (section 1)
EX = {"va": "V-A", "vb": "V-B"}


def me_over(mode: str, tau: float, period: float = 1e-2) -> dict:
    """tauMin, and for periodic the samplePeriod (the study uses 10 ms: the periodic counts are
    T / samplePeriod whatever the tolerance, and a 1 ms period costs 30,000-50,000 restarts)."""
    o = {"tauMin": tau}
    if mode == "periodic":
        o["samplePeriod"] = period
    return o


def _key(kind: str, **kw) -> str:
    return kind + "-" + hashlib.sha1(json.dumps(kw, sort_keys=True).encode()).hexdigest()[:16]


def _summary(r, kind, **kw) -> dict:
    et = np.asarray(r["event_times"])
    ev = np.asarray(r["event_index"])
    out = {"kind": kind, **kw, "events": int(et.size), "wall": float(r["meta"]["wall"])}
    if et.size > 1:
        T = np.diff(et)
        out.update(min_T=float(T.min()), median_T=float(np.median(T)))
    if kind in ("me", "ref") and et.size > 1:
        cp = r["meta"]["ctrl_params"]
        tau = float(cp["tauMin"])
        g, gamma = float(r["meta"]["constants"]["g"]), float(cp["gamma"])
        e_k = np.abs(np.asarray(r["e"])[ev])
        out["at_dwell_end"] = int((np.abs(np.diff(et) - tau) < 1e-9).sum()) if tau > 0 else 0
        out["hot_after_event"] = int((g * e_k > gamma).sum())       # g |e(t_k)| > gamma
        yh = np.abs(np.asarray(r["yhat"])[ev])
        out["min_abs_yhat_k"] = float(yh.min())
        for k in ("steps", "rhs", "state_events", "time_events", "max_iterations"):
            if k in r["meta"]:
                out[k] = int(r["meta"][k])
    return out


def job(spec: dict) -> dict:
    """One run (in a worker process); returns its summary and event times."""
    kind = spec["kind"]
    ex, mode, T = spec["example"], spec["mode"], spec["T"]
    over = dict(spec["over"])
    if kind == "me":
        kw = dict(T=T, overrides=over, rtol=spec["rtol"], atol=spec.get("atol"),
                  max_step=spec.get("max_step", math.inf))
        solver = spec.get("solver", "cvode")
        if solver == "cvode" and _native_me_available():
            from .native_me import run_me
            r = run_me(ex, mode, **kw)
        else:
            from .me_master import run_me
            r = run_me(ex, mode, solver=solver, **kw)
    elif kind == "ref":
        from .continuous import run_continuous
        r = run_continuous(ex, mode, T=T, overrides=over, rtol=spec["rtol"], atol=spec["atol"])
    else:
        r = _cs_events(ex, mode, T, spec["h"], over)
    s = _summary(r, kind, **{k: v for k, v in spec.items() if k != "kind"})
    if kind in ("cs", "me"):
        s["engine"] = r["meta"].get("engine", "fmpy")
    return {"summary": s, "event_times": np.asarray(r["event_times"]).tolist()}


def _cs_events(example, mode, T, h, over) -> dict:
    """Event times of the semantics section 4 master with the plant's x', y' handed to the controller."""
    t0 = time.perf_counter()
    try:
        from . import native
    except ImportError:
        native = None
    if native is not None and native.available():
        ctrl, plant, _, _ = example_params(example, mode, over)
        sig = native.run(ctrl, plant, T, h, ["controller.eventCount"], "derivative",
                         ctrl_derivatives=True)
        ec = sig["controller.eventCount"]
        # the count recorded at t_{i+1} includes the check at t_i
        idx = np.concatenate([[0], np.flatnonzero(np.diff(ec) > 0)])
        et = h * idx
        engine = "native"
    else:
        from . import master
        r = master.run_coupled(example, mode, "derivative", T=T, h=h, overrides=over, ctrl_derivatives=True)
        et = r["event_times"]
        engine = "fmpy"
    return {"event_times": et, "event_index": np.arange(len(et)),
            "meta": {"wall": time.perf_counter() - t0, "engine": engine}}


def long_run(spec: dict) -> bool:
    """The runs that ``--full`` adds: section 3's independent references (etsmc_tools.continuous
    and the Radau Model Exchange runs: scipy, 10-210 s each) and the h = 1e-7 co-simulation
    (5e8 steps)."""
    return (spec["kind"] == "ref" or spec.get("solver") == "radau"
            or (spec["kind"] == "cs" and spec["h"] < 1e-6))


def specs(quick: bool = False) -> dict[str, list[dict]]:
    """All runs of the study, by part."""
    out: dict[str, list[dict]] = {"tolerance": [], "cs": [], "reference": [], "zeno": []}
    for ex in ("va", "vb"):
        T = EXAMPLES[ex]["T"] if not quick else 2.0
        for mode in ALL_MODES:
            taus = (1e-3,) if mode == "periodic" else TAUS + ((0.0,) if mode == "outputSampling" else ())
            for tau in taus:
                for rtol in (ME_TOLS_VA if ex == "va" else ME_TOLS):
                    out["tolerance"].append({"kind": "me", "example": ex, "mode": mode, "T": T,
                                             "over": me_over(mode, tau), "rtol": rtol})
                if mode != "periodic" and tau > 0:
                    hs = CS_H + ((1e-6,) if mode == "intermittent" else ())
                    if (ex, mode, tau) == ("vb", "intermittent", 1e-3):
                        hs += (1e-7,)       # 5e8 steps, 20 minutes: see section 2
                    for h in hs:
                        out["cs"].append({"kind": "cs", "example": ex, "mode": mode, "T": T,
                                          "over": {"tauMin": tau}, "h": h})
        Tr = (EXAMPLES[ex]["T"] if ex == "vb" else 2.0) if not quick else 2.0
        for mode in ALL_MODES:
            over = me_over(mode, 1e-3)
            for solver, rtol, atol in REF_ME:
                out["reference"].append({"kind": "me", "example": ex, "mode": mode, "T": Tr, "over": over,
                                         "rtol": rtol, "atol": atol, "max_step": REF_MAX_STEP,
                                         **({"solver": solver} if solver != "cvode" else {})})
            for rtol, atol in (REF, REF_CHECK):
                out["reference"].append({"kind": "ref", "example": ex, "mode": mode, "T": Tr, "over": over,
                                         "rtol": rtol, "atol": atol})
        for mode in ("estimateSampling", "intermittent"):
            for tau in ZENO_TAUS:
                out["zeno"].append({"kind": "me", "example": ex, "mode": mode, "T": T,
                                    "over": {"tauMin": tau}, "rtol": ZENO_RTOL})
            for h in CS_H:
                out["zeno"].append({"kind": "cs", "example": ex, "mode": mode, "T": T,
                                    "over": {"tauMin": 0.0}, "h": h})
    return out


def _native_me_available() -> bool:
    """Whether the native Model Exchange runner (etsmc_tools.native_me) is built."""
    try:
        from . import native_me
    except ImportError:
        return False
    return native_me.available()


def _native_available() -> bool:
    try:
        from . import native
    except ImportError:           # the native runner's wrapper is not in this tree
        return False
    return native.available()


def run_all(parts: dict, cache: pathlib.Path, jobs: int = 1, log=print) -> dict:
    cache.mkdir(parents=True, exist_ok=True)
    todo, results, skipped = [], {}, 0
    for part, lst in parts.items():
        for s in lst:
            k = _key(**s)
            f = cache / f"{k}.json"
            if f.is_file():
                results[k] = json.loads(f.read_text())
            elif s["kind"] == "cs" and s["h"] < 1e-4 and not _native_available():
                skipped += 1                # hours through the fmpy master: needs the native runner
            elif k not in [t[0] for t in todo]:
                todo.append((k, s, part))
    # section 3 first, then the tauMin = 1e-3 runs (the tables' main rows), cheap
    # co-simulations before fine ones
    todo.sort(key=lambda t: (t[2] != "reference", t[1].get("over", {}).get("tauMin") != 1e-3,
                             t[1]["kind"] == "cs", -t[1].get("h", 1.0)))
    log(f"continuous study: {len(results)} cached runs, {len(todo)} to do"
        + (f", {skipped} fine-h co-simulations left out (build the native runner)" if skipped else ""))

    def done(k, res):
        results[k] = res
        (cache / f"{k}.json").write_text(json.dumps(res))
        s = res["summary"]
        log(f"  {s['kind']:3s} {s['example']} {s['mode']:16s} {json.dumps(s.get('over'))} "
            f"rtol={s.get('rtol', '-')} h={s.get('h', '-')}: {s['events']} events, {s['wall']:.1f} s")

    if jobs > 1:
        with cf.ProcessPoolExecutor(jobs) as pool:
            futs = {pool.submit(job, s): k for k, s, _ in todo}
            for fu in cf.as_completed(futs):
                done(futs[fu], fu.result())
    else:
        for k, s, _ in todo:
            done(k, job(s))
    return results


def _get(results, **s):
    return results.get(_key(**s))


def _events(results, **s):
    r = _get(results, **s)
    return None if r is None else r["summary"]["events"]


def _c(v):
    return "-" if v is None else str(v)


def _pct(a, b):
    return 100.0 * (a - b) / b if b else math.nan


def _provenance(results: dict) -> str:
    from fmpy import read_model_description
    from .master import fmu_path
    guids = []
    for name in ("etsmc", "lti_plant"):
        try:
            guids.append(f"{name} {read_model_description(str(fmu_path(name))).guid}")
        except Exception:
            guids.append(f"{name} (not found)")
    def engines(kind):
        return ", ".join(sorted({r["summary"].get("engine", "fmpy") for r in results.values()
                                 if r["summary"]["kind"] == kind})) or "-"
    return (f"FMUs: {', '.join(guids)}. Model Exchange runs through: {engines('me')}; "
            f"Co-Simulation runs through: {engines('cs')}. "
            f"Runs done: {len(results)}.")


def _cached(cache: pathlib.Path) -> dict:
    return {f.stem: json.loads(f.read_text()) for f in cache.glob("*.json")} if cache.is_dir() else {}


def _first_of_each(part: list[dict]) -> list[dict]:
    """The specs of ``part``, the first of each (example, mode, tauMin): a report row each."""
    first = {}
    for s in part:
        first.setdefault((s["example"], s["mode"], s["over"]["tauMin"]), s)
    return list(first.values())


def report(parts: dict, results: dict, out: pathlib.Path, note: str = "") -> dict:
    lines = ["# Continuous monitoring: the closed loop in Model Exchange", "",
             "Output of `scripts/study-continuous` (`python -m etsmc_tools.continuous_study`). Both FMUs in",
             "Model Exchange, integrated together by CVODE (BDF; section 3 also scipy's Radau) with root finding through",
             "the native runner (`etsmc_tools.native_me`; `etsmc_tools.me_master`, fmpy, where it is not built, and",
             "for Radau); events counted with the one at t0. V-A: 30 s, V-B: 50 s",
             "(semantics section 8).", "", _provenance(results) + (" " + note if note else ""), ""]
    js: dict = {"tolerance": [], "cs": [], "reference": [], "zeno": []}

    # 1. tolerance
    lines += ["## 1. Event counts against the solver tolerance", "",
              f"atol = rtol x the FMUs' state nominals (the master's default); the last column is the run of "
              f"section 3 (CVODE, rtol {REF_ME[0][1]:g}, atol {REF_ME[0][2]:g}), where there is one. 'spread' = (max - min) / last "
              "over the last three tolerances.", "",
              "| example | mode | tauMin | " + " | ".join(f"rtol {t:g}" for t in ME_TOLS) + f" | rtol {REF_ME[0][1]:g} | spread |",
              "|---|---|---|" + "---|" * len(ME_TOLS) + "---|---|"]
    for s in _first_of_each(parts["tolerance"]):
        cnt = [_events(results, **{**s, "rtol": r}) for r in ME_TOLS]
        have = [c for c in cnt if c is not None][-3:]
        spread = f"{100.0 * (max(have) - min(have)) / have[-1]:.2f} %" if len(have) > 1 else "-"
        lbl = s["mode"] + (" (samplePeriod 10 ms)" if s["mode"] == "periodic" else "")
        tight = _events(results, kind="me", example=s["example"], mode=s["mode"], T=s["T"], over=s["over"],
                        rtol=REF_ME[0][1], atol=REF_ME[0][2], max_step=REF_MAX_STEP)
        lines.append(f"| {EX[s['example']]} | {lbl} | {s['over']['tauMin']:g} | "
                     + " | ".join(_c(c) for c in cnt) + f" | {_c(tight)} | {spread} |")
        js["tolerance"].append({"example": s["example"], "mode": s["mode"], "tauMin": s["over"]["tauMin"],
                                "counts": dict(zip([f"{t:g}" for t in ME_TOLS], cnt))})

    # 2. against co-simulation
    lines += ["", "## 2. Against Co-Simulation as h shrinks (same tauMin)", "",
              "semantics section 4 master with the plant's x', y' handed to the controller; Model Exchange at rtol "
              f"{ME_CMP_RTOL:g}. The deviation is (CS - ME) / ME.", "",
              "| example | mode | tauMin | ME | " + " | ".join(f"CS h={h:g}" for h in CS_H + CS_H_FINE) + " |",
              "|---|---|---|---|" + "---|" * (len(CS_H) + len(CS_H_FINE))]
    for s in _first_of_each(parts["cs"]):
        me = _events(results, kind="me", example=s["example"], mode=s["mode"], T=s["T"],
                     over=me_over(s["mode"], s["over"]["tauMin"]), rtol=ME_CMP_RTOL)
        cells, row = [], {}
        for h in CS_H + CS_H_FINE:
            k = _key(**{**s, "h": h})
            if k in results:
                c = results[k]["summary"]["events"]
                cells.append(f"{c} ({_pct(c, me):+.1f} %)" if me else str(c))
                row[f"{h:g}"] = c
            else:
                cells.append("-")
        lines.append(f"| {EX[s['example']]} | {s['mode']} | {s['over']['tauMin']:g} | {_c(me)} | " + " | ".join(cells) + " |")
        js["cs"].append({"example": s["example"], "mode": s["mode"], "tauMin": s["over"]["tauMin"], "me": me, "cs": row})

    # 3. against the reference
    lines += ["", "## 3. Event times against the independent continuous-time reference", "",
              f"The Model Exchange master with each solver (largest step {REF_MAX_STEP:g} s) against `etsmc_tools.continuous` (scipy Radau on the "
              f"equations, event location on its dense output, rtol {REF[0]:g}, atol {REF[1]:g}), tauMin = 1e-3 "
              "(periodic: samplePeriod 10 ms); all of V-B, the first 2 s of V-A. The last rows of each example "
              f"are the reference at rtol {REF_CHECK[0]:g} (atol {REF_CHECK[1]:g}) against itself at rtol "
              f"{REF[0]:g}: how far the reference is converged.", "",
              "| example | mode | horizon | run | events run / reference | max abs difference of event times | events off by > 1e-6 s |",
              "|---|---|---|---|---|---|---|"]
    rows = [(solver, {"kind": "me", "rtol": rtol, "atol": atol, "max_step": REF_MAX_STEP,
                      **({"solver": solver} if solver != "cvode" else {})},
             f"ME {solver}, rtol {rtol:g}, atol {atol:g}") for solver, rtol, atol in REF_ME]
    rows.append(("reference", {"kind": "ref", "rtol": REF_CHECK[0], "atol": REF_CHECK[1]},
                 f"reference, rtol {REF_CHECK[0]:g}"))
    for s in parts["reference"]:
        if not (s["kind"] == "ref" and s["rtol"] == REF[0]):
            continue
        ref = _get(results, **s)
        if ref is None:
            continue
        b = np.asarray(ref["event_times"])
        base = {k: v for k, v in s.items() if k not in ("kind", "rtol", "atol")}
        for name, sel, label in rows:
            run = _get(results, **base, **sel)
            if run is None:
                continue
            a = np.asarray(run["event_times"])
            m = min(a.size, b.size)
            d = np.abs(a[:m] - b[:m])
            mx = float(d.max()) if m else 0.0
            lines.append(f"| {EX[s['example']]} | {s['mode']} | {s['T']:g} s | {label} | {a.size} / {b.size} | "
                         f"{mx:.2g} s | {int((d > 1e-6).sum())} |")
            js["reference"].append({"example": s["example"], "mode": s["mode"], "T": s["T"], "run": name,
                                    "rtol": sel["rtol"], "atol": sel["atol"], "events": int(a.size),
                                    "ref": int(b.size), "max_abs_dt": mx, "off_1e-6": int((d > 1e-6).sum()),
                                    "wall": float(run["summary"]["wall"])})

    # 4. zeno
    lines += ["", "## 4. Theorem 3 under continuous monitoring: counts against tauMin and h", "",
              f"Model Exchange (rtol {ZENO_RTOL:g}) against tauMin, and Co-Simulation with tauMin = 0 (the old default; "
              "the semantics section 4 master with x', y' to the controller) against h. 'dwell end' = events that fired the "
              "moment the dwell ended (T_k = tauMin), 'g|e_k| > gamma' = events after which the estimate-sampling "
              "rule holds at once.", "",
              "| example | mode | " + " | ".join(f"ME tauMin {t:g}" for t in ZENO_TAUS) + " | "
              + " | ".join(f"CS h {h:g}" for h in CS_H) + " |",
              "|---|---|" + "---|" * (len(ZENO_TAUS) + len(CS_H))]
    for ex in ("va", "vb"):
        for mode in ("estimateSampling", "intermittent"):
            sel = [s for s in parts["zeno"] if s["example"] == ex and s["mode"] == mode]
            cells, row = [], {"me": {}, "cs": {}}
            for s in sel:
                r = _get(results, **s)
                if r is None:
                    cells.append("-")
                    continue
                r = r["summary"]
                if s["kind"] == "me":
                    extra = (f"; dwell end {r.get('at_dwell_end', 0)}, g\\|e_k\\| > gamma {r.get('hot_after_event', 0)}"
                             if mode == "estimateSampling" else f"; min T_k {r.get('min_T', 0):.2g} s, min \\|yhat_k\\| {r.get('min_abs_yhat_k', 0):.2g}")
                    cells.append(f"{r['events']}{extra}")
                    row["me"][f"{s['over']['tauMin']:g}"] = r
                else:
                    cells.append(f"{r['events']}")
                    row["cs"][f"{s['h']:g}"] = r["events"]
            lines.append(f"| {EX[ex]} | {mode} | " + " | ".join(cells) + " |")
            js["zeno"].append({"example": ex, "mode": mode, **row})
    lines.append("")
    (out / "continuous_monitoring.md").write_text("\n".join(lines) + "\n")
    (out / "continuous_monitoring.json").write_text(json.dumps(js, indent=1))
    return js


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m etsmc_tools.continuous_study", description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="out", help="directory for continuous_monitoring.md/.json")
    ap.add_argument("--cache", default="out/continuous_cache", help="cache of finished runs")
    ap.add_argument("--jobs", type=int, default=1, help="worker processes")
    ap.add_argument("--parts", default="tolerance,cs,reference,zeno")
    ap.add_argument("--kinds", default="me,ref,cs", help="which runs: me (Model Exchange), ref, cs")
    ap.add_argument("--quick", action="store_true", help="2 s horizons (a smoke test of the study)")
    ap.add_argument("--full", action="store_true",
                    help="also the independent references of section 3 and the h = 1e-7 co-simulation "
                         "(about 15 CPU minutes more; without it their cells come from the cache or are '-')")
    ap.add_argument("--note", default="", help="a sentence for the report's header (provenance)")
    ap.add_argument("--report-only", action="store_true", help="rebuild the report from the cache, run nothing")
    a = ap.parse_args(argv)
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    allp = specs(a.quick)
    wanted = a.parts.split(",")
    kinds = [] if a.report_only else a.kinds.split(",")
    results = run_all({p: ([s for s in allp[p] if s["kind"] in kinds and (a.full or not long_run(s))]
                           if p in wanted else []) for p in allp},
                      pathlib.Path(a.cache), a.jobs)
    # the report shows every part; runs not done (yet) are '-'
    report(allp, {**_cached(pathlib.Path(a.cache)), **results}, out, a.note)
    print(f"wrote {out / 'continuous_monitoring.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
