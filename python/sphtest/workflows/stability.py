"""The stability suite: scenes where SPH methods fail, each shown next to the variant that works.

A case is a scene (an IC built by :mod:`sphtest.problems` or a glass relaxed by
:mod:`sphtest.glass.make`), two or more method variants (parameter changes in
pkdgrav3's names), one detector and the verdict each variant must give
(``expected`` = "fails" or "passes"). A record's ``ok`` says whether the
detector saw what it should. The symptoms are those of the thesis's chapter 4
and the textbook failures around them:

========================  ======================================================  =====================
case                      variants (expected)                                     detector
========================  ======================================================  =====================
``sedov-accel``           Courant only (fails), + acceleration criterion,         escaped particles /
                          + neighbour rung limiter (pass)                          engine guard
``contradiction``         bGasOnTheFlyPrediction + bGasConsistentPrediction       parameter check
                          (refused), consistent only (runs)
``sod-cube``              cubic box 16 (fails), long tube 64, same count (passes)  shock width / plateau
``sod-no-viscosity``      alpha = beta = 0 (fails), thesis viscosity (passes)      post-shock v noise
``pairing``               cubic spline at nSmooth 150 (fails), Wendland C2         pairing fraction
``random-ic``             unrelaxed random IC (fails), glass (passes)              IC density noise
``max-rung``              dDelta 0.1 with iMaxRung 1 (fails), rungs free (passes)  escaped particles /
                                                                                   engine guard
``contact-blip``          no conductivity (fails), dSphConductivity 1 (passes)     pressure blip
``square``                density-entropy SPH (fails), + dSphConductivity 1        square's edge bulge
                          (passes), the square test at N = 64 to t = 1
``gresho-viscosity``      constant alpha 1 (fails), Balsara's switch (passes)      vortex kinetic energy
                                                                                   loss at t = 1
``noh-wall-heating``      no conductivity (fails), dSphConductivity 1 (passes)     centre entropy excess
                                                                                   over the plateau's
``kh-viscosity``          constant alpha 1 (fails), Balsara's switch, + the        seeded mode against
                          conductivity (pass), McNally's band at 64^2 to t = 1     linear theory
========================  ======================================================  =====================

Every run goes the way a user's does: the IC triple is written with
``problems.common.write_ic``, the variant's parameter file with ``params.write``, read
back with ``params.load`` and turned into engine settings by
``runner.settings_from``; particles come from ``runner.load_initial_conditions``;
the final state is scored by ``score.score_snapshot`` against the IC's sidecar.
Each variant's folder can be rerun with ``sphtest run`` and compared with
``sphtest compare``. With ``--code NAME`` the variants run on another code instead
(:mod:`sphtest.workflows.stability_codes`).
"""
from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from ..scoring import detectors, score
from ..scoring.bounds import bounds_for
from ..glass import make as glass_mod
from ..io import params as params_mod, tipsy
from ..codes import builtin
from ..engine import runner
from ..io import scene as scenes
from ..engine import Engine
from ..errors import EngineFault, UserError
from ..io.atomic import write_text
from ..io.jsonsafe import plain
from . import stability_codes, suite_codes
from .suite_codes import NOT_APPLICABLE
from .report_html import format_cell
from .stability_report import ok_text, plain_table, write_reports
from ..problems import common
from ..problems.gresho import ic as gresho, presets as gresho_presets
from ..problems.noh import ic as noh, presets as noh_presets
from ..problems.kh import ic as kh, presets as kh_presets
from ..problems.sedov import ic as sedov
from ..problems.sod import ic as sod
from ..problems.square import ic as square

# Cheap glasses for the suite: the run kernel (cubic spline at the run's nSmooth), 100
# damped steps. Enough to remove the start's noise; the suite tests methods, not glasses.
GLASS_OPTIONS = {1: None, 2: {"steps": 100, "kernel": 0, "n_smooth": 20.0},
                 3: {"steps": 100, "kernel": 0, "n_smooth": 32.0}}
EXPECTED = ("fails", "passes")


@dataclass
class Variant:
    """One method (or scene) variant of a case and the verdict its detector must give."""

    name: str
    expected: str                      # "fails" | "passes"
    changes: dict = field(default_factory=dict)   # parameter changes (pkdgrav3 / sphtest names)
    scene: str = "main"                # which of the case's scenes it runs on
    note: str = ""


@dataclass
class Case:
    """A scene, its variants, the detector and how to run one variant."""

    name: str
    title: str
    detector: str
    threshold: float
    variants: tuple
    run: Callable                      # (case, variant, context) -> Outcome
    slow: bool = False                 # more than a few seconds: not in the default test run
    thesis: str = ""                   # where the thesis shows it

    @property
    def description(self) -> str:
        return self.title


@dataclass
class Outcome:
    """What a variant's run gave: the detector's value and verdict, and side measurements."""

    observed: str                      # "fails" | "passes" | "error"
    value: float | None
    also: dict = field(default_factory=dict)     # other measured numbers, shown beside the value
    details: dict = field(default_factory=dict)
    figures: list = field(default_factory=list)


