"""Python side of the ETSMC FMI 2.0 project.

Modules
-------
examples   parameter sets of the paper's Section V-A and V-B examples (semantics section 8)
reference  independent numpy/scipy implementation of the the semantics (no FMU involved)
master     the same co-simulation masters, driving the FMUs through fmpy
analysis   checks of the paper's Theorems 1-3 (and their hypotheses) on simulated trajectories
container  the loop as one fmpy container FMU (equals the 'hold' master)
paper      ``python -m etsmc_tools.paper --out DIR``: figures, Table I, theorems.md
golden     ``python -m etsmc_tools.golden``: regenerate tests/python/golden/*.csv
"""

__all__ = ["examples", "reference", "master", "analysis"]
