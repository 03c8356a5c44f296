"""``sphtest analytic``: write a problem's exact profile as CSV (and a figure)."""
from __future__ import annotations

import io
import math
from pathlib import Path

import click
import numpy as np

from .. import problems
from ..errors import UserError
from ..io.atomic import write_bytes, write_text
from ..problems.profile import Profile, load_sidecar, number
from . import SHORT_HELP

def plot_profile(profile: Profile, path: Path) -> None:
    """Four panels (rho, v, P, u against x or r) as a PNG, written atomically."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 6.5), layout="constrained")
    FigureCanvasAgg(fig)
    coord = profile.columns[profile.coordinate]
    labels = {"rho": r"density $\rho$", "v": "velocity $v$", "P": "pressure $P$",
              "u": "specific internal energy $u$"}
    for i, key in enumerate(("rho", "v", "P", "u")):
        ax = fig.add_subplot(2, 2, i + 1)
        values = np.where(np.isfinite(profile.columns[key]), profile.columns[key], np.nan)
        if key == "u" and profile.coordinate == "r":
            values = np.where(values > 0, values, np.nan)
        ax.plot(coord, values, color="k", lw=1.2)
        ax.set_xlabel(f"${profile.coordinate}$ [code units]")
        ax.set_ylabel(labels[key])
        if key == "u" and profile.coordinate == "r":
            ax.set_yscale("log")  # u diverges towards the blast centre
        ax.grid(alpha=0.3)
    fig.suptitle(profile.title, fontsize=10)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120)
    write_bytes(path, buf.getvalue())


@click.command("analytic", short_help=SHORT_HELP["analytic"])
@click.argument("test", type=click.Choice(problems.names()))
@click.option("--time", "-t", "time_", type=float, required=True,
              help="Simulation time in code units; the exact solution is taken at TIME - t0 "
                   "(t0 from the sidecar, 0 without one).")
@click.option("--dim", type=click.IntRange(1, 3), default=None,
              help="Sedov and Noh geometry: 1 planar, 2 cylindrical, 3 spherical. "
                   "[default: the sidecar's, else 3 for sedov, 2 for noh; ignored for sod and gresho]")
@click.option("--gamma", type=float, default=None,
              help="Adiabatic index. [default: the sidecar's, else 1.4 for sod, 5/3 for the others]")
@click.option("--ic", "sidecar", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="IC sidecar JSON (written by `sphtest ic`) giving the scene: states, "
                   "interfaces, box, blast energy, t0. [default: the standard problem]")
@click.option("-n", "--points", type=click.IntRange(min=2), default=1000, show_default=True,
              help="Number of sample points.")
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="CSV file to write. [default: print the CSV to stdout]")
@click.option("--plot", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Also write a PNG figure of the profile here.")
def command(test, time_, dim, gamma, sidecar, points, output, plot):
    """Write the exact TEST profile (sod, sedov, ...) at a given time as CSV.

    Columns: x (sod) or r (the others), then rho, v, P, u (specific internal energy),
    all in code units; v is the radial velocity, for gresho the azimuthal one. Without
    --ic the standard problems: Sod with rho 1 | 0.125, P 1 | 0.1, gamma 1.4, interface
    at 0 on [-0.5, 0.5]; Sedov with E 1, rho0 1, gamma 5/3, spherical, on r in
    [0, 1.2 r_s]; the Gresho vortex (steady) on r in [0, 0.5]; Noh with rho0 1, v0 1,
    gamma 5/3, cylindrical, on r in [0, 3 r_s].
    """
    t0, data = 0.0, None
    if sidecar is not None:
        data = load_sidecar(sidecar)
        declared = data.get("test")
        if declared != test:
            raise UserError(f"{sidecar}: test: {declared!r}; expected {test!r} to match the command")
        t0 = number(sidecar, data, "t0", default=0.0)
    if not math.isfinite(time_):
        raise UserError(f"--time: {time_}; expected a finite time in code units")
    elapsed = time_ - t0
    if elapsed < 0:
        where = f"{sidecar}: t0 = {t0:g}" if sidecar is not None else "--time"
        raise UserError(f"{where}: time {time_:g} is before the start; expected --time >= {t0:g}")
    profile = problems.get(test).profile(elapsed, gamma, dim, points, sidecar, data)
    text = profile.csv()
    if output is None:
        click.echo(text, nl=False)
    else:
        write_text(output, text)
    if plot is not None:
        plot_profile(profile, plot)