@dataclass
class Context:
    """Where a suite run writes, which glass cache it uses, how loud it is."""

    out_dir: Path
    cache: object = None
    threads: int = 0
    quiet: bool = False
    watch: object = None               # a sphtest.progress.Progress over the variants, if any
    code: object = None                # the suite's ChainOptions when the variants run on another code
    case: Case | None = None           # the case being run (whose variants another code's plans compare)
    code_record: dict | None = None    # the last variant's run record on another code
    _applicable: dict = field(default_factory=dict)
    _ics: dict = field(default_factory=dict)
    # {case: [(variant, Score, observed, detector text)]}: the scored variants a pair figure draws.
    scored: dict = field(default_factory=dict)

    def say(self, line: str) -> None:
        if self.watch is not None:
            self.watch.write(line)
        elif not self.quiet:
            print(line, file=sys.stderr, flush=True)

    def folder(self, case: Case, variant: Variant) -> Path:
        path = self.out_dir / case.name / variant.name
        path.mkdir(parents=True, exist_ok=True)
        return path

    def ic(self, key: str, build: Callable):
        """Build an IC once per suite run (variants of a case share their scene)."""
        if key not in self._ics:
            start = time.perf_counter()
            built = build()
            self._ics[key] = (built, time.perf_counter() - start)
        return self._ics[key]


# ----------------------------------------------------------------------------- running

@dataclass
class Run:
    """A variant's run on the engine: final engine state, step records, the guard's fault."""

    engine: Engine | None
    settings: runner.RunSettings | None
    scene: dict
    records: list
    e0: float
    fault: str | None = None
    escaped: int = 0
    escaped_step: int | None = None
    steps_done: int = 0
    snapshot: object = None            # another code's last snapshot (no engine then)


def write_variant(ic: common.IC, folder: Path, variant: Variant, extra_lines: str = "") -> Path:
    """The IC triple (``ic.*``) and the variant's parameter file ``<variant>.par`` in ``folder``.

    ``extra_lines`` are appended verbatim (a contradiction ``params.write`` itself refuses).
    """
    files = common.write_ic(folder / "ic", ic)
    values = dict(ic.parameters)
    values.update(variant.changes)
    values["achInFile"] = files.tipsy.name
    values["achOutName"] = variant.name
    par = folder / f"{variant.name}.par"
    text = params_mod.dumps(values, "2023", f"stability case variant {variant.name}: {variant.note}".strip())
    write_text(par, text + extra_lines)
    return par


def load_settings(par: Path, threads: int) -> runner.RunSettings:
    """The parameter file as ``sphtest run`` reads it (input file resolved beside it)."""
    return builtin.settings(par, {"achInFile": str(par.parent / "ic.tipsy"), "achOutName": str(par.with_suffix(""))},
                            threads=threads)


def run_variant(ic: common.IC, folder: Path, variant: Variant, ctx: Context, *, stop_on_escape: bool = True,
                n_steps: int | None = None, observe: Callable | None = None) -> Run:
    """Write, load and run a variant step by step; stop at the first runaway (guard fault or escape).

    ``observe(step, engine)``, if given, is called after every completed base step.

    Escapes are counted with :func:`detectors.escaped_particles` between base steps;
    a run that has lost particles across the box is not continued (its next steps
    only cost time).
    """
    if ctx.code is not None:
        return run_on_code(ic, folder, variant, ctx)
    settings = load_settings(write_variant(ic, folder, variant), ctx.threads)
    snap, pos, vel, mass, u = runner.load_initial_conditions(settings.infile, settings)
    scene = scenes.load_scene(folder / "ic.json")
    eng = Engine(pos, vel, mass, u, settings.engine, time=snap.time)
    eng.compute_density()
    run = Run(eng, settings, scene, [], eng.kinetic_energy() + eng.thermal_energy())
    box = settings.engine.box
    for step in range(1, (settings.n_steps if n_steps is None else n_steps) + 1):
        before = eng.get("pos")
        try:
            run.records.append(eng.step(settings.delta))
        except EngineFault as err:
            run.fault = str(err)
            run.escaped = max(run.escaped, 1)
            run.escaped_step = step
            break
        run.steps_done = step
        if observe is not None:
            observe(step, eng)
        esc = detectors.escaped_particles(before, eng.get("pos"), box)
        if not esc.passed:
            run.escaped, run.escaped_step = int(esc.value), step
            if stop_on_escape:
                break
    return run


def on_code(variant: Variant) -> Variant:
    """The variant as another code runs it: a snapshot every base step, for the escape detector."""
    return Variant(variant.name, variant.expected, {**variant.changes, "iOutInterval": 1}, variant.scene,
                   variant.note)


def run_on_code(ic: common.IC, folder: Path, variant: Variant, ctx: Context) -> Run:
    """The variant on ``ctx.code`` (``sphtest run --code``): escapes counted between its snapshots.

    Raises VariantNotApplicable when the code has no equivalent of a setting telling the
    variant from the case's others (or cannot run the scene), RunStopped on a hang or crash.
    """
    sc = stability_codes
    case = ctx.case
    key = (case.name, variant.scene)
    if key not in ctx._applicable:
        same = [v for v in case.variants if v.scene == variant.scene]
        pars = {v.name: write_variant(ic, ctx.folder(case, v), on_code(v)) for v in same}
        ctx._applicable[key] = sc.applicability(case, pars, ctx.code)
    reason = ctx._applicable[key].get(variant.name)
    if reason:
        raise sc.VariantNotApplicable(reason)
    par = write_variant(ic, folder, on_code(variant))
    settings = load_settings(par, ctx.threads)
    scene = scenes.load_scene(folder / "ic.json")
    _, snaps = sc.run_on_code(par, scene, ctx, case.name)
    run = Run(None, settings, scene, [], math.nan)
    dim = int(scene["dim"])
    before = ic.snapshot.gas_pos()[:, :dim]
    for step, snap in snaps:
        after = snap.gas_pos()[:, :dim]
        esc = detectors.escaped_particles(before, after, settings.engine.box)
        if not esc.passed:
            run.escaped, run.escaped_step = int(esc.value), step
            break
        before, run.snapshot, run.steps_done = after, snap, step
    return run


