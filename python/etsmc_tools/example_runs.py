"""A run of one of the paper's examples (:mod:`etsmc_tools.examples`) through any of the
masters' ``run_*_params`` functions: the one wrapper the masters' ``run_*(example, mode, ...)``
share."""

from __future__ import annotations

from .examples import example_params


def run_example(run_params, example: str, mode: str | None, overrides: dict | None,
                T: float | None = None, h: float | None = None, stepped: bool = False, **kw) -> dict:
    """``run_params(ctrl, plant, T, **kw)`` (``stepped``: ``run_params(ctrl, plant, T, h, **kw)``)
    over an example's parameters, T and h the example's unless given, with the example's name
    in the result's ``meta``."""
    ctrl, plant, T0, h0 = example_params(example, mode, overrides)
    T = T0 if T is None else T
    args = (T, h0 if h is None else h) if stepped else (T,)
    res = run_params(ctrl, plant, *args, **kw)
    res["meta"]["example"] = example
    return res
