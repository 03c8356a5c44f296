"""`sphtest run`: a pkdgrav3 parameter file on the built-in engine.

Reads ``achInFile``, runs ``nSteps`` base steps of ``dDelta``, writes
``{achOutName}.{step:05d}`` every ``iOutInterval`` steps and at the end, the
14-column ``{achOutName}.log`` pkdgrav3 writes, and a machine-readable
``{achOutName}.steps.jsonl``. Snapshots and checkpoints are written atomically.
SIGINT/SIGTERM stop the run at the end of the step under way and checkpoint it; with
bSphKeepStepStart (the step's start kept) between substeps, within a substep's time, the
step undone and the last finished one checkpointed. A second signal ends the process at
once. The output folder is locked for the run (:mod:`.outputs`), and a checkpoint
records what the run was, so ``--restart`` refuses a changed one.
"""
from __future__ import annotations

import hashlib
import json
import shlex
import signal
import time as _time
import zipfile
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..io import atomic, files, gasoline, params as params_mod, tipsy
from . import outputs, parameters
from .core import Engine, EngineConfig, StepInterrupted, StepRecord
from ..errors import UserError
from ..io.units import Units

LOG_COLUMNS = "time z E T U Eth Lx Ly Lz Fx Fy Fz W seconds"


def _scalar(value):
    """3.3 lists nSteps and dDelta; the built-in engine runs their first entry."""
    if isinstance(value, (list, tuple)):
        if len(value) != 1:
            raise UserError(f"nSteps/dDelta lists with {len(value)} entries are not supported; expected one")
        return value[0]
    return value


@dataclass
class RunSettings:
    """What a run needs from the parameter file, checked once."""

    parfile: Path
    infile: Path
    outname: str
    n_steps: int
    delta: float
    out_interval: int
    log_interval: int
    check_interval: int
    big_endian: bool
    gamma: float
    mu: float
    units: Units
    engine: EngineConfig
    values: dict = field(repr=False, default_factory=dict)
    overwrite: bool = False          # bOverwrite: a killed run's .lockfile does not stop this one
    command: list = field(default_factory=list)      # the command-line overrides, for the restart hint
    fingerprint: dict = field(default_factory=dict)  # what a restart must find unchanged
    place: str = ""                  # where achOutName was set, for messages
    places: dict = field(default_factory=dict)       # where each fingerprint value was set


# What a checkpoint's run was: the parameters the engine and the output units read (the
# substep bound aside: raising it is how one continues a run it stopped; and the kept step
# start, which changes no result). A restart with any of them changed, or another IC (by its
# SHA-256), would continue another run than the saved one.
RESTART_PARAMETERS = tuple(s.parameter for s in parameters.ENGINE
                           if s.parameter not in (None, "iSphMaxSubsteps", "bSphKeepStepStart")) \
    + ("dDelta", "dMeanMolWeight", "dKpcUnit", "dMsolUnit", "dGasConst")


def _plain(value):
    return int(value) if isinstance(value, int) else value  # enum members as numbers


