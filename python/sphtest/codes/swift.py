"""SWIFT (swiftsim.com): a YAML parameter file from the .par's settings, an HDF5 IC, its snapshots and timesteps.

One SWIFT binary is built for one dimension, adiabatic index, hydro scheme and
kernel (configure options, printed by ``swift --help``); the driver reads them and
refuses a scene that binary cannot run, naming the option it would need. Given
several binaries (a folder, or several paths in ``SPHTEST_SWIFT``), it takes the
first that fits. See docs/codes/swift.md for the mapping table.
"""
from __future__ import annotations

import math
import re
from fractions import Fraction
from pathlib import Path

import numpy as np

from . import base
from ..io import hdf5, tipsy
from ..io.atomic import write_text
from ..io.units import Units

# sphtest's iKernelType -> SWIFT's --with-kernel.
KERNELS = {0: "cubic-spline", 1: "wendland-C2", 2: "wendland-C4", 3: "wendland-C6"}
# Schemes that evolve an entropy function rather than u (sphtest's bGasIsentropic).
ENTROPY_SCHEMES = ("gadget2", "pressure-entropy", "anarchy-pu")
# SWIFT's cell grid: at least 3 top-level cells per axis, each at least h_max * kernel_gamma * 1.1 wide.
MIN_TOP_CELLS = 3
SPACE_STRETCH = 1.1
_CONFIG = re.compile(r"Config\. options:\s*'([^']*)'")
_VERSION = re.compile(r"Version\s*:\s*(\S+)")
_REVISION = re.compile(r"Revision:\s*([^,\s]+)")
_CFLAGS = re.compile(r"CFLAGS\s*:\s*'([^']*)'")
# configure's defaults (SWIFT's configure.ac) for options not given.
DEFAULTS = {"dimension": 3, "adiabatic_index": "5/3", "hydro": "sphenix", "kernel": "cubic-spline"}


def parse_build(text: str) -> tuple[str | None, dict]:
    """(version, build options) from the greeting ``swift --help`` prints."""
    config = _CONFIG.search(text)
    if config is None:
        return None, {}
    options = dict(DEFAULTS)
    for token in config.group(1).split():
        key, _, value = token.lstrip("-").partition("=")
        if key == "with-hydro-dimension":
            options["dimension"] = int(value)
        elif key == "with-adiabatic-index":
            options["adiabatic_index"] = value
        elif key == "with-hydro":
            options["hydro"] = value
        elif key == "with-kernel":
            options["kernel"] = value
    options["gamma"] = float(Fraction(options["adiabatic_index"]))
    options["configure"] = config.group(1)
    cflags = _CFLAGS.search(text)
    if cflags:
        options["cflags"] = cflags.group(1)
    version = _VERSION.search(text)
    revision = _REVISION.search(text)
    label = version.group(1) if version else "unknown"
    if revision and revision.group(1) != "unknown":
        label += f" ({revision.group(1)})"
    return label, options


def resolution_eta(n_smooth: float, dim: int, kernel_gamma: float) -> float:
    """SWIFT's eta for sphtest's nSmooth: N = V_d (kernel_gamma eta)^d (48 in 3D: 1.2348 for the cubic spline)."""
    volume = {1: 2.0, 2: math.pi, 3: 4.0 * math.pi / 3.0}[dim]
    return (n_smooth / volume) ** (1.0 / dim) / kernel_gamma


def output_times(run: base.RunInput) -> list[float]:
    """The times of sphtest's output steps, as SWIFT's output list takes them.

    SWIFT wants two or more times, the first after time_begin and before time_end (a
    first one at time_end makes it refuse the run), so a lone output at the end gets
    step 1 before it (half a step when there is only one).
    """
    times = [run.time_of(s) for s in run.output_steps() if s > 0]
    if len(times) < 2:
        extra = run.time_of(1) if run.n_steps > 1 else run.t0 + 0.5 * run.delta
        times = [extra, *times] if times else [extra, run.t_end]
    return times


