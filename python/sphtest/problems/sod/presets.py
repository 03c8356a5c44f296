"""Sod presets: the thesis's tube and cube, CI sizes, the peers' 1D tube and convergence ladders."""
from __future__ import annotations

from ...errors import UserError
from ..presets import CI_GLASS, CI_GLASS_2D, THESIS_GLASS, Preset

# The thesis's viscosity (alpha 1.5, beta 3) and nSmooth 32 are kept by the
# `thesis` presets. The others use what measured best here: in 1D the cubic
# spline with nSmooth 4 (h = dx) and alpha 1, beta 2 halve the Sod error of
# nSmooth 5 with alpha 1.5, beta 3 (L1(rho)/rho_L 0.0014 against 0.0031 at 640 + 80,
# benchmarks/sod1d_accuracy.py).
SOD_1D_RUN = {"nSmooth": 4, "dConstAlpha": 1.0, "dConstBeta": 2.0}
CUBE = {"geometry": "cube"}

PRESETS = {p.name: p for p in (
    Preset("thesis", "sod", 3, (256,), "the thesis's tube: 256x32x32 + 128x16x16 glasses = 294912 particles "
           "(16^3 glasses tiled)", glass=THESIS_GLASS),
    Preset("ci", "sod", 1, (200,), "1D lattice, 200 + 25 particles: seconds on 2 cores", run=SOD_1D_RUN),
    Preset("ci-2d", "sod", 2, (64,), "2D strip of glasses, 64x32 + 16x16 = 2304 particles", glass=CI_GLASS_2D),
    Preset("ci-3d", "sod", 3, (64,), "3D tube, 64x16x16 + 32x8x8 = 18432 particles", glass=CI_GLASS),
    Preset("cube", "sod", 3, (64,), "the thesis's first cubic box: halves of 128^3 and 64^3 glasses "
           "(1179648 particles; to show why it fails)", options=CUBE),
    Preset("cube-ci", "sod", 3, (16,), "the cubic box small: halves of 32^3 and 16^3 glasses (18432 particles)",
           glass=CI_GLASS, options=CUBE),
    Preset("ladder-1d", "sod", 1, (80, 160, 320, 640, 1280), "1D convergence ladder", run=SOD_1D_RUN),
    Preset("peer-1d", "sod", 1, (640,), "1D, 640 + 80 particles: the peers' 1D Sod (PySPH, SWIFT)",
           run=SOD_1D_RUN),
    Preset("ladder-2d", "sod", 2, (64, 128, 256, 512), "2D convergence ladder"),
    Preset("ladder-3d", "sod", 3, (64, 128, 256), "3D tube convergence ladder (256: the thesis's)"),
)}
# Resolution when --dim changes the preset's dimension and --resolution is not given.
DEFAULT_RESOLUTION = {1: 200, 2: 64, 3: 64}


def resolve_options(preset: Preset, given: dict, dim: int | None) -> dict:
    """The preset's geometry; a cubic box stays 3D."""
    if dim is not None and dim != preset.dim and preset.options.get("geometry") == "cube":
        raise UserError(f"--dim {dim}: the {preset.name} preset is a 3D cubic box; expected --dim 3 or a tube preset")
    return dict(preset.options)
