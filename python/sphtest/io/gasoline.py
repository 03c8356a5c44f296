"""The gasoline-style ``.param`` beside sphtest's Tipsy files, so other readers get the units.

A Tipsy file holds numbers in code units and says nothing about them. pynbody (and
the other Tipsy tools of the gasoline family) read the units from a ``*.param`` file
of ``name = value`` lines in the snapshot's folder or the one above it; without one,
pynbody assumes 1 kpc and 1e10 Msol (G = 1), which puts sphtest's thesis-unit
densities 4x off. sphtest writes ``PREFIX.param`` beside every IC, glass and run:
dKpcUnit, dMsolUnit (pkdgrav3's meaning: G = 1), bComove = 0 (physical, not
comoving, coordinates) and the gas's gamma and mean molecular weight. It has no
bDoublePos = 0: pynbody takes the text "0" as true and would read float32 positions
as doubles (sphtest writes float32; leaving the flag out means that). pynbody takes the first ``*.param`` it finds, so a folder should
hold runs of one set of units (sphtest's presets all use the thesis's).
"""
from __future__ import annotations

from pathlib import Path

from .atomic import write_text
from .units import Units

SUFFIX = ".param"


def param_path(prefix) -> Path:
    """``PREFIX.param``."""
    prefix = Path(prefix)
    return prefix.with_name(prefix.name + SUFFIX)


def param_text(units: Units, *, gamma: float, mean_molecular_weight: float, what: str) -> str:
    """The file's text; ``what`` says which Tipsy files it describes (a comment)."""
    lines = [f"# Units of {what}, written by sphtest for pynbody and other Tipsy readers",
             "# (code units with G = 1, as pkdgrav3 and gasoline define them).",
             f"dKpcUnit = {units.kpc_unit!r}",
             f"dMsolUnit = {units.msol_unit!r}",
             "bComove = 0",
             f"dConstGamma = {float(gamma)!r}",
             f"dMeanMolWeight = {float(mean_molecular_weight)!r}"]
    return "\n".join(lines) + "\n"


def write_param(prefix, units: Units, *, gamma: float, mean_molecular_weight: float = 1.0,
                what: str | None = None) -> Path | None:
    """Write ``PREFIX.param`` atomically and return its path; nothing for dimensionless units
    (without dKpcUnit and dMsolUnit there is no physical unit to tell)."""
    if units.is_dimensionless:
        return None
    path = param_path(prefix)
    write_text(path, param_text(units, gamma=gamma, mean_molecular_weight=mean_molecular_weight,
                                what=what or f"{Path(prefix).name}'s Tipsy files"))
    return path