class Swift(base.Driver):
    name = "swift"
    title = "SWIFT"
    needs = ("a swift binary configured for the scene's dimension, adiabatic index and kernel "
             "(docs/codes/swift.md)")
    executables = ("swift",)
    slowdown = 6.0

    def describe(self, path: str, source: str) -> base.Binary:
        code, text = base.run_help([path, "--help"])
        version, build = parse_build(text)
        if not build:
            first = text.strip().splitlines()[-1] if text.strip() else f"exit code {code}"
            return base.Binary(self.name, path, source, problem=f"`{path} --help` printed no configuration "
                                                                f"(last line: {first[:120]})")
        return base.Binary(self.name, path, source, version=version, build=build)

    def preference(self, binary: base.Binary) -> int:
        """Of several binaries that fit, SWIFT's default scheme (SPHENIX) first."""
        return 0 if binary.build.get("hydro") == DEFAULTS["hydro"] else 1

    def none_fits(self, run: base.RunInput, binaries: list, reasons: list) -> str:
        wanted = Fraction(run.gamma).limit_denominator(100)
        kernel = KERNELS.get(int(run.values.get("iKernelType", 0)), "?")
        found = ", ".join(f"{b.build['dimension']}D {b.build['adiabatic_index']} {b.build['hydro']} {b.build['kernel']}"
                          for b in binaries)
        return (f"no swift binary is built for the scene: --with-hydro-dimension={run.dim} "
                f"--with-adiabatic-index={wanted} --with-kernel={kernel} (found: {found})")

    def cannot_run(self, run: base.RunInput, binary: base.Binary) -> str | None:
        b = binary.build
        name = Path(binary.path).name
        if b["dimension"] != run.dim:
            return (f"{name} is built for {b['dimension']}D (--with-hydro-dimension={b['dimension']}); "
                    f"the scene is {run.dim}D")
        if not math.isclose(b["gamma"], run.gamma, rel_tol=1e-6):
            wanted = Fraction(run.gamma).limit_denominator(100)
            return (f"{name} is built for gamma {b['adiabatic_index']} (--with-adiabatic-index); the scene needs "
                    f"{wanted}")
        kernel = KERNELS.get(int(run.values.get("iKernelType", 0)))
        if kernel != b["kernel"]:
            return (f"{name} is built with the {b['kernel']} kernel; iKernelType = "
                    f"{run.values.get('iKernelType')} needs --with-kernel={kernel}")
        if kernel not in hdf5.KERNEL_GAMMA or run.dim not in hdf5.KERNEL_GAMMA[kernel]:
            return f"SWIFT has no {kernel} kernel in {run.dim}D"
        if run.values.get("bDoGravity"):
            return "bDoGravity = 1: the driver runs SWIFT's hydrodynamics only"
        if run.n_steps == 0:
            return "nSteps = 0 (a density pass only): SWIFT runs from time_begin to a later time_end"
        return None

    # -- preparing the run folder

    def settings(self, run: base.RunInput, binary: base.Binary) -> tuple[list, dict, list]:
        """(mapping rows, YAML sections, extra command-line flags) for this run on this binary."""
        v = run.values
        rows = []

        def row(name, code=None, code_value=None, note=""):
            rows.append(base.Setting(name, v.get(name), code, code_value, note))

        sph = self._sph_section(run, binary.build, row)
        flags = _stepping_flags(v, row)
        dt_min, dt_max = _time_integration(run, row)
        units = Units.from_dict(run.scene["units"])
        cgs = hdf5.scene_cgs(units)
        row("dKpcUnit", "InternalUnitSystem", cgs, "the IC's Units group holds the same, so SWIFT's units are "
            "sphtest's code units")
        row("dMeanMolWeight", "InitialConditions (u)", v.get("dMeanMolWeight"),
            "u = k_B T / ((gamma - 1) mu m_H) written into the IC")
        return rows, _sections(run, cgs, sph, dt_min, dt_max), flags

    def _sph_section(self, run: base.RunInput, b: dict, row) -> dict:
        """The YAML SPH section, with a mapping row per sphtest setting it comes from (or cannot express)."""
        v, dim, scheme = run.values, run.dim, b["hydro"]
        kgamma = hdf5.kernel_gamma(b["kernel"], dim)
        sph = {}
        eta = resolution_eta(float(v["nSmooth"]), dim, kgamma)
        sph["resolution_eta"] = eta
        row("nSmooth", "SPH:resolution_eta", round(eta, 6), f"N = V_d (kernel_gamma eta)^d, kernel_gamma {kgamma}")
        row("iKernelType", "--with-kernel", b["kernel"], "fixed when SWIFT is configured")
        row("dConstGamma", "--with-adiabatic-index", b["adiabatic_index"], "fixed when SWIFT is configured")
        row("iSphDimension", "--with-hydro-dimension", b["dimension"], "fixed when SWIFT is configured")
        cfl = float(v["dEtaCourant"]) / 4.0
        sph["CFL_condition"] = cfl
        row("dEtaCourant", "SPH:CFL_condition", cfl,
            "sphtest dt = eta (fBall/2)/v_sig, SWIFT dt = 2 CFL kernel_gamma h / v_sig = 2 CFL fBall / v_sig")
        _scheme_switches(v, scheme, sph, row, conductivity_set="dSphConductivity" in run.explicit)
        tol = float(v.get("dSphDensityTol", 1e-4))
        sph["h_tolerance"] = tol / dim
        row("dSphDensityTol", "SPH:h_tolerance", tol / dim, "a tolerance on h: dN/N = d dh/h")
        h_max, why = self._h_max(run, kgamma)
        if h_max is not None:
            sph["h_max"] = h_max
            row("dBallSizeLimit", "SPH:h_max", round(h_max, 8), why)
        return sph

    @staticmethod
    def _h_max(run: base.RunInput, kgamma: float) -> tuple[float | None, str]:
        """SPH:h_max: dBallSizeLimit over kernel_gamma, and low enough for 3 top-level cells across a thin box."""
        limit = float(run.values.get("dBallSizeLimit", math.inf))
        h_max, why = None, ""
        if math.isfinite(limit) and limit > 0:
            h_max, why = limit / kgamma, "dBallSizeLimit / kernel_gamma"
        box = np.asarray(run.scene["box"], dtype=float)[:run.dim]
        if run.dim > 1:
            thin = float(box.min()) / (MIN_TOP_CELLS * SPACE_STRETCH * kgamma) * 0.999
            if h_max is None or thin < h_max:
                h_max, why = thin, (f"SWIFT needs {MIN_TOP_CELLS} top-level cells across the {box.min():g} "
                                    f"side: h_max * kernel_gamma * {SPACE_STRETCH} <= side / {MIN_TOP_CELLS}")
        return h_max, why

    def prepare(self, run: base.RunInput, binary: base.Binary, folder: Path) -> base.Plan:
        rows, sections, flags = self.settings(run, binary)
        kgamma = hdf5.kernel_gamma(binary.build["kernel"], run.dim)
        snap = tipsy.read(run.ic_path)
        ic = folder / f"{run.outname}_ic.hdf5"
        hdf5.write_ic(ic, snap, run.scene, flavour="swift", kernel_gamma_value=kgamma)
        outputs = folder / f"{run.outname}_outputs.txt"
        write_text(outputs, "# Time\n" + "".join(f"{t!r}\n" for t in output_times(run)))
        yml = folder / f"{run.outname}.yml"
        write_text(yml, yaml_text(sections, f"SWIFT parameters written by sphtest from {run.parfile.name}"))
        argv = [binary.path, "--hydro", f"--threads={max(1, run.threads)}", *flags, yml.name]
        return base.Plan(argv=argv, env={}, files=[ic, outputs, yml], settings=rows,
                         logs=[folder / f"{run.outname}_timesteps.txt"])

    # -- reading back

    def snapshots(self, run: base.RunInput, folder: Path) -> list[base.SnapshotRef]:
        """``<basename>_NNNN.hdf5`` matched to sphtest's steps by their header time."""
        h5py = hdf5.h5py_module()
        steps = sorted(set(run.output_steps()) | {1})
        found = []
        for path in sorted(folder.glob(f"{run.outname}_[0-9][0-9][0-9][0-9].hdf5")):
            with h5py.File(path, "r") as f:
                t = float(np.asarray(f["Header"].attrs["Time"]).ravel()[0])
            step = min(steps, key=lambda s: abs(run.time_of(s) - t))
            if abs(run.time_of(step) - t) <= 1e-6 * max(run.delta, abs(t)):
                found.append(base.SnapshotRef(step, t, path))
        return found

    def read_snapshot(self, path, scene: dict):
        return hdf5.read(path, scene)

    def cost(self, run: base.RunInput, folder: Path) -> base.Cost:
        return timesteps_cost(folder / f"{run.outname}_timesteps.txt")


