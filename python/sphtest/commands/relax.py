"""``sphtest relax``: make a glass, relax an existing distribution, or run a
relaxation parameter file; write Tipsy + sidecar, a per-step history and figures."""
from __future__ import annotations

import csv
import io
from dataclasses import dataclass, replace
from pathlib import Path

import click
import numpy as np

from ..io import atomic, gasoline, tipsy
from ..glass import make as G
from ..errors import UserError
from ..glass.quality import format_quality, infer_grid_shape, measure_density, quality
from ..io.jsonsafe import plain
from ..io.units import Units
from ..progress import Progress
from . import SHORT_HELP


def _numbers(text, name, kind=float):
    try:
        values = tuple(kind(v) for v in str(text).split(","))
    except ValueError:
        raise UserError(f"--{name}: {text!r}; expected comma-separated numbers") from None
    return values


def _progress(steps: int, quiet: bool) -> tuple[Progress, object]:
    """The display and the per-step callback of ``glass.relax``: noise and vrms after the count."""
    bar = Progress(steps, "relax", "step", quiet=quiet)

    def report(row):
        bar.set(row["step"], noise=f"{100 * row['density_noise']:.3f} %", vrms=f"{row['vrms']:.3g}")
    return bar, report


def _say(quiet, text):
    if not quiet:
        click.echo(text)


def write_history(path, history) -> None:
    """The per-step history as CSV (columns of glass.HISTORY_COLUMNS)."""
    buf = io.StringIO()
    writer = csv.writer(buf)
    writer.writerow(G.HISTORY_COLUMNS)
    for row in history:
        writer.writerow(["" if row.get(c) is None else row.get(c) for c in G.HISTORY_COLUMNS])
    atomic.write_text(path, buf.getvalue())


def _outputs(out: Path):
    stem = out.with_suffix("") if out.suffix else out
    return {"history": Path(f"{stem}_history.csv"), "density": Path(f"{stem}_density.png"),
            "vrms": Path(f"{stem}_vrms.png"), "slice": Path(f"{stem}_slice.png")}


def _figures(out: Path, before, after, history, box, quiet):
    from ..glass import plots as plots_glass
    from ..glass.quality import MEASURE_NSMOOTH

    paths = _outputs(out)
    write_history(paths["history"], history)
    steps = history[-1]["step"]
    dim = before[0].shape[1]
    note = f"density by the cubic spline at nSmooth {MEASURE_NSMOOTH[dim]:g} (the thesis's measurement)"
    plots_glass.density_before_after(paths["density"], before, after if steps else None,
                                     labels=("start", f"after {steps} steps") if steps else
                                     ("start (no relaxation steps)",), kernel_note=note)
    written = [paths["history"], paths["density"]]
    if plots_glass.vrms_history(paths["vrms"], history, label=out.name):
        written.append(paths["vrms"])
    else:
        paths["vrms"].unlink(missing_ok=True)  # an older run's history would mislead
    plots_glass.particle_slice(paths["slice"], after[0], box, rho=after[1], title=out.name)
    written.append(paths["slice"])
    _say(quiet, "wrote " + ", ".join(str(p) for p in written)
         + ("" if steps else " (no steps: no relaxation history figure)"))


def _resolve_infile(par_path: Path, name: str) -> Path:
    p = Path(name)
    if p.is_absolute():
        return p
    beside = par_path.parent / p
    return beside if beside.exists() or not p.exists() else p


def _load_parfile(par_file, steps, quiet, threads):
    """The relaxation parameter file as `sphtest run` reads it (nSteps from --steps if set), and its IC.

    The same checks as a run (the built-in engine's limits, a periodic box, the IC's
    particles); only the IC is looked for beside the parameter file first.
    """
    from ..engine import runner
    from ..io import params as parameters

    overrides = {"nSteps": int(steps)} if steps is not None else None
    prm = parameters.load(par_file, overrides=overrides)
    for warning in prm.warnings:
        _say(quiet, f"warning: {warning}")
    infile = prm.get("achInFile") or ""
    if not infile:
        raise UserError(f"{prm.label()}: achInFile is not set; expected the IC to relax")
    settings = replace(runner.settings_from(prm, threads=threads), infile=_resolve_infile(Path(par_file), infile))
    return settings, runner.load_initial_conditions(settings.infile, settings)