def final_snapshot(run: Run, folder: Path, variant: Variant) -> tuple:
    """Write the last state as ``<variant>.<step>`` and return (snapshot, scene with elapsed)."""
    snap = runner.snapshot_of(run.engine, run.settings) if run.engine is not None else run.snapshot
    path = folder / f"{variant.name}.{run.steps_done:05d}"
    tipsy.write(path, snap)
    return snap, scenes.scene_for_snapshot(snap, run.scene, path)


def scored(run: Run, folder: Path, variant: Variant, figure: bool = True):
    """The final snapshot's score (``score.score_snapshot``) and, if asked, its figure."""
    snap, scene = final_snapshot(run, folder, variant)
    result = score.score_snapshot(snap, scene)
    figures = []
    if figure and result.profile:
        from ..scoring import plots
        path = folder / f"{variant.name}.png"
        plots.snapshot_figure(result, path, {"variant": variant.name, "t": scene["elapsed"]})
        figures.append(path)
    return result, figures


def energy_drift(run: Run) -> float | None:
    """max |E - E0| / E0 over the completed base steps (None before any)."""
    if not run.records:
        return None
    return detectors.energy_drift([run.e0] + [r.total for r in run.records]).value


def runaway_outcome(run: Run, extra: dict | None = None) -> Outcome:
    """The escape detector's outcome: fails when the guard fired or any particle jumped."""
    also = {"energy_drift": energy_drift(run), "steps": run.steps_done}
    also.update(extra or {})
    details = {"fault": run.fault, "escaped_step": run.escaped_step}
    return Outcome("fails" if run.escaped else "passes", float(run.escaped), also, details)


# ------------------------------------------------------------------------------- cases

def _sedov_ic(ctx: Context, resolution: int = 16, dDelta: float = 0.1, n_steps: int = 3):
    return ctx.ic(f"sedov-{resolution}-{dDelta}-{n_steps}", lambda: sedov.make_sedov(
        3, resolution, inject="particle", cache=ctx.cache, glass_options=GLASS_OPTIONS[3],
        n_steps=n_steps, dDelta=dDelta, out_interval=0))


def run_sedov_accel(case: Case, variant: Variant, ctx: Context) -> Outcome:
    """Single-particle Sedov blast, a few base steps; the runaway detector, sphericity beside it."""
    ic, ic_seconds = _sedov_ic(ctx)
    folder = ctx.folder(case, variant)
    run = run_variant(ic, folder, variant, ctx)
    extra = {"ic_seconds": ic_seconds}
    figures = []
    if run.steps_done:
        result, figures = scored(run, folder, variant)
        extra["sphericity"] = result.metrics.get("sphericity")
    out = runaway_outcome(run, extra)
    out.figures = figures
    return out


def run_contradiction(case: Case, variant: Variant, ctx: Context) -> Outcome:
    """The parameter file is refused by ``params.load`` (naming both), or it runs a base step."""
    ic, ic_seconds = ctx.ic("sod-1d-400", lambda: sod.make_sod(1, 400))
    folder = ctx.folder(case, variant)
    clean = Variant(variant.name, variant.expected, {}, note=variant.note)
    # params.write refuses the contradiction itself, so the two lines are appended as a user would.
    lines = "".join(f"{k} = {bool(v)}\n" for k, v in variant.changes.items())
    par = write_variant(ic, folder, clean, extra_lines="\n# the variant's prediction switches\n" + lines)
    names = [k for k, v in variant.changes.items() if v]
    try:
        settings = load_settings(par, ctx.threads)
    except UserError as err:
        message = str(err)
        both = all(name in message for name in names) and len(names) == 2
        return Outcome("fails" if both else "error", 1.0 if both else None,
                       {"steps": 0, "ic_seconds": ic_seconds}, {"message": message, "names_both": both})
    snap, pos, vel, mass, u = runner.load_initial_conditions(settings.infile, settings)
    eng = Engine(pos, vel, mass, u, settings.engine)
    eng.compute_density()
    eng.step(settings.delta)
    return Outcome("passes", 0.0, {"steps": 1, "ic_seconds": ic_seconds}, {"message": None})


def _sod_3d_ic(ctx: Context, geometry: str, resolution: int, n_steps: int):
    return ctx.ic(f"sod-3d-{geometry}-{resolution}-{n_steps}", lambda: sod.make_sod(
        3, resolution, geometry, cache=ctx.cache, glass_options=GLASS_OPTIONS[3], n_steps=n_steps,
        out_interval=0, preset=f"{geometry}-{resolution}"))


# The cube and the tube run to t = 0.8 (80 steps of the thesis's 0.01): the thesis plotted step 80.
SOD_CUBE_STEPS = 80


