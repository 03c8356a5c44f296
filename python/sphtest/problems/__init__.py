"""Test problems, one package each, found by name.

``problems/<name>/`` is one test problem. Its ``__init__.py`` defines ``PROBLEM``, a
:class:`~sphtest.problems.problem.Problem`, from the package's modules:

- ``ic.py``: the IC builder, from a layout (counts and boxes known without
  relaxing anything) and the glasses it needs (``common.glass_block``), to a
  ``common.IC`` (Tipsy snapshot, run parameters, sidecar scene);
- ``exact.py``: the exact (or reference) solution;
- ``presets.py``: named setups (``ci`` is the default; ladders have several
  resolutions), as :class:`~sphtest.problems.presets.Preset`;
- ``metrics.py``: ``score(particles, scene, t)``, metrics of a snapshot against the
  exact solution, with ``details["resolution"]`` (what the bounds scale with) and
  ``details["unmeasurable"]`` ({metric: reason});
- ``bounds.py``: calibrated bounds per preset (``<name>-<dim>d``), constants or
  :class:`~sphtest.scoring.bounds.Scaled` laws in the resolution;
- ``figures.py``: the figure ``sphtest compare --plot`` draws of a score;
- ``analytic.py``: the sampled exact profile ``sphtest analytic`` writes, from a
  sidecar or the standard problem;
- the sidecar's problem keys, checked by ``check_scene`` (``io/scene.py`` checks
  the keys every sidecar has).

``sphtest ic NAME``, ``analytic NAME``, ``compare`` (by the sidecar's ``test``), the
suites (``ic = { test = NAME }``) and the stability suite find a problem through
:func:`get`. Adding a problem is one package and its name in ``_PACKAGES``.
"""
from __future__ import annotations

import importlib

from ..errors import UserError

# Registered problems, in the order `sphtest ic --help` lists them.
_PACKAGES = ("sod", "sedov", "square", "gresho", "noh", "kh")


def names() -> tuple:
    """The registered problems' names."""
    return _PACKAGES


def get(name: str):
    """The :class:`~sphtest.problems.problem.Problem` called ``name``; a one-line error lists the names."""
    if name not in _PACKAGES:
        raise UserError(f"test {name!r} is unknown; expected one of {', '.join(_PACKAGES)}")
    return importlib.import_module(f".{name}", __name__).PROBLEM


def all_problems() -> list:
    """Every registered problem."""
    return [get(name) for name in _PACKAGES]