def _run_parfile(par_file, steps, out, quiet, threads):
    """Run a pkdgrav3 relaxation parameter file as given (nSteps from --steps if set)."""
    s, (snap, pos, vel, mass, u) = _load_parfile(par_file, steps, quiet, threads)
    config, dim = s.engine, s.engine.dim
    box = tuple(config.box[:dim])
    damper = config.velocity_damper
    _say(quiet, f"{s.parfile}: {len(mass)} particles from {s.infile}, box {' x '.join(f'{b:g}' for b in box)} "
                f"(from the parameter file), {s.n_steps} steps of dDelta {s.delta:g}, damper {damper:g}")
    rho0 = measure_density(pos, box, dim, threads=threads)
    bar, progress = _progress(s.n_steps, quiet)
    with bar:
        pos_out, history, eng = G.relax(pos, box, dim, steps=s.n_steps, dDelta=s.delta, damper=damper, config=config,
                                        u=u, u0=None, mass=mass, vel=vel, progress=progress, threads=threads)
    state = eng.state()
    temp = s.units.T_from_u(state["u"], s.gamma, s.mu)
    c0 = float(np.mean(state["sound"]))
    q = quality(pos_out, box, dim, temperature=temp, vel=state["vel"][:, :dim], sound_speed=c0, threads=threads)
    out = Path(out) if out else Path(f"{s.outname or 'relax'}.tipsy")
    snap_out = tipsy.gas_snapshot(state["time"], state["mass"], state["pos"], vel=state["vel"], rho=state["rho"],
                                  temp=temp, hsmooth=state["fball"] / 2.0)
    tipsy.write(out, snap_out)
    side = {"kind": "glass", "n": int(eng.n), "dim": dim, "box": list(box), "parameter_file": str(par_file),
            "input": str(s.infile), "gamma": s.gamma, "units": s.units.as_dict(),
            "recipe": {"parameter_file": str(par_file), "steps": s.n_steps, "steps_done": history[-1]["step"],
                       "dDelta": s.delta, "damper": damper, "kernel": config.kernel, "n_smooth": config.n_smooth},
            "quality": q}
    atomic.write_text(G.sidecar_path(out), _json(side))
    gasoline.write_param(out.with_suffix(""), s.units, gamma=s.gamma, mean_molecular_weight=s.mu, what=out.name)
    _say(quiet, f"wrote {out} and {G.sidecar_path(out)}")
    _say(quiet, "quality: " + format_quality(q))
    _figures(out, (pos, rho0), (pos_out, measure_density(pos_out, box, dim, threads=threads)), history, box, quiet)


def _json(data) -> str:
    import json

    return json.dumps(plain(data), indent=2) + "\n"


@click.command("relax", short_help=SHORT_HELP["relax"])
@click.argument("par_file", metavar="[PARFILE.par]", required=False, type=click.Path(dir_okay=False))
@click.option("--shape", help="Particle grid, e.g. 128,16,16 (prod = N); the start is laid on it.")
@click.option("--box", "box_text", help="Box lengths in code units, e.g. 1,0.125,0.125 (centred on 0).")
@click.option("--dim", type=int, default=None, help="Dimension 1, 2 or 3 [default: number of --shape entries].")
@click.option("--start", type=click.Choice(G.START_KINDS), default="perturbed", show_default=True,
              help="Start distribution: perturbed grid (U(0.1,0.9) of a cell), uniform random, grid + random velocities.")
@click.option("--velocity", type=float, default=0.0, show_default=True,
              help="RMS start speed for --start grid-velocities [code units].")
@click.option("--seed", type=int, default=0, show_default=True, help="Random seed (reproducible starts).")
@click.option("--steps", type=int, default=None,
              help=f"Relaxation steps [default: {G.RECOMMENDED['steps']}; a parameter file's nSteps].")
@click.option("--dt", "dDelta", type=float, default=None,
              help=f"Base step dDelta [code time; default: {G.RECOMMENDED['courant']:g} spacing / sound speed].")
@click.option("--damper", type=float, default=G.RECOMMENDED["damper"], show_default=True,
              help="dVelocityDamper: e-foldings of velocity per base step.")
@click.option("--kernel", type=int, default=G.RECOMMENDED["kernel"], show_default=True,
              help="Relaxation kernel: 0 cubic spline, 1-3 Wendland C2/C4/C6.")
@click.option("--nsmooth", type=float, default=None,
              help="Relaxation neighbour number [default: 32 (3D cubic spline) / 128 (3D Wendland); less in 1D/2D].")
@click.option("--gamma", type=float, default=1.4, show_default=True, help="Adiabatic index dConstGamma.")
@click.option("--alpha", type=float, default=G.RECOMMENDED["alpha"], show_default=True, help="Viscosity alpha.")
@click.option("--beta", type=float, default=G.RECOMMENDED["beta"], show_default=True, help="Viscosity beta.")
@click.option("--temperature", type=float, default=G.THESIS_TEMPERATURE, show_default=True,
              help="Temperature T* at the mean density [K].")