def run_sod_cube(case: Case, variant: Variant, ctx: Context) -> Outcome:
    """Shock width in h_R and whether the post-shock plateau formed (detectors.shock_width)."""
    geometry, resolution = {"cube": ("cube", 16), "tube": ("tube", 64)}[variant.scene]
    ic, ic_seconds = _sod_3d_ic(ctx, geometry, resolution, SOD_CUBE_STEPS)
    folder = ctx.folder(case, variant)
    run = run_variant(ic, folder, variant, ctx)
    result, figures = scored(run, folder, variant)
    d = result.details
    x, rho = result.profile["x"], result.profile["run"]["rho"]
    # From the exact contact on: the plateau behind the shock must fit between the two.
    ahead = x > d["exact_positions"]["contact"]
    width = detectors.shock_width(x[ahead], rho[ahead], d["h_right"], rho_pre=run.scene["right"]["rho"],
                                  rho_post=d["rho_star_right"], threshold=case.threshold)
    also = {"plateau_reached": width.details["plateau_reached"], "h_right": d["h_right"],
            "L1_rho": result.metrics["L1_rho"], "n_particles": ic.scene["n_particles"],
            "sparse_particles_along_x": resolution // 2,   # cube: the x >= 0 half of N^3; tube: N/2
            "ic_seconds": ic_seconds}
    value = width.value if math.isfinite(width.value) else None
    return Outcome("passes" if width.passed else "fails", value, also, {"shock_width": width.details}, figures)


# 1D Sod at resolution 400 to t = 0.5 (50 steps of the thesis's 0.01): a formed star region.
SOD_1D = (400, 50)


def _sod_1d(ctx: Context, case: Case, variant: Variant, metric: str) -> Outcome:
    resolution, n_steps = SOD_1D
    ic, ic_seconds = ctx.ic(f"sod-1d-{resolution}-{n_steps}",
                            lambda: sod.make_sod(1, resolution, n_steps=n_steps, out_interval=0))
    folder = ctx.folder(case, variant)
    run = run_variant(ic, folder, variant, ctx)
    if run.escaped:
        return runaway_outcome(run)
    result, figures = scored(run, folder, variant)
    value = result.metrics.get(metric)
    observed = "error" if value is None else ("fails" if abs(value) > case.threshold else "passes")
    others = ("v_noise", "P_blip", "L1_rho", "L1_P", "shock_width")
    also = {k: result.metrics.get(k) for k in others if k != metric}
    also.update(energy_drift=energy_drift(run), ic_seconds=ic_seconds)
    return Outcome(observed, value, also, {}, figures)


def run_sod_noise(case: Case, variant: Variant, ctx: Context) -> Outcome:
    """Post-shock velocity scatter over c_L (score's v_noise)."""
    return _sod_1d(ctx, case, variant, "v_noise")


def run_contact_blip(case: Case, variant: Variant, ctx: Context) -> Outcome:
    """max |P - P*| / P* within 3 h_L of the contact (score's P_blip)."""
    return _sod_1d(ctx, case, variant, "P_blip")


def run_max_rung(case: Case, variant: Variant, ctx: Context) -> Outcome:
    """A base step 10x the thesis's on the 1D Sod tube; the runaway detector."""
    resolution, n_steps, delta = 400, 5, 0.1
    ic, ic_seconds = ctx.ic(f"sod-1d-{resolution}-{n_steps}-{delta}", lambda: sod.make_sod(
        1, resolution, n_steps=n_steps, dDelta=delta, out_interval=0))
    folder = ctx.folder(case, variant)
    run = run_variant(ic, folder, variant, ctx)
    extra = {"ic_seconds": ic_seconds, "substeps": sum(r.substeps for r in run.records) if run.engine else None}
    figures = []
    if not run.escaped:
        result, figures = scored(run, folder, variant)
        extra["L1_rho"] = result.metrics.get("L1_rho")
    out = runaway_outcome(run, extra)
    out.figures = figures
    return out


# The square test at 64 gas particles along the box (7168 particles) to t = 1: at 32 the
# square's side is 13 h and the corners round with either variant (conductivity keeps the edges).
SQUARE_RESOLUTION = 64


def run_square(case: Case, variant: Variant, ctx: Context) -> Outcome:
    """The square test's edge bulge (score's edge_err), its corners and contact pressure beside it."""
    from ..problems.square.figures import pair_rows
    ic, ic_seconds = ctx.ic(f"square-{SQUARE_RESOLUTION}", lambda: square.make_square(
        2, SQUARE_RESOLUTION, cache=ctx.cache, glass_options=GLASS_OPTIONS[2], preset="stability"))
    return _scored_outcome(case, variant, ctx, ic, ic_seconds,
                           ("corner_rounding", "boundary_dev", "pressure_blip", "v_rms"),
                           pair_rows(), f"{case.title}: {SQUARE_RESOLUTION} particles along the box, t = 1")


# Pairing: a 12^3 glass relaxed at nSmooth 150 with each kernel (damped, 100 steps).
PAIRING = {"shape": (12, 12, 12), "n_smooth": 150.0, "steps": 100}


def run_pairing(case: Case, variant: Variant, ctx: Context) -> Outcome:
    """Relax a glass with the variant's kernel and nSmooth; fraction of particles in close pairs."""
    folder = ctx.folder(case, variant)
    kernel = int(variant.changes["iKernelType"])
    n_smooth = float(variant.changes.get("nSmooth", PAIRING["n_smooth"]))
    shape = PAIRING["shape"]
    g = glass_mod.make_glass(shape, (1.0,) * 3, 3, kernel=kernel, n_smooth=n_smooth, steps=PAIRING["steps"],
                             threads=ctx.threads)
    det = detectors.pairing(g.pos, g.box, 3, threshold=case.threshold)
    # The glass as a file, so the pairs can be looked at (sphtest relax's format).
    from ..io.units import Units
    glass_mod.write_glass(folder / "glass.tipsy", g, glass_mod.THESIS_TEMPERATURE, Units(*glass_mod.THESIS_UNITS),
                          g.recipe["gamma"])
    also = {"median_nn_over_spacing": det.details["median_nn_over_spacing"],
            "density_noise": g.quality.get("density_noise"), "n_smooth": n_smooth, "kernel": kernel}
    return Outcome("passes" if det.passed else "fails", det.value, also, {"recipe": g.recipe})


