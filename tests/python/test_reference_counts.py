"""Table I's reference columns come from reference.py's counts cached by content
(etsmc_tools.reference_counts): the cache must match the code that produces it, the FMUs must
give the same counts in all 16 runs, and the V-B runs at their full 50 s (the main job used to
compare them; test_fmu_coupled.py covers V-A at 30 s and V-B at 5 s) must give the same event
times as the reference, which runs once per content key (kept in out/reference_cache)."""

from __future__ import annotations

import numpy as np
import pytest

from etsmc_tools import native, reference_counts


def test_cache_matches_the_code():
    counts = reference_counts.load()
    assert counts is not None, ("reference_counts.json does not match reference.py / examples.py "
                                "(or numpy, scipy): python -m etsmc_tools.reference_counts --refresh")
    assert sorted(counts) == sorted(reference_counts.run_name(*r) for r in reference_counts.RUNS)


@pytest.mark.parametrize("run", reference_counts.RUNS, ids=lambda r: "/".join(r))
def test_fmu_counts_equal_the_reference_counts(etsmc_fmu, plant_fmu, run):
    counts = reference_counts.load()
    assert counts is not None
    example, mode, coupling = run
    r = native.run_coupled(example, mode, coupling)
    assert int(r["eventCount"][-1]) == counts[reference_counts.run_name(*run)]


@pytest.mark.parametrize("run", [r for r in reference_counts.RUNS if r[0] == "vb"], ids=lambda r: "/".join(r))
def test_vb_event_times_equal_the_reference(etsmc_fmu, plant_fmu, run):
    example, mode, coupling = run
    ref = reference_counts.event_times(*run)
    fmu = native.run_coupled(example, mode, coupling)["event_times"]
    assert fmu.size == ref.size
    assert np.abs(fmu - ref).max() <= 1e-9          # the main job's criterion (1e-6 h)