def settings_from(par: params_mod.Parameters, threads: int = 0, command=()) -> RunSettings:
    """Validate a loaded parameter file for the built-in engine; ``command`` are its override tokens."""
    params_mod.check_for_builtin_engine(par)
    values = par.values
    label = par.label()
    if not values["bPeriodic"]:
        raise UserError(f"{par.where('bPeriodic')}: bPeriodic = 0; sphtest's engine runs periodic boxes only; "
                        "expected bPeriodic = 1")
    box = params_mod.box_lengths(par)
    if any(not (L > 0) for L in box):
        raise UserError(f"{label}: box {box} has a non-positive length; expected periodic lengths > 0")
    n_steps = int(_scalar(values["nSteps"]))
    delta = float(_scalar(values["dDelta"]))
    if n_steps < 0:
        raise UserError(f"{par.where('nSteps')}: nSteps = {n_steps}; expected 0 or more")
    if n_steps > 0 and not (delta > 0):
        raise UserError(f"{par.where('dDelta')}: dDelta = {delta}; expected a positive base step when nSteps > 0")
    cfg = EngineConfig.from_params(values, threads=threads)
    cfg.box = box
    if cfg.dim not in (1, 2, 3):
        raise UserError(f"{par.where('iSphDimension')}: iSphDimension = {cfg.dim}; expected 1, 2 or 3")
    infile = Path(values["achInFile"])
    explicit = par.explicit()
    unit_values = {k: explicit[k] for k in ("dKpcUnit", "dMsolUnit") if k in explicit}
    unit_values["dGasConst"] = values["dGasConst"]
    fingerprint = {name: _plain(values[name]) for name in RESTART_PARAMETERS if name in values}
    fingerprint["box"] = list(box)
    return RunSettings(
        parfile=par.path, infile=infile if infile.is_absolute() else Path.cwd() / infile,
        outname=str(values["achOutName"]), n_steps=n_steps, delta=delta,
        out_interval=int(values["iOutInterval"]), log_interval=max(1, int(values["iLogInterval"])),
        check_interval=int(values["iCheckInterval"]), big_endian=bool(values["bStandard"]),
        gamma=cfg.gamma, mu=float(values["dMeanMolWeight"]),
        units=Units.from_params(unit_values, source=label), engine=cfg, values=values,
        overwrite=bool(values.get("bOverwrite", False)), command=list(command), fingerprint=fingerprint,
        place=par.where("achOutName"), places={name: par.where(name) for name in fingerprint if name in values})


def load_initial_conditions(path: Path, s: RunSettings):
    """Gas particles of a Tipsy IC as engine input, refusing what the engine cannot take."""
    snap = tipsy.read(path)
    tipsy.check_finite(snap, path)
    if snap.n_gas == 0:
        raise UserError(f"{path}: no gas particles; expected an SPH initial condition")
    if snap.n_dark or snap.n_star:
        raise UserError(f"{path}: {snap.n_dark} dark and {snap.n_star} star particles; sphtest's engine "
                        "runs gas only (no gravity); expected gas only")
    g = snap.gas
    pos = snap.gas_pos()
    half = 0.5 * np.asarray(s.engine.box)
    dim = s.engine.dim
    outside = np.nonzero(np.any(np.abs(pos[:, :dim]) > half[:dim] * (1 + 1e-6), axis=1))[0]
    if outside.size:
        i = int(outside[0])
        raise UserError(f"{path}: gas particle {i} at {pos[i, :dim].tolist()} lies outside the periodic box "
                        f"{list(s.engine.box[:dim])} centred on 0; expected |x_k| <= L_k/2")
    if dim < 3 and np.any(pos[:, dim:] != 0):
        raise UserError(f"{path}: particles have non-zero coordinates beyond iSphDimension = {dim}; "
                        "expected zeros in unused axes")
    bad = np.nonzero(~(g["temp"] > 0))[0]
    if bad.size:
        i = int(bad[0])
        raise UserError(f"{path}: gas particle {i}: temp = {g['temp'][i]}; expected a temperature > 0 K")
    bad = np.nonzero(~(g["mass"] > 0))[0]
    if bad.size:
        i = int(bad[0])
        raise UserError(f"{path}: gas particle {i}: mass = {g['mass'][i]}; expected a mass > 0")
    u = s.units.u_from_T(g["temp"].astype(np.float64), s.gamma, s.mu)
    return snap, pos[:, :dim], snap.gas_vel()[:, :dim], g["mass"].astype(np.float64), u


def snapshot_of(eng: Engine, s: RunSettings, template: tipsy.Snapshot | None = None) -> tipsy.Snapshot:
    """The engine state as a Tipsy snapshot, in input order (pkdgrav3's meaning of each field)."""
    st = eng.state(("mass", "pos", "vel", "rho", "u", "fball"))
    temp = s.units.T_from_u(st["u"], s.gamma, s.mu)
    metals = template.gas["metals"] if template is not None else None
    return tipsy.gas_snapshot(st["time"], st["mass"], st["pos"], st["vel"], rho=st["rho"], temp=temp,
                              hsmooth=0.5 * st["fball"], metals=metals, phi=0.0,
                              byteorder="big" if s.big_endian else "little")


