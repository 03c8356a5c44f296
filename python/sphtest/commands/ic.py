"""``sphtest ic``: write a test's initial conditions as PREFIX.tipsy + PREFIX.par + PREFIX.json."""
from __future__ import annotations

import time

import click

from .. import problems
from ..errors import UserError
from ..progress import Progress
from ..problems import common, presets
from ..problems.sedov import ic as sedov
from . import SHORT_HELP


def _say(quiet: bool, text: str) -> None:
    if not quiet:
        click.echo(text, err=True)


class _GlassProgress:
    """A progress display per glass the IC relaxes (one read from the cache shows none)."""

    def __init__(self):
        self.bar, self.count = None, 0

    def __call__(self, row):
        if row["step"] == 0:
            self.close()
            self.count += 1
            self.bar = Progress(row.get("steps"), f"relaxing glass {self.count}", "step")
        self.bar.set(row["step"], noise=f"{100 * row['density_noise']:.2f} %", vrms=f"{row['vrms']:.2g}")

    def close(self):
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def _preset_help() -> str:
    lines = []
    for problem in problems.all_problems():
        lines.append(f"{problem.name}: {', '.join(problem.presets)}")
    return "; ".join(lines)


@click.command("ic", short_help=SHORT_HELP["ic"])
@click.argument("test", type=click.Choice(sorted(problems.names())))
@click.option("-o", "--output", "prefix", default=None, metavar="PREFIX",
              help="Write PREFIX.tipsy, PREFIX.par, PREFIX.json (ladders: PREFIX-r<N>.*).")
@click.option("--preset", default=None, metavar="NAME",
              help=f"Named setup (default ci). {_preset_help()}. --list shows what each is.")
@click.option("--dim", type=click.IntRange(1, 3), default=None, help="Space dimensions (default: the preset's).")
@click.option("--resolution", type=click.IntRange(min=1), default=None, metavar="N",
              help="sod: particles along x on the dense (left) side; sedov, gresho, noh: particles per "
                   "axis. Picks one IC from a ladder.")
@click.option("--inject", type=click.Choice(sedov.INJECTIONS), default=None,
              help="sedov: energy into a ball around the centre or into the one particle nearest it.")
@click.option("--radius", type=float, default=None, metavar="R",
              help="sedov ball: the particles within r < R (code lengths; thesis 0.02).")
@click.option("--count", type=click.IntRange(min=1), default=None, metavar="K",
              help="sedov ball: the K particles nearest the centre (default: 71 as the thesis, "
                   "or those within r < 0.05 if 71 reach further).")
@click.option("--energy", type=float, default=None, metavar="J",
              help=f"sedov: blast energy in J (default {sedov.ENERGY_J:g}; per unit length in 2D, area in 1D).")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the glasses' start positions.")
@click.option("--cache", type=click.Path(file_okay=False), default=None, metavar="DIR",
              help="sphtest's cache folder; glasses go to DIR/glasses, shared with suites and sweeps "
                   "[default: $SPHTEST_CACHE, else $XDG_CACHE_HOME/sphtest, else ~/.cache/sphtest].")
@click.option("--list", "list_presets", is_flag=True, help="List the presets with their particle counts and exit.")
@click.option("-q", "--quiet", is_flag=True, help="No progress output (a bar per glass relaxed, with its ETA).")
def command(test, prefix, preset, dim, resolution, inject, radius, count, energy, seed, cache, list_presets,
            quiet):
    """Write the initial conditions of TEST (sod, sedov, ...) as the thesis built them.

    PREFIX.tipsy is the gas (big-endian, temp in K, rho and hsmooth = fBall/2 from a
    density pass), PREFIX.par a pkdgrav3 2023 parameter file with the thesis's run
    settings (achInFile and achOutName are basenames: run it from PREFIX's folder;
    1D/2D files are sphtest-only), PREFIX.json the scene sidecar for `sphtest compare`,
    PREFIX.param the units for pynbody (gasoline style: dKpcUnit, dMsolUnit, bComove).
    Glasses are relaxed once and cached by their recipe.
    """
    if list_presets:
        for p in problems.get(test).presets.values():
            counts = ", ".join(f"{b.resolution}: {b.layout().n_particles}" for b in presets.resolve(test, p.name))
            click.echo(f"{p.name:<10} {p.dim}D  {p.description}  [{counts} particles]")
        return 0
    if prefix is None:
        raise UserError("ic: no -o PREFIX; expected -o PREFIX (writes PREFIX.tipsy, PREFIX.par, PREFIX.json)")
    builds = presets.resolve(test, preset, dim=dim, resolution=resolution, inject=inject, radius=radius,
                             count=count, energy=energy)
    for b in builds:
        b.layout()        # refuse an impossible resolution before relaxing anything
    for b in builds:
        start = time.perf_counter()
        _say(quiet, f"{test} {b.preset.name}: {b.dim}D, resolution {b.resolution}, "
                    f"{b.layout().n_particles} particles")
        progress = None if quiet else _GlassProgress()
        try:
            ic = b.build(seed=seed, cache=cache, glass_options={"progress": progress} if progress else None)
        finally:
            if progress:
                progress.close()
        files = common.write_ic(f"{prefix}{b.suffix}", ic)
        _say(quiet, f"wrote {files.tipsy}, {files.par}, {files.json}, {files.param} "
                    f"({time.perf_counter() - start:.1f} s)")
    return 0