def _side_noise(ic: common.IC) -> float:
    """The larger sigma/mean of the IC's SPH density over the two sides, one support radius
    (fBall = 2 hsmooth) away from the interfaces at x = 0 and x = +-L/2 (where rho is smoothed across)."""
    x = ic.snapshot.gas_pos()[:, 0]
    rho = np.asarray(ic.snapshot.gas["rho"], dtype=float)
    fball = 2.0 * np.asarray(ic.snapshot.gas["hsmooth"], dtype=float)
    half = 0.5 * float(ic.scene["box"][0])
    noise = []
    for side in (x < 0, x >= 0):
        reach = float(fball[side].max())
        inner = side & (np.abs(x) > reach) & (np.abs(x) < half - reach)
        noise.append(float(np.std(rho[inner]) / np.mean(rho[inner])))
    return max(noise)


def run_random_ic(case: Case, variant: Variant, ctx: Context) -> Outcome:
    """2D Sod strip from unrelaxed random positions or from glasses: IC noise and Sod error."""
    options = {"random": {"start": "random", "steps": 0, "kernel": 0, "n_smooth": 20.0},
               "glass": GLASS_OPTIONS[2]}[variant.scene]
    resolution, n_steps = 64, 50
    ic, ic_seconds = ctx.ic(f"sod-2d-{variant.scene}", lambda: sod.make_sod(
        2, resolution, cache=ctx.cache, glass_options=options, n_steps=n_steps, out_interval=0,
        preset=f"ci-2d-{variant.scene}"))
    noise = _side_noise(ic)
    folder = ctx.folder(case, variant)
    run = run_variant(ic, folder, variant, ctx)
    also = {"ic_seconds": ic_seconds}
    figures = []
    if run.escaped:
        also["fault"] = run.fault
    else:
        result, figures = scored(run, folder, variant)
        _, bounds = bounds_for({}, "sod-2d", resolution=result.details.get("resolution"))
        also.update(L1_rho=result.metrics["L1_rho"], L1_rho_bound=bounds["L1_rho"],
                    L1_P=result.metrics["L1_P"], v_noise=result.metrics["v_noise"])
    return Outcome("fails" if noise > case.threshold else "passes", noise, also, {}, figures)


# The failures of the problems beyond the thesis: one scene each, run as its problem's
# preset runs it, scored by its own metrics; the pair figure shows the variants side by side.

def _scored_outcome(case: Case, variant: Variant, ctx: Context, ic, ic_seconds: float, others: tuple,
                    rows=None, title: str = "", history: Callable | None = None) -> Outcome:
    """Run, score the final state, judge ``case.detector`` (a metric) against the threshold;
    after the case's last variant, draw its variants side by side (``rows``: the problem's panels).

    ``history(step, engine)``, if given, is taken after every base step; the list of what
    it returned (None dropped) goes into the final score's ``profile["history"]``.
    """
    folder = ctx.folder(case, variant)
    taken: list = []
    observe = None if history is None else (lambda step, eng: taken.append(history(step, eng)))
    run = run_variant(ic, folder, variant, ctx, observe=observe)
    if run.escaped:
        return runaway_outcome(run)
    result, figures = scored(run, folder, variant)
    if history is not None:
        result.profile["history"] = [h for h in taken if h is not None]
    value = result.metrics.get(case.detector)
    observed = "error" if value is None else ("fails" if abs(value) > case.threshold else "passes")
    also = {k: result.metrics.get(k) for k in others}
    also.update(energy_drift=energy_drift(run), ic_seconds=ic_seconds)
    entries = ctx.scored.setdefault(case.name, [])
    entries.append((variant.name, result, observed, f"{case.detector} = {format_cell(value)} "
                                                    f"(threshold {format_cell(case.threshold)})"))
    if rows and variant is case.variants[-1] and len(entries) > 1:
        from .plots_stability import pair_figure
        path = ctx.out_dir / case.name / f"{case.name}.png"
        pair_figure(entries, rows, path, title)
        figures.append(path)
    return Outcome(observed, value, also, {}, figures)


# The Gresho vortex at 64^2 on the problem's CI glass, to t = 1 (its own run, Balsara's switch on).
GRESHO_RESOLUTION = 64


def run_gresho_viscosity(case: Case, variant: Variant, ctx: Context) -> Outcome:
    """The vortex's kinetic energy loss at t = 1 (score's kinetic_energy_loss), L1(v_phi) beside it."""
    from ..problems.gresho.figures import pair_rows
    ic, ic_seconds = ctx.ic(f"gresho-{GRESHO_RESOLUTION}", lambda: gresho.make_gresho(
        2, GRESHO_RESOLUTION, cache=ctx.cache, glass_options=gresho_presets.CI_GLASS, out_interval=0,
        preset=f"ci-r{GRESHO_RESOLUTION}"))
    return _scored_outcome(case, variant, ctx, ic, ic_seconds, ("L1_vphi_binned", "L1_vphi", "vr_rms"),
                           pair_rows(), f"{case.title}: {GRESHO_RESOLUTION}^2 particles, t = 1")