def _scheme_switches(v: dict, scheme: str, sph: dict, row, conductivity_set: bool = False) -> None:
    """Viscosity, conductivity, Balsara switch and the evolved variable: what the SWIFT scheme fixes or sets.

    ``conductivity_set``: the file (or --set) gives dSphConductivity; left out, SPHENIX runs its own switch."""
    alpha = float(v["dConstAlpha"])
    sph["viscosity_alpha"] = alpha
    if scheme == "sphenix":
        row("dConstAlpha", "SPH:viscosity_alpha", alpha,
            "SPHENIX's switch then moves alpha within [viscosity_alpha_min, viscosity_alpha_max] (code defaults)")
    else:
        row("dConstAlpha", "SPH:viscosity_alpha", alpha)
    row("dConstBeta", None, note="SWIFT's signal-velocity viscosity fixes beta = 3 (v_sig = c_i + c_j - 3 mu_ij)")
    conductivity = float(v.get("dSphConductivity", 0.0))
    if scheme == "sphenix" and conductivity == 0 and conductivity_set:
        # SPHENIX's switch raises diffusion_alpha at a contact from any start: only a
        # ceiling of 0 keeps the run without conductivity.
        sph["diffusion_alpha"] = sph["diffusion_alpha_max"] = 0.0
        row("dSphConductivity", "SPH:diffusion_alpha_max", 0.0, "no conductivity: SPHENIX's switch held at 0")
    elif scheme == "sphenix":
        sph["diffusion_alpha"] = conductivity
        row("dSphConductivity", "SPH:diffusion_alpha", conductivity,
            "SPHENIX's switch then moves it within [diffusion_alpha_min, diffusion_alpha_max] (code defaults)")
    elif conductivity > 0:
        row("dSphConductivity", None, note=f"the {scheme} scheme has no artificial conductivity")
    if bool(v.get("bSphBalsara")) != (scheme == "gadget2"):
        have = {"gadget2": "always applies a Balsara switch", "sphenix": "has its own viscosity switch"}
        row("bSphBalsara", None, note=f"the {scheme} scheme {have.get(scheme, 'has no Balsara switch')}")
    if bool(v.get("bGasIsentropic", True)) != (scheme in ENTROPY_SCHEMES):
        evolves = "an entropy function" if scheme in ENTROPY_SCHEMES else "the internal energy u"
        row("bGasIsentropic", None, note=f"the {scheme} scheme evolves {evolves}")