@click.option("--units", "units_text", default="0.02,1.96e4", show_default=True,
              help="Code units KPC,MSOL (dKpcUnit, dMsolUnit).")
@click.option("--isentrope-every", type=int, default=G.RECOMMENDED["isentrope_every"], show_default=True,
              help="Put every particle back on the isentrope every K steps (0: only at the start).")
@click.option("--stop-at", "stop_at", multiple=True, metavar="NAME=VALUE",
              help="Stop once the target is met: noise=0.002 (density sigma/mean, cubic spline) or vrms=1e-5.")
@click.option("--tile", "tile_text", default=None, help="Repeat the relaxed glass n,m,k times before writing.")
@click.option("--input", "input_path", type=click.Path(dir_okay=False, exists=True), default=None,
              help="Relax this Tipsy file's gas instead of a new start.")
@click.option("--threads", type=int, default=0, help="Engine threads [default: by the particle count, at most OMP_NUM_THREADS or the cores].")
@click.option("--quiet", "-q", is_flag=True, help="No progress output (for CI).")
@click.option("-o", "--output", "out", type=click.Path(dir_okay=False), default=None,
              help="Output Tipsy file (a sidecar OUT.json, OUT_history.csv and OUT_*.png go beside it).")
def command(par_file, shape, box_text, dim, start, velocity, seed, steps, dDelta, damper, kernel, nsmooth, gamma,
            alpha, beta, temperature, units_text, isentrope_every, stop_at, tile_text, input_path, threads, quiet,
            out):
    """Make a glass-like particle distribution by damped relaxation (thesis §3.3).

    \b
    sphtest relax --shape 128,16,16 --box 1,0.125,0.125 -o glass.tipsy
    sphtest relax --input FILE.tipsy --steps 800 -o relaxed.tipsy
    sphtest relax PARFILE.par [--steps N]

    Particles start on one isentrope (T_i = T* (rho*/rho_i)^(1-gamma)) and, with
    --isentrope-every K, are put back on it every K steps. Quality figures (density
    and pressure noise with the cubic spline at nSmooth 32 in 3D, vrms, structure
    factor at the start grid's wave vectors) are printed and stored in the sidecar.
    """
    if par_file is not None:
        if shape or input_path:
            raise UserError(f"{par_file}: a parameter file with --shape/--input; expected one of them")
        if steps is not None and steps < 0:
            raise UserError(f"--steps: {steps}; expected a step count >= 0")
        _run_parfile(par_file, steps, out, quiet, threads)
        return
    if out is None:
        raise UserError("-o: no output file given; expected -o OUT.tipsy")
    if damper < 0:
        raise UserError(f"--damper: {damper:g}; expected a damping >= 0 (e-foldings of velocity per step)")
    if not temperature > 0:
        raise UserError(f"--temperature: {temperature:g}; expected a temperature > 0 K")
    units = _units(units_text)
    stop = G._parse_stop(",".join(stop_at)) if stop_at else None
    steps = G.RECOMMENDED["steps"] if steps is None else steps
    if steps < 0:
        raise UserError(f"--steps: {steps}; expected a step count >= 0")
    u0 = float(units.u_from_T(temperature, gamma))
    box_given = _numbers(box_text, "box") if box_text else None
    if input_path:
        start_set = _start_from_input(input_path, box_given, dim, quiet)
    else:
        start_set = _start_from_shape(shape, box_given, dim, start, seed, velocity)
    settings = {"steps": steps, "dDelta": dDelta, "damper": damper, "kernel": kernel, "n_smooth": nsmooth,
                "gamma": gamma, "alpha": alpha, "beta": beta, "isentrope_every": isentrope_every, "stop_at": stop,
                "temperature": temperature, "u0": u0}
    _relax_and_write(start_set, settings, Path(out), units, tile_text, quiet, threads)


@dataclass
class _StartSet:
    """The particles a relaxation starts from, where they sit and what made them."""

    pos: np.ndarray
    vel: np.ndarray | None
    box: tuple
    dim: int
    density: float                  # the mean density the glass file is written at
    grid_shape: tuple | None        # the start grid (structure factor), if there is one
    recipe: dict


def _units(units_text) -> Units:
    unit_values = _numbers(units_text, "units")
    if len(unit_values) != 2:
        raise UserError(f"--units: {units_text!r}; expected KPC,MSOL, e.g. 0.02,1.96e4")
    try:
        return Units(*unit_values)
    except ValueError as err:
        raise UserError(f"--units: {units_text}: {err}") from None