def log_line(eng: Engine, seconds: float, rec: StepRecord | None = None) -> str:
    """pkdgrav3's 14 log columns. As in pkdgrav3's NewSPH, E = T (Eth = 0, U = 0 without gravity).

    The sums are the engine's, of the step just taken (``rec``) or of the state now: a
    pass over the particles in numpy cost a 128^3 run 0.3 s a step.
    """
    t = vars(rec) if rec is not None else eng.raw.totals()  # (the record's own fields, not a copy)
    kinetic = t["kinetic"]
    cols = [eng.time, 0.0, kinetic, kinetic, 0.0, 0.0, *t["angular_momentum"], *t["force"], t["virial"]]
    return " ".join(f"{x:.10e}" for x in cols) + f" {int(seconds)}"


def checkpoint_path(s: RunSettings) -> Path:
    return Path(s.outname + outputs.CHECKPOINT_SUFFIX)


# Every per-particle array the engine stores at a synchronised point, internal order
# (pressure, sound speed and the Balsara factor are functions of these).
CHECKPOINT_ARRAYS = ("pos", "vel", "acc", "mass", "u", "rho", "fball", "omega", "divv", "curlv", "dent", "ent",
                     "dt_courant", "dt_accel", "rung", "iorder")


def file_digest(path: Path) -> str:
    """SHA-256 of a file, read in pieces."""
    digest = hashlib.sha256()
    with files.open_regular(path, "the run's initial conditions") as fh:
        for piece in iter(lambda: fh.read(1 << 22), b""):
            digest.update(piece)
    return digest.hexdigest()


def write_checkpoint(eng: Engine, s: RunSettings, logs: dict | None = None) -> Path:
    """The whole engine state, so the continued run is bit for bit the uninterrupted one.

    Beside the arrays: what the run was (``s.fingerprint``, the overrides) and how long
    its logs were (``logs``: {suffix: bytes}), so a restart can refuse another run and
    cut what a killed one appended after this point.
    """
    raw = eng.raw
    path = checkpoint_path(s)
    with atomic.atomic_open(path, "wb") as fh:
        np.savez(fh, time=raw.time, steps=raw.steps_done, delta=s.delta,
                 fingerprint=json.dumps(s.fingerprint), command=json.dumps(s.command),
                 logs=json.dumps(logs or {}), **{name: getattr(raw, name) for name in CHECKPOINT_ARRAYS})
    return path


def _restart_hint(s: RunSettings, command) -> str:
    return "`" + shlex.join(["sphtest", "run", str(s.parfile), *command, "--restart"]) + "`"


def _read_checkpoint(path: Path) -> dict:
    with files.open_regular(path, "a checkpoint (.chk.npz) written by sphtest run") as fh:
        try:
            with zipfile.ZipFile(fh) as archive:
                size = sum(info.file_size for info in archive.infolist())
            available = files.memory_available()
            if available is not None and size > available:
                raise UserError(f"{path}: holds {size} bytes of arrays, {available} bytes of memory are "
                                "available; expected a checkpoint of this run")
            fh.seek(0)
            with np.load(fh, allow_pickle=False) as chk:
                return {k: chk[k] for k in chk.files}
        except UserError:
            raise
        except Exception as err:  # a damaged file is the user's problem to hear about, not a traceback
            raise UserError(f"{path}: unreadable checkpoint ({type(err).__name__}: {err}); "
                            "expected a .chk.npz written by sphtest run") from None


def restore_checkpoint(eng: Engine, s: RunSettings) -> tuple[int, dict]:
    """Load the checkpoint into ``eng``; returns (its step, its logs' sizes). Refuses another run's."""
    path = checkpoint_path(s)
    if not path.exists():
        raise UserError(f"{path}: no checkpoint to restart from; expected one written by an interrupted run")
    arrays = _read_checkpoint(path)
    missing = [name for name in CHECKPOINT_ARRAYS + ("fingerprint", "command", "logs") if name not in arrays]
    if missing:
        raise UserError(f"{path}: checkpoint lacks {', '.join(missing)} (an older or another program's); "
                        "expected one written by this sphtest: start over without --restart")
    saved = json.loads(str(arrays["fingerprint"]))
    command = json.loads(str(arrays["command"]))
    for name, value in s.fingerprint.items():
        if saved.get(name) != value:
            now = f" ({s.places[name]})" if name in s.places else ""
            raise UserError(f"{path}: the checkpoint's run had {name} = {saved.get(name)!r}, this one has "
                            f"{value!r}{now}; expected the interrupted run's settings: continue it with "
                            f"{_restart_hint(s, command)}, or start over without --restart")
    if len(arrays["mass"]) != eng.n:
        raise UserError(f"{path}: checkpoint of {len(arrays['mass'])} particles, the IC has {eng.n}; "
                        "expected the interrupted run's initial conditions")
    raw = eng.raw
    for name in CHECKPOINT_ARRAYS:
        getattr(raw, name)[...] = arrays[name]
    raw.restore(float(arrays["time"]), int(arrays["steps"]))
    return int(arrays["steps"]), json.loads(str(arrays["logs"]))