def _stepping_flags(v: dict, row) -> list:
    """The time-step switches SWIFT has no equivalent of, and the limiter's command-line flags."""
    if v.get("bSphAccelStep", True):
        row("dEta", None, note="SWIFT has no acceleration criterion for hydrodynamics without gravity")
    if not v.get("bSphCourantStep", True):
        row("bSphCourantStep", None, note="SWIFT's CFL criterion cannot be switched off")
    if v.get("bSphPkdgravSteps"):
        row("bSphPkdgravSteps", None, note="SWIFT's time bins are its own")
    if float(v.get("dVelocityDamper", 0.0)) > 0:
        row("dVelocityDamper", None, note="SWIFT has no velocity damping")
    flags = []
    if v.get("bSphRungLimiter", True):
        flags = ["--limiter", "--sync"]
        row("bSphRungLimiter", "--limiter --sync", True, "time-step limiter and synchronisation (wake-up)")
    return flags


def _time_integration(run: base.RunInput, row) -> tuple[float, float]:
    """(dt_min, dt_max) of SWIFT's time line, with the rows of the steps, the end time and the outputs."""
    dt_max = run.delta
    time_base = (run.t_end - run.t0) / 2.0 ** 56  # SWIFT's time-line resolution
    dt_min = max(run.delta * 2.0 ** -int(run.values.get("iMaxRung", 63)), 4 * time_base)
    row("dDelta", "TimeIntegration:dt_max", dt_max, "SWIFT's steps are powers of 2 of (time_end - time_begin)")
    row("iMaxRung", "TimeIntegration:dt_min", dt_min)
    row("nSteps", "TimeIntegration:time_end", run.t_end)
    row("iOutInterval", "Snapshots:output_list", output_times(run))
    return dt_min, dt_max