def _start_from_input(input_path, box_given, dim, quiet) -> _StartSet:
    glass, source = G.read_glass(input_path, box=box_given, dim=dim)
    snap = tipsy.read(input_path)
    density = float(np.sum(snap.gas["mass"])) / glass.volume
    _say(quiet, f"{input_path}: {glass.n} particles, box {' x '.join(f'{b:g}' for b in glass.box)} "
                f"from the {source}")
    return _StartSet(glass.pos, snap.gas_vel()[:, : glass.dim], glass.box, glass.dim, density,
                     infer_grid_shape(glass.n, glass.box, glass.dim), {"input": str(input_path), "box_from": source})


def _start_from_shape(shape, box_given, dim, start, seed, velocity) -> _StartSet:
    if not shape:
        raise UserError("--shape: not given; expected a particle grid such as 32,32,32 (or --input / PARFILE)")
    shape_t = _numbers(shape, "shape", int)
    dim = len(shape_t) if dim is None else dim
    if dim not in (1, 2, 3):
        raise UserError(f"--dim: {dim}; expected 1, 2 or 3")
    if box_given is None:
        raise UserError("--box: not given; expected box lengths such as 1,1,1")
    pos0, vel0 = G.start_positions(start, shape_t, box_given, dim, seed=seed, velocity=velocity)
    return _StartSet(pos0, vel0, box_given, dim, 1.0, shape_t if start != "random" else None,
                     {"shape": list(shape_t), "start": start, "seed": seed, "velocity": velocity})


def _relax_and_write(start: _StartSet, settings: dict, out: Path, units: Units, tile_text, quiet, threads) -> None:
    """Relax the start set, measure the glass, tile it if asked, write it with its sidecar and figures."""
    box, dim, gamma, u0 = start.box, start.dim, settings["gamma"], settings["u0"]
    n = start.pos.shape[0]
    settings["n_smooth"] = G.default_n_smooth(settings["kernel"], dim) if settings["n_smooth"] is None \
        else settings["n_smooth"]
    if settings["dDelta"] is None:
        spacing = (float(np.prod(box)) / n) ** (1.0 / dim)
        settings["dDelta"] = G.RECOMMENDED["courant"] * spacing / G.sound_speed(u0, gamma)
    _say(quiet, f"relaxing {n} particles in {dim}D: {settings['steps']} steps of dDelta {settings['dDelta']:.4g}, "
                f"damper {settings['damper']:g}, kernel {settings['kernel']} nSmooth {settings['n_smooth']:g}, "
                f"isentrope every {settings['isentrope_every'] or 'never'}")
    rho0 = measure_density(start.pos, box, dim, threads=threads)
    relax_args = {k: settings[k] for k in ("steps", "dDelta", "damper", "kernel", "n_smooth", "gamma", "alpha",
                                           "beta", "isentrope_every", "stop_at", "u0")}
    bar, progress = _progress(settings["steps"], quiet)
    with bar:
        pos, history, eng = G.relax(start.pos, box, dim, **relax_args, vel=start.vel, progress=progress,
                                    threads=threads)
    u_rel = eng.get("u") / u0
    q = quality(pos, box, dim, temperature=u_rel, grid_shape=start.grid_shape, vel=eng.get("vel")[:, :dim],
                sound_speed=G.sound_speed(u0, gamma), threads=threads)
    recipe = dict(start.recipe)
    recipe.update({"box": list(box), "dim": dim, "steps": settings["steps"], "steps_done": history[-1]["step"],
                   **{k: settings[k] for k in ("dDelta", "damper", "kernel", "n_smooth", "gamma", "alpha", "beta",
                                               "isentrope_every")},
                   "stop_at": settings["stop_at"] or {}, "temperature": settings["temperature"], "u0": u0})
    glass = G.Glass(pos=pos, box=tuple(box), dim=dim, recipe=recipe, quality=q, u_rel=u_rel)
    _say(quiet, "quality: " + format_quality(q))
    final = glass
    if tile_text:
        final = G.tile(glass, _numbers(tile_text, "tile", int))
        _say(quiet, f"tiled {tile_text}: {final.n} particles in {' x '.join(f'{b:g}' for b in final.box)}")
    G.write_glass(out, final, settings["temperature"], units, gamma, density=start.density)
    _say(quiet, f"wrote {out} and {G.sidecar_path(out)}")
    rho1 = measure_density(pos, box, dim, threads=threads)
    _figures(out, (start.pos, rho0), (pos, rho1), history, box, quiet)
