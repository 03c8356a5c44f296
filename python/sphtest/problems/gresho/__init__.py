"""The Gresho–Chan vortex: a steady shear flow in pressure equilibrium (``ic``, ``exact``),
its metrics, bounds, figure, presets and the profile ``sphtest analytic`` writes."""
from __future__ import annotations

from ..problem import Problem, lazy
from . import bounds, ic, metrics, presets
from .analytic import gresho_profile


def _layout(build):
    return ic.gresho_layout(build.dim, build.resolution)


def _build(build, *, label, seed, cache, glass_options):
    return ic.make_gresho(build.dim, build.resolution, seed=seed, cache=cache, glass_options=glass_options,
                          preset=label)


PROBLEM = Problem(
    name="gresho", title="Gresho-Chan vortex", presets=presets.PRESETS, default_resolution=presets.DEFAULT_RESOLUTION,
    layout=_layout, build=_build, check_scene=ic.check_scene, score=metrics.score, metrics=metrics.METRICS,
    bounds=bounds.BOUNDS, figure=lazy(f"{__name__}.figures", "gresho_figure"), profile=gresho_profile,
    resolution_words={"vortex": "velocity peak at {:.3g} h"},
)
