"""The Sedov-Taylor blast: the thesis's IC (``ic``), the similarity solution (``exact``),
its metrics, bounds, figure, presets and the profile ``sphtest analytic`` writes."""
from __future__ import annotations

from ..problem import Problem, lazy
from . import bounds, ic, metrics, presets
from .analytic import sedov_profile


def _layout(build):
    return ic.sedov_layout(build.dim, build.resolution)


def _build(build, *, label, seed, cache, glass_options):
    o = build.options
    return ic.make_sedov(build.dim, build.resolution, seed=seed, cache=cache, glass_options=glass_options,
                         inject=o.get("inject", "ball"), radius=o.get("radius"), count=o.get("count"), preset=label,
                         energy_J=o.get("energy_J", ic.ENERGY_J), n_smooth=build.n_smooth)


PROBLEM = Problem(
    name="sedov", title="Sedov-Taylor blast", presets=presets.PRESETS, default_resolution=presets.DEFAULT_RESOLUTION,
    layout=_layout, build=_build, check_scene=ic.check_scene, score=metrics.score_sedov, metrics=metrics.METRICS,
    bounds=bounds.BOUNDS, metric_units=metrics.METRIC_UNITS,
    figure=lazy(f"{__name__}.figures", "sedov_figure"), profile=sedov_profile,
    resolution_words={"blast": "blast radius {:.3g} h0"}, options=presets.OPTIONS,
    resolve_options=presets.resolve_options,
)
