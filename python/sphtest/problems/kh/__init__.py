"""Kelvin–Helmholtz (McNally, Lyra & Passy 2012): a seeded shear instability at smooth
interfaces (``ic``, ``exact``), its metrics, bounds, figure, presets and profile."""
from __future__ import annotations

from ..problem import Problem, lazy
from . import bounds, ic, metrics, presets
from .analytic import kh_profile


def _layout(build):
    return ic.kh_layout(build.dim, build.resolution)


def _build(build, *, label, seed, cache, glass_options):
    return ic.make_kh(build.dim, build.resolution, seed=seed, cache=cache, glass_options=glass_options,
                      preset=label, **build.options)


PROBLEM = Problem(
    name="kh", title="Kelvin-Helmholtz instability", presets=presets.PRESETS,
    default_resolution=presets.DEFAULT_RESOLUTION, layout=_layout, build=_build, check_scene=ic.check_scene,
    score=metrics.score, metrics=metrics.METRICS, bounds=bounds.BOUNDS,
    figure=lazy(f"{__name__}.figures", "kh_figure"), profile=kh_profile,
    resolution_words={"interface": "interface width {:.3g} h"},
)
