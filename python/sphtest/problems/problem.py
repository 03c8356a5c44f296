"""What a test problem provides to sphtest (see :mod:`sphtest.problems` for the contract)."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable


@dataclass(frozen=True)
class Problem:
    """One test problem: how to build its IC, its exact solution, its metrics and figures.

    Every callable takes and returns plain sphtest objects, so the verbs (``ic``,
    ``analytic``, ``compare``), the suites and the stability suite need nothing but the
    problem's name to use it.
    """

    name: str                       # `sphtest ic NAME`, the sidecar's "test", bounds "<name>-<dim>d"
    title: str
    presets: dict                   # {name: presets.Preset}; "ci" is the default
    default_resolution: dict        # {dim: N} when --dim changes a preset's dimension
    layout: Callable                # (Build) -> counts and boxes without relaxing (has .n_particles)
    build: Callable                 # (Build, *, label, seed, cache, glass_options) -> common.IC
    check_scene: Callable           # (path, scene) -> None: the problem's sidecar keys, one-line errors
    score: Callable                 # (scoring.snapshot.Particles, scene, t) -> Score
    metrics: tuple                  # every metric ``score`` reports (a value may be None)
    bounds: dict                    # {preset: {metric: bound}}, calibrated (``scoring.bounds``)
    figure: Callable                # (Score, path, info, verdict) -> None: compare's PNG
    profile: Callable               # (t, gamma, dim, n, sidecar, data) -> Profile: `sphtest analytic`
    resolution_words: dict = field(default_factory=dict)   # {resolution key: "text {:.3g}"}
    metric_units: dict = field(default_factory=dict)       # {metric: "in h_L", "relative", ...} for labels
    options: tuple = ()             # the extra `sphtest ic` options it takes (inject, radius, ...)
    resolve_options: Callable | None = None   # (preset, given, dim) -> options: checks and merges them


def lazy(module: str, name: str) -> Callable:
    """``module.name``, imported at the first call (figures need matplotlib, which the other verbs do not)."""
    def call(*args, **kwargs):
        import importlib

        return getattr(importlib.import_module(module), name)(*args, **kwargs)
    call.__name__ = name
    return call
