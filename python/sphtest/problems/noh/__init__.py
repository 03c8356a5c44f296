"""The Noh implosion: a cold inflow onto a centre, its strong shock and the wall heating
SPH leaves there (``ic``, ``exact``), its metrics, bounds, figure, presets and the
profile ``sphtest analytic`` writes."""
from __future__ import annotations

from ..problem import Problem, lazy
from . import bounds, ic, metrics, presets
from .analytic import noh_profile


def _layout(build):
    return ic.noh_layout(build.dim, build.resolution)


def _build(build, *, label, seed, cache, glass_options):
    return ic.make_noh(build.dim, build.resolution, seed=seed, cache=cache, glass_options=glass_options,
                       preset=label)


PROBLEM = Problem(
    name="noh", title="Noh implosion", presets=presets.PRESETS, default_resolution=presets.DEFAULT_RESOLUTION,
    layout=_layout, build=_build, check_scene=ic.check_scene, score=metrics.score, metrics=metrics.METRICS,
    bounds=bounds.BOUNDS, figure=lazy(f"{__name__}.figures", "noh_figure"), profile=noh_profile,
    resolution_words={"shock": "shock radius {:.3g} h"},
)