# The 2D Noh implosion at its CI size, 64^2 in [-1, 1)^2, to t = 0.6.
NOH_RESOLUTION = 64


def run_noh_wall_heating(case: Case, variant: Variant, ctx: Context) -> Outcome:
    """The entropy excess at the centre over the plateau's (score's centre_entropy_excess), the dip beside it."""
    from ..problems.noh.figures import pair_rows
    ic, ic_seconds = ctx.ic(f"noh-2d-{NOH_RESOLUTION}", lambda: noh.make_noh(
        2, NOH_RESOLUTION, cache=ctx.cache, glass_options=noh_presets.PRESETS["ci"].glass, out_interval=0,
        preset="ci"))
    return _scored_outcome(case, variant, ctx, ic, ic_seconds,
                           ("centre_rho_dip", "plateau_rho_err", "shock_radius_err", "L1_rho_radial"),
                           pair_rows(), f"{case.title}: 2D, {NOH_RESOLUTION}^2 particles, t = 0.6")


# McNally's KH band at its CI size, 96^2, to t = 1: the end of the linear phase.
KH_RESOLUTION, KH_STEPS = 96, 100


def run_kh_viscosity(case: Case, variant: Variant, ctx: Context) -> Outcome:
    """The seeded mode against linear theory at t = 1 (score's amplitude_log_err), M(t) every 0.1."""
    from ..problems.kh import exact as kh_exact
    from ..problems.kh.figures import pair_rows

    def amplitude(step, eng):
        if step % 10:
            return None
        st = eng.state()
        return st["time"], kh_exact.mode_amplitude(st["pos"], st["vel"][:, 1], st["mass"] / st["rho"])
    ic, ic_seconds = ctx.ic(f"kh-{KH_RESOLUTION}-{KH_STEPS}", lambda: kh.make_kh(
        2, KH_RESOLUTION, cache=ctx.cache, glass_options=kh_presets.GLASS, n_steps=KH_STEPS, out_interval=0,
        preset="ci"))
    return _scored_outcome(case, variant, ctx, ic, ic_seconds, ("mode_amplitude", "mode_amplitude_linear",
                                                                 "mixing_gain"),
                           pair_rows(), f"{case.title}: {KH_RESOLUTION}^2 particles, t = 1", history=amplitude)


# pkdgrav3's own time steps (rung step up to twice the criterion, own-sound-speed Courant signal).
_PKDGRAV_STEPS = {"bSphPkdgravSteps": True}