class _StopRequest:
    """SIGINT/SIGTERM: the first asks the run to stop (after the step, or between substeps when
    the engine keeps the step's start), a second
    one ends the process at once (the default action is put back for it)."""

    def __init__(self):
        self.signum = None
        self._old = {}

    def __enter__(self):
        for sig in (signal.SIGINT, signal.SIGTERM):
            self._old[sig] = signal.signal(sig, self._handle)
        return self

    def _handle(self, signum, frame):
        self.signum = signum
        for sig in self._old:
            signal.signal(sig, signal.SIG_DFL)

    def requested(self) -> bool:
        return self.signum is not None

    def __exit__(self, *exc):
        for sig, old in self._old.items():
            signal.signal(sig, old)


@dataclass
class RunResult:
    snapshots: list
    steps_done: int
    exit_code: int = 0
    wall_seconds: float = 0.0
    records: list = field(default_factory=list)


def run(s: RunSettings, *, restart: bool = False, progress=None, steps=None) -> RunResult:
    """Run the parameter file; ``progress(line)`` receives messages (snapshots written, a
    restart, a stop), ``steps`` (a ``sphtest.progress.Progress``) counts the base steps."""
    say = progress or (lambda line: None)

    def writes(step):
        return outputs.writes_snapshot(step, s.n_steps, s.out_interval)

    inputs = {"initial conditions": s.infile}
    if s.parfile is not None:
        inputs["parameter file"] = s.parfile
    outputs.refuse_overwriting_inputs(s.outname, writes, inputs, s.place or "achOutName")
    with _StopRequest() as stop, outputs.OutputLock(s.outname, s.overwrite, restart) as lock:
        for path in lock.remove_stale_temporaries():
            say(f"removed {path}, left by a killed write")
        return _run_locked(s, restart, say, stop, writes, steps)


def _run_locked(s: RunSettings, restart: bool, say, stop: _StopRequest, writes, steps) -> RunResult:
    run = _LockedRun(s, restart, say, steps)
    run.start()
    if s.n_steps == 0:
        run.write_snapshot(0)  # pkdgrav3 -n 0: density, smoothing length and temperature only
        return RunResult(run.snapshots, 0)
    return run.step_all(stop, writes)


