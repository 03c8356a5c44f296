"""Sedov presets: the thesis's 128^3 blast, CI sizes and convergence ladders."""
from __future__ import annotations

from ..presets import CI_GLASS, CI_GLASS_2D, THESIS_GLASS, Preset
from ...errors import UserError
from .ic import THESIS_RADIUS, check_energy

# The thesis's energy makes small blasts in 1D and 2D (r_s = 0.063 and 0.11 at
# t = 0.15): a ball of r < 0.05 would be most of the blast, not a point source.
# These inject into the few particles nearest the centre instead.
SEDOV_1D_COUNT = 2
SEDOV_2D_COUNT = 4

PRESETS = {p.name: p for p in (
    Preset("thesis", "sedov", 3, (128,), "the thesis's 128^3 glass (a 16^3 glass tiled 8x8x8), energy in r < 0.02",
           glass=THESIS_GLASS, options={"radius": THESIS_RADIUS}),
    Preset("ci", "sedov", 2, (64,), "2D 64^2 glass (cylindrical blast): seconds on 2 cores", glass=CI_GLASS_2D,
           options={"count": SEDOV_2D_COUNT}),
    Preset("ci-3d", "sedov", 3, (16,), "3D 16^3 glass", glass=CI_GLASS),
    Preset("ladder-1d", "sedov", 1, (100, 200, 400, 800, 1600), "1D (planar) convergence ladder",
           options={"count": SEDOV_1D_COUNT}),
    Preset("ladder-2d", "sedov", 2, (32, 64, 128, 256), "2D (cylindrical) convergence ladder",
           options={"count": SEDOV_2D_COUNT}),
    Preset("ladder-3d", "sedov", 3, (16, 24, 32, 48, 64), "3D convergence and cost ladder"),
)}
# Resolution when --dim changes the preset's dimension and --resolution is not given.
DEFAULT_RESOLUTION = {1: 200, 2: 64, 3: 16}
# The `sphtest ic` options a Sedov IC takes beyond preset, dimension and resolution.
OPTIONS = ("inject", "radius", "count", "energy")


def resolve_options(preset: Preset, given: dict, dim: int | None) -> dict:
    """The preset's injection with ``--inject``, ``--radius``, ``--count`` and ``--energy`` on top."""
    radius, count, inject = given.get("radius"), given.get("count"), given.get("inject")
    if radius is not None and count is not None:
        raise UserError(f"ic sedov: both --radius {radius:g} and --count {count}; expected one of them")
    options = dict(preset.options)
    if inject is not None:
        options["inject"] = inject
        if inject == "particle":
            options.pop("radius", None)
            options.pop("count", None)
    if radius is not None:
        options["radius"] = radius
        options.pop("count", None)
    if count is not None:
        options["count"] = count
        options.pop("radius", None)
    if "energy" in given:
        options["energy_J"] = check_energy(given["energy"])
    return options
