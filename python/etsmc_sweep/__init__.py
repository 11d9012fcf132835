"""Parameter sweeps of the ETSMC FMUs on Dask distributed (``scripts/sweep STUDY.toml``).

Modules
-------
study    study files (TOML): example, horizon, coupling, grid / seeded random points, ids
identity the study record of an output folder (one study's results per folder)
variables start values checked against both FMUs' modelDescription.xml before a sweep
runner   the worker side: one coupled FMU run per point, FMUs cached per worker process
me_points continuous-monitoring points: both FMUs in Model Exchange, their figures
folds    a point's figures of merit, folded over the communication points (both engines)
dispatch points to tasks (several per task) and results to rows (committed in groups)
store    the crash-safe, append-only results table (resume without loss or repetition)
report   Pareto fronts, the events vs integral-of-y^2 PNG, the summary
cli      the command line (``python -m etsmc_sweep``)
bench    ``python -m etsmc_sweep.bench``: fmi2Reset against re-instantiation per point
efficiency  ``scripts/sweep benchmark``: the sweep against the runner's raw speed, a large study
"""
