"""The Sod shock tube: the thesis's IC (``ic``), the exact Riemann solution (``exact``),
its metrics, bounds, figure, presets and the profile ``sphtest analytic`` writes."""
from __future__ import annotations

from ..problem import Problem, lazy
from . import bounds, ic, metrics, presets
from .analytic import sod_profile


def _layout(build):
    return ic.sod_layout(build.dim, build.resolution, build.options.get("geometry", "tube"))


def _build(build, *, label, seed, cache, glass_options):
    return ic.make_sod(build.dim, build.resolution, build.options.get("geometry", "tube"), seed=seed, cache=cache,
                       glass_options=glass_options, preset=label, n_smooth=build.n_smooth)


PROBLEM = Problem(
    name="sod", title="Sod shock tube", presets=presets.PRESETS, default_resolution=presets.DEFAULT_RESOLUTION,
    layout=_layout, build=_build, check_scene=ic.check_scene, score=metrics.score_sod, metrics=metrics.METRICS,
    bounds=bounds.BOUNDS, metric_units=metrics.METRIC_UNITS,
    figure=lazy(f"{__name__}.figures", "sod_figure"), profile=sod_profile,
    resolution_words={"window": "compared window {:.4g} h_L", "star": "star region {:.3g} h_R"},
    resolve_options=presets.resolve_options,
)