CASES = (
    Case("sedov-accel", "Sedov single-particle blast without the acceleration time-step criterion",
         "escaped_particles", 0.0, (
             Variant("pkdgrav3-courant-only", "fails", {**_PKDGRAV_STEPS, "bSphAccelStep": False,
                                                         "bSphRungLimiter": False},
                     note="pkdgrav3's Courant criterion alone (own sound speed), as before its fix: no eta/a"),
             Variant("pkdgrav3+accel", "passes", {**_PKDGRAV_STEPS, "bSphAccelStep": True,
                                                   "bSphRungLimiter": False},
                     note="with the acceleration criterion dEta sqrt((fBall/2)/|a|), the fix"),
             Variant("pkdgrav3+limiter", "passes", {**_PKDGRAV_STEPS, "bSphAccelStep": False,
                                                     "bSphRungLimiter": True},
                     note="Courant with the neighbour rung limiter (Saitoh & Makino 2009), no eta/a"),
             Variant("sphtest-courant-only", "passes", {"bSphPkdgravSteps": False, "bSphAccelStep": False,
                                                        "bSphRungLimiter": False},
                     note="sphtest's Courant signal (the pair's larger sound speed) alone, no eta/a"),
         ), run_sedov_accel, slow=False, thesis="§4.2.3, fig. 4.2"),
    Case("contradiction", "bGasOnTheFlyPrediction together with bGasConsistentPrediction", "parameter_check",
         0.0, (
             Variant("both", "fails", {"bGasOnTheFlyPrediction": True, "bGasConsistentPrediction": True},
                     note="the thesis's first Sod parameter file"),
             Variant("consistent", "passes", {"bGasOnTheFlyPrediction": False, "bGasConsistentPrediction": True},
                     note="bGasOnTheFlyPrediction off"),
         ), run_contradiction, thesis="§4.2.2, fig. 4.1"),
    Case("sod-cube", "Sod in the cubic box against the long tube (same particle count)", "shock_width", 6.0, (
        Variant("cube-16", "fails", scene="cube", note="halves of 32^3 and 16^3 glasses, 18432 particles"),
        Variant("tube-64", "passes", scene="tube", note="64x16x16 + 32x8x8 glasses, 18432 particles, 4x along x"),
    ), run_sod_cube, slow=True, thesis="§4.3, fig. 4.4"),
    Case("sod-no-viscosity", "Sod without artificial viscosity", "v_noise", 0.03, (
        Variant("alpha-beta-0", "fails", {"dConstAlpha": 0.0, "dConstBeta": 0.0}),
        Variant("viscosity", "passes", note="the thesis's dConstAlpha 1.5, dConstBeta 3"),
    ), run_sod_noise),
    Case("pairing", "Pairing instability of the cubic spline at a large nSmooth", "pairing", 0.02, (
        Variant("cubic-spline", "fails", {"iKernelType": 0, "nSmooth": PAIRING["n_smooth"]}),
        Variant("wendland-c2", "passes", {"iKernelType": 1, "nSmooth": PAIRING["n_smooth"]},
                note="Dehnen & Aly 2012: Wendland kernels do not pair"),
    ), run_pairing, slow=True, thesis="§2.2.4"),
    Case("random-ic", "Unrelaxed random IC against a glass (2D Sod strip)", "density_noise", 0.05, (
        Variant("random", "fails", scene="random", note="random positions, no relaxation"),
        Variant("glass", "passes", scene="glass", note="100 damped relaxation steps"),
    ), run_random_ic, slow=True, thesis="§3.3"),
    Case("max-rung", "A base step too large with the rungs capped", "escaped_particles", 0.0, (
        Variant("iMaxRung-1", "fails", {"iMaxRung": 1}, note="every particle on the base step 0.1"),
        Variant("rungs-free", "passes", note="the same base step split by the Courant criterion"),
    ), run_max_rung),
    Case("contact-blip", "Pressure blip at the Sod contact, with and without artificial conductivity", "P_blip",
         0.03, (
             Variant("no-conductivity", "fails", {"dSphConductivity": 0.0}),
             Variant("conductivity", "passes", {"dSphConductivity": 1.0}),
         ), run_contact_blip, thesis="§4.3, fig. 4.6"),
    # Threshold: the equal-area circle's edges lie 0.128 a out; measured at t = 1, N = 64: on this
    # case's glass (100 relaxation steps) no conductivity 0.092, conductivity -0.0055; on the
    # ladder's glass 0.124 and 0.022 (N = 32: 0.191, 0.052). 0.05 leaves about 2x either side.
    Case("square", "Surface tension at the square test's contact (Saitoh & Makino 2013)", "edge_err", 0.05, (
        Variant("density-entropy", "fails", {"dSphConductivity": 0.0},
                note="sphtest's formulation: rho smoothed, entropy not: a pressure blip rounds the square"),
        Variant("conductivity", "passes", {"dSphConductivity": 1.0},
                note="Price 2008 conductivity smooths u across the contact; the engine has no pressure-energy SPH"),
    ), run_square, slow=True),
    # Thresholds: the geometric mean of the two variants' measured values at the case's size
    # (benchmarks/results/problem_ladders.md): Gresho 64^2 kinetic energy loss 0.59 and 0.225
    # (32^2: 0.80, 0.36; 128^2: 0.40, 0.14); Noh 64^2 centre entropy excess 3.14 and 1.20
    # (128^2: 3.37, 1.03; 256^2: 3.48, 0.83).
    Case("gresho-viscosity", "Constant viscosity in the Gresho-Chan vortex against Balsara's switch",
         "kinetic_energy_loss", 0.36, (
             Variant("alpha-1-constant", "fails", {"bSphBalsara": False},
                     note="dConstAlpha 1, dConstBeta 2 everywhere: the viscosity acts on the shear"),
             Variant("balsara", "passes", {"bSphBalsara": True},
                     note="Balsara (1995): the viscosity scaled by |div v| / (|div v| + |curl v|)"),
         ), run_gresho_viscosity),
    Case("noh-wall-heating", "Wall heating at the centre of the Noh implosion, with and without conductivity",
         "centre_entropy_excess", 2.0, (
             Variant("no-conductivity", "fails", {"dSphConductivity": 0.0}),
             Variant("conductivity", "passes", {"dSphConductivity": 1.0},
                     note="Price (2008) artificial conductivity: the start-up heat spreads out of the centre"),
         ), run_noh_wall_heating),
    # KH 96^2 at t = 1, |ln(M / M_linear)|: 2.41 without the switch, 0.95 with it, 0.87 with
    # the switch and conductivity (at 128^2 with the ladder's 2 steps: 0.62 and 0.81, the
    # conductivity no help on the smooth band). Threshold 1.7, the middle of the two in ln M.
    Case("kh-viscosity", "Constant viscosity on the Kelvin-Helmholtz shear against Balsara's switch",
         "amplitude_log_err", 1.7, (
             Variant("alpha-1-constant", "fails", {"bSphBalsara": False},
                     note="dConstAlpha 1 everywhere: the viscosity damps the shear and the mode decays"),
             Variant("balsara", "passes", {"bSphBalsara": True},
                     note="Balsara's switch: the mode grows, at 0.6 of linear theory's rate at 96^2"),
             Variant("balsara+conductivity", "passes", {"bSphBalsara": True, "dSphConductivity": 1.0},
                     note="Price (2008) conductivity on top: on the smooth band (no contact jump to "
                          "smooth) it changes the growth little"),
         ), run_kh_viscosity),
)
CASE_NAMES = tuple(c.name for c in CASES)


def get_case(name: str) -> Case:
    """A case by name; a one-line error lists the names."""
    for case in CASES:
        if case.name == name:
            return case
    raise UserError(f"--case: {name!r} is not a stability case; expected one of {', '.join(CASE_NAMES)}")


# ----------------------------------------------------------------------------- judging

def _on_code(case: Case, variant: Variant, ctx: Context) -> tuple[Outcome, dict]:
    """The variant on another code: its outcome, or ``not applicable`` / ``hang`` / ``crash`` with the reason."""
    sc = stability_codes
    extra = {}
    try:
        if case.name in sc.NOT_RUNS:
            raise sc.VariantNotApplicable(sc.NOT_RUNS[case.name])
        out = case.run(case, variant, ctx)
    except sc.VariantNotApplicable as why:
        out, extra = Outcome(NOT_APPLICABLE, None), {"reason": str(why)}
    except sc.RunStopped as stop:
        out, extra = Outcome(stop.status, None), {"reason": stop.reason, "last_lines": stop.last_lines}
    extra["code"] = suite_codes.code_columns(ctx.code_record, ctx.code.code, external=True)
    ctx.code_record = None
    return out, extra