class _LockedRun:
    """A run under its output lock: the engine, the snapshots it wrote, its .log and .steps.jsonl."""

    def __init__(self, s: RunSettings, restart: bool, say, steps):
        self.s, self.restart, self.say, self.steps = s, restart, say, steps
        self.log_path = Path(f"{s.outname}.log")
        self.steps_path = Path(f"{s.outname}.steps.jsonl")
        self.start_step = 0
        self.kept: dict = {}
        self.snapshots: list = []
        self.records: list = []
        self.t_start = 0.0
        self.log = self.steps_log = None

    def start(self) -> None:
        """The engine from the IC (and the checkpoint on a restart); an earlier run's outputs removed."""
        s = self.s
        self.template, pos, vel, mass, u = load_initial_conditions(s.infile, s)
        s.fingerprint["initial conditions (SHA-256)"] = file_digest(s.infile)
        self.eng = Engine(pos, vel, mass, u, s.engine, time=self.template.time)
        if self.restart:
            self.start_step, self.kept = restore_checkpoint(self.eng, s)
            self.say(f"restarting from {checkpoint_path(s)} at step {self.start_step}, t = {self.eng.time:.6g}")
        else:
            self.eng.compute_density()
            # An earlier run's: a later --restart must not continue it, nor its logs pass for this run's.
            for path in (checkpoint_path(s), self.log_path, self.steps_path):
                path.unlink(missing_ok=True)
        # Snapshots past the start are an earlier run's (or the killed run's, rewritten as it goes on).
        removed = outputs.remove_snapshots(s.outname, after=self.start_step if self.restart else -1, keep=[s.infile])
        if removed:
            self.say(f"removed {removed} snapshots of an earlier run of {s.outname}")
        gasoline.write_param(Path(s.outname), s.units, gamma=s.gamma, mean_molecular_weight=s.mu,
                             what=f"{Path(s.outname).name}.NNNNN")

    def write_snapshot(self, step: int) -> None:
        path = outputs.snapshot_path(self.s.outname, step)
        tipsy.write(path, snapshot_of(self.eng, self.s, self.template))
        self.snapshots.append(path)
        if self.steps is None or self.s.n_steps == 0:  # with a step display the newest snapshot is shown on it
            self.say(f"wrote {path}")

    def checkpoint(self) -> Path:
        return write_checkpoint(self.eng, self.s, {".log": self.log.size, ".steps.jsonl": self.steps_log.size})

    def result(self, done: int, exit_code: int = 0) -> RunResult:
        return RunResult(self.snapshots, done, exit_code, _time.perf_counter() - self.t_start, self.records)

    def stopped(self, done: int, stop: _StopRequest) -> RunResult:
        """The run stopped by a signal after ``done`` steps: checkpoint them (unless none ran) and say how to go on."""
        s = self.s
        name = "SIGINT" if stop.signum == signal.SIGINT else "SIGTERM"
        if done > self.start_step:
            path = self.checkpoint()
        elif self.restart:
            path = checkpoint_path(s)
        else:
            self.say(f"{name}: stopped before the first step ended; nothing to continue")
            return self.result(done, 128 + stop.signum)
        self.say(f"{name}: stopped after step {done}; checkpoint {path}; continue with {_restart_hint(s, s.command)}")
        return self.result(done, 128 + stop.signum)

    def step_all(self, stop: _StopRequest, writes) -> RunResult:
        """The base steps from the start to nSteps, each logged; a signal stops the run after a step."""
        s, eng = self.s, self.eng
        self.t_start = _time.perf_counter()
        self.log = outputs.Appender(self.log_path, self.kept.get(".log") if self.restart else None)
        self.steps_log = outputs.Appender(self.steps_path, self.kept.get(".steps.jsonl") if self.restart else None)
        if self.steps is not None:
            self.steps.start(s.n_steps, initial=self.start_step)
        try:
            if not self.restart:
                self.log.write(f"# {LOG_COLUMNS}\n")
                self.log.write(log_line(eng, 0.0) + "\n")
            for step in range(self.start_step + 1, s.n_steps + 1):
                try:
                    rec = eng.step(s.delta, stop=stop.requested)
                except StepInterrupted:  # (a kept start) the engine is back at the end of the step before
                    return self.stopped(step - 1, stop)
                self.after_step(step, rec, writes)
                if stop.requested() and step < s.n_steps:
                    return self.stopped(step, stop)
        finally:
            self.log.close()
            self.steps_log.close()
        if s.out_interval <= 0:
            self.write_snapshot(s.n_steps)  # always leave the final state
        return self.result(s.n_steps)

    def after_step(self, step: int, rec, writes) -> None:
        """One step's record, its log line, its snapshot, the progress display and the checkpoint."""
        s = self.s
        self.records.append(rec)
        self.steps_log.write(json.dumps(asdict(rec)) + "\n")
        if step % s.log_interval == 0:
            self.log.write(log_line(self.eng, rec.wall_seconds, rec) + "\n")
        if s.out_interval > 0 and writes(step):
            self.write_snapshot(step)
        if self.steps is not None:
            self.steps.set(step, t=f"{self.eng.time:.5g}", dt=f"{rec.dt_min:.2g}..{rec.dt_max:.2g}",
                           rungs=len(rec.rung_histogram), wrote=self.snapshots[-1].name if self.snapshots else "-")
        if s.check_interval > 0 and step % s.check_interval == 0:
            self.checkpoint()