def _sections(run: base.RunInput, cgs: dict, sph: dict, dt_min: float, dt_max: float) -> dict:
    """The parameter file's YAML sections."""
    sections = {
        "MetaData": {"run_name": f"sphtest-{run.outname}"},
        "InternalUnitSystem": {"UnitMass_in_cgs": cgs["mass"], "UnitLength_in_cgs": cgs["length"],
                               "UnitVelocity_in_cgs": cgs["length"] / cgs["time"], "UnitCurrent_in_cgs": 1.0,
                               "UnitTemp_in_cgs": 1.0},
        "TimeIntegration": {"time_begin": run.t0, "time_end": run.t_end, "dt_min": dt_min, "dt_max": dt_max},
        "Snapshots": {"basename": run.outname, "output_list_on": 1,
                      "output_list": f"{run.outname}_outputs.txt"},
        "Statistics": {"delta_time": run.t_end - run.t0 if run.t_end > run.t0 else 1.0,
                       "energy_file_name": f"{run.outname}_statistics",
                       "timestep_file_name": f"{run.outname}_timesteps"},
        "SPH": sph,
        "InitialConditions": {"file_name": f"{run.outname}_ic.hdf5", "periodic": 1},
        "Restarts": {"enable": 0},
    }
    if run.dim == 3:
        sections["Scheduler"] = {"max_top_level_cells": 128}
    return sections


def timesteps_cost(path: Path) -> base.Cost:
    """SWIFT's timesteps file: column 7 (0-based) the particle updates, 12 the wall-clock ms; step 0 counted."""
    if not path.is_file():
        return base.Cost()
    steps, updates, ms = 0, 0, 0.0
    for line in path.read_text(errors="replace").splitlines():
        cols = line.split()
        if not cols or line.lstrip().startswith("#") or len(cols) < 13:
            continue
        try:
            updates += int(float(cols[7]))
            ms += float(cols[12])
        except ValueError:
            continue
        steps += 1
    if not steps:
        return base.Cost()
    return base.Cost(steps=steps - 1, particle_updates=updates, seconds=ms / 1000.0)


def _yaml_value(value) -> str:
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def yaml_text(sections: dict, comment: str) -> str:
    """SWIFT's YAML: sections of ``key: value`` lines (no nesting deeper than that)."""
    lines = [f"# {comment}"]
    for section, values in sections.items():
        lines.append(f"{section}:")
        lines += [f"  {key}: {_yaml_value(value)}" for key, value in values.items()]
    return "\n".join(lines) + "\n"


DRIVER = Swift()
NAME = DRIVER.name
# The module interface every driver has (sphtest.codes).
describe, prepare, command, snapshots, read_snapshot, cost = DRIVER.interface()
