"""Named IC setups: the thesis's, CI-sized ones, and convergence ladders.

A preset fixes the dimension, the geometry and one resolution (or several: a
ladder writes one IC per resolution). Command-line options override its fields.
Every preset keeps the thesis's units, states, blast energy and run settings.
Each problem lists its own (``problems/<name>/presets.py``); this module resolves
a command line against them.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

from .. import problems
from ..errors import UserError
from . import common

DEFAULT_PRESET = "ci"

# CI-sized scenes take a cheaper glass than the recommended one (Wendland C4 with
# 128 neighbours for 400 steps): Wendland C2 with 50 neighbours (no pairing at
# that number) for 100 steps, minutes less on 2 cores, noise about 1 %.
CI_GLASS = {"kernel": 1, "n_smooth": 50.0, "steps": 100}
CI_GLASS_2D = {"kernel": 1, "n_smooth": 20.0, "steps": 100}
# The thesis-sized scenes tile a 16^3 glass (the recommended recipe, ~1.5 min on 2
# cores) instead of a 32^3 one (~5-13 min): a periodic glass tiles without seams and
# the 16^3 tiles measure as a whole 32^3 relaxation does (benchmarks/glass_tiling.py).
THESIS_GLASS = {"tile_side": 16}


@dataclass(frozen=True)
class Preset:
    name: str
    test: str                      # the problem's name
    dim: int
    resolutions: tuple             # one: a single IC; several: a ladder
    description: str
    glass: dict | None = None      # overrides of the glass recipe (sphtest.glass.make.RECOMMENDED)
    run: dict | None = None        # overrides of the thesis's run parameters (nSmooth, viscosity, ...)
    options: dict = field(default_factory=dict)   # the problem's own settings (sod geometry, sedov inject...)

    @property
    def is_ladder(self) -> bool:
        return len(self.resolutions) > 1


def get_preset(test: str, name: str | None = None) -> Preset:
    """A preset by test and name (default ``ci``); a one-line error lists the names."""
    if test not in problems.names():
        raise UserError(f"ic: test {test!r} is unknown; expected one of {', '.join(problems.names())}")
    table = problems.get(test).presets
    name = name or DEFAULT_PRESET
    try:
        return table[name]
    except KeyError:
        raise UserError(f"--preset: {name!r} is not a {test} preset; expected one of {', '.join(table)}") from None


@dataclass(frozen=True)
class Build:
    """One IC to build: the preset it came from and the resolved settings."""

    preset: Preset
    dim: int
    resolution: int
    suffix: str                    # "" for a single IC, "-r<N>" for a ladder rung

    @property
    def options(self) -> dict:
        return self.preset.options

    @property
    def n_smooth(self):
        """The nSmooth the preset's .par runs with (None: the problem's default). The IC's
        density pass (the Tipsy file's rho and hsmooth, the sidecar's n_smooth) takes it."""
        return (self.preset.run or {}).get("nSmooth")

    def layout(self):
        """Counts and boxes without relaxing anything."""
        return problems.get(self.preset.test).layout(self)

    def build(self, *, seed: int = 0, cache=None, glass_options: dict | None = None) -> common.IC:
        """Make the IC (relaxing or reading the cached glasses it needs)."""
        p = self.preset
        label = p.name if self.suffix == "" else f"{p.name}{self.suffix}"
        glass_options = {**(p.glass or {}), **(glass_options or {})} or None
        ic = problems.get(p.test).build(self, label=label, seed=seed, cache=cache, glass_options=glass_options)
        ic.parameters.update(p.run or {})
        return ic


def _refuse_foreign_options(test: str, given: dict, accepted: tuple) -> None:
    foreign = [k for k in given if k not in accepted]
    if foreign:
        owners = sorted({q.name for q in problems.all_problems() for k in foreign if k in q.options})
        flags = "/".join(f"--{k}" for k in foreign)
        one = len(foreign) == 1
        raise UserError(f"ic {test}: {flags} {'is' if one else 'are'} for {' and '.join(owners) or 'no test'}; "
                        f"expected {'no ' + flags if one else 'none of them'} for {test}")


def resolve(test: str, preset: str | None = None, *, dim: int | None = None, resolution: int | None = None,
            **options) -> list:
    """The ICs a command line asks for: one Build per resolution (a ladder gives several).

    ``--dim`` replaces the preset's dimension (resolution then defaults to the
    dimension's CI size); ``--resolution`` picks a single IC; ``options`` (None when
    not given) are the problem's own (sedov: ``inject``, ``radius``, ``count``,
    ``energy``), checked and merged by the problem.
    """
    p = get_preset(test, preset)
    problem = problems.get(test)
    given = {k: v for k, v in options.items() if v is not None}
    _refuse_foreign_options(test, given, problem.options)
    changes = {}
    merged = problem.resolve_options(p, given, dim) if problem.resolve_options else dict(p.options)
    if merged != p.options:
        changes["options"] = merged
    if dim is not None and dim != p.dim:
        if dim not in problem.default_resolution:
            dims = " or ".join(str(d) for d in sorted(problem.default_resolution))
            raise UserError(f"ic {test}: --dim {dim}: {test} has no {dim}D setup; expected --dim {dims}")
        changes["dim"] = dim
        changes["resolutions"] = (problem.default_resolution[dim],) if resolution is None else (resolution,)
    if resolution is not None:
        changes["resolutions"] = (int(resolution),)
    if changes:
        p = replace(p, **changes)
    if p.is_ladder:
        return [Build(p, p.dim, n, f"-r{n}") for n in p.resolutions]
    return [Build(p, p.dim, p.resolutions[0], "")]