def judge_on_code(records: list[dict]) -> None:
    """A case's verdict on another code needs a variant of each expectation to have run: where one
    did not, the variants that ran are not judged (``ok`` None), with the reason."""
    ran = {r["expected"] for r in records if r["observed"] in EXPECTED}
    missing = [e for e in EXPECTED if e not in ran]
    if not missing:
        return
    for r in records:
        if r["observed"] in EXPECTED:
            r["ok"] = None
            r["reason"] = f"not judged: no variant expected to {'fail' if missing[0] == 'fails' else 'pass'} ran"


def record_line(r: dict) -> str:
    """One variant's line for the terminal."""
    return (f"{r['case']:18s} {r['variant']:18s} expected {r['expected']:6s} observed {r['observed']:6s} "
            f"{r['detector']} = {format_cell(r['value'])} (threshold {format_cell(r['threshold'])})  "
            f"{ok_text(r)}  {r['seconds']:.1f} s" + (f"  {r['reason']}" if r.get("reason") else ""))


def run_case(case: Case, ctx: Context, variants=None) -> list[dict]:
    """Run every variant of ``case`` (or those named in ``variants``); one record each."""
    records = []
    ctx.case = case
    for variant in case.variants:
        if variants is not None and variant.name not in variants:
            continue
        start = time.perf_counter()
        key = f"{case.name}/{variant.name}"
        if ctx.watch is not None:
            ctx.watch.running(key, lambda: f"{time.perf_counter() - start:.0f} s")
        extra = {}
        try:
            if ctx.code is not None:
                out, extra = _on_code(case, variant, ctx)
            else:
                out = case.run(case, variant, ctx)
        except UserError as err:
            out = Outcome("error", None, {}, {"error": str(err)})
            extra = {**extra, "reason": str(err)} if ctx.code is not None else extra
        finally:
            if ctx.watch is not None:
                ctx.watch.done(key)
        seconds = time.perf_counter() - start
        record = {"case": case.name, "variant": variant.name, "expected": variant.expected,
                  "observed": out.observed, "detector": case.detector, "value": out.value,
                  "threshold": case.threshold, "ok": out.observed == variant.expected, "seconds": seconds,
                  "changes": variant.changes, "note": variant.note, "also": out.also, "details": out.details,
                  "figures": [str(Path(p).relative_to(ctx.out_dir)) for p in out.figures], **extra}
        if out.observed == NOT_APPLICABLE:
            record["ok"] = None
        records.append(plain(record))
        if ctx.code is None:
            ctx.say(record_line(record))
        if ctx.watch is not None:
            ctx.watch.update(1)
    if ctx.code is not None:  # judged once the case's variants have run
        judge_on_code(records)
        for record in records:
            ctx.say(record_line(record))
    return records


# ----------------------------------------------------------------------------- as a suite

def cases_from_tables(path, tables: list) -> list[Case]:
    """The cases a stability suite file names (``[[case]] name = "..."``), in its order."""
    cases = []
    for i, table in enumerate(tables):
        place = f"[[case]] #{i + 1}"
        unknown = sorted(set(table) - {"name"}) if isinstance(table, dict) else ["?"]
        if unknown:
            raise UserError(f"{path}: {place}: unknown key {unknown[0]!r}; expected only name = \"CASE\" (a "
                            "stability case's scenes, variants and detector are sphtest's own)")
        if table.get("name") not in CASE_NAMES:
            raise UserError(f"{path}: {place}.name: {table.get('name')!r} is not a stability case; expected one of "
                            f"{', '.join(CASE_NAMES)}")
        cases.append(get_case(table["name"]))
    return cases


def run_suite(suite, cases: list[Case], out_dir: Path, options, watch=None) -> dict:
    """Run ``cases`` of a stability suite into ``out_dir`` and write the reports; returns the suite's summary.

    The verdict is "pass" when every variant's detector gave its expected verdict.
    ``watch`` (a ``sphtest.progress.Progress``) counts the variants and shows the running one.
    """
    if options.engine or options.max_bounds:
        raise UserError(f"suite {suite.name}: --engine/--max: the stability suite runs each variant and judges "
                        "by its detectors; expected neither (--code NAME runs the variants on another code)")
    start = time.perf_counter()
    # One case at a time in this process: a ceiling of threads is the cores, the engines' own count (0).
    threads = 0 if options.threads_ceiling else options.threads
    if watch is not None:
        watch.start(sum(len(c.variants) for c in cases))
    ctx = Context(out_dir, cache=options.cache, threads=threads, quiet=options.quiet, watch=watch,
                  code=stability_codes.code_options(options) if suite_codes.is_external(options) else None)
    records = [rec for case in cases for rec in run_case(case, ctx)]
    write_reports(records, cases, out_dir)
    return {"suite": suite.name, "kind": "stability", "description": suite.description, "path": suite.path,
            "code": options.code, "verdict": "pass" if all(r["ok"] is not False for r in records) else "fail",
            "wall_seconds": time.perf_counter() - start, "cases": records, "table": plain_table(records)}
