"""`sphtest run FILE.par --code NAME`: prepare the code's run folder, run it watched, record what happened.

The record, ``<achOutName>.run.json`` beside the outputs, says which code and
binary ran (version, build options), what every sphtest setting became (and which
had no equivalent), how the run ended (``ok``, ``crash`` with its exit code,
``hang`` when stopped by the budget or the no-progress watch, ``not_applicable``
with the reason), the code's last log lines, its snapshots mapped to sphtest's
steps, and its cost by its own logs.
"""
from __future__ import annotations

import dataclasses
import json
import os
import time
from pathlib import Path

from . import base, watch
from .. import __version__
from ..errors import UserError
from ..io import params as params_mod, scene as scenes
from ..io.atomic import write_text
from ..io.jsonsafe import plain

EXIT_CODES = {"ok": 0, "hang": 4, "crash": 5, "not_applicable": 6}
DEFAULT_STALL_SECONDS = 300.0
RECORD_SUFFIX = ".run.json"


def record_path(folder: Path, outname: str) -> Path:
    return Path(folder) / f"{outname}{RECORD_SUFFIX}"


def _scalar(value):
    return value[0] if isinstance(value, (list, tuple)) else value


def find_sidecar(par: params_mod.Parameters, parfile: Path) -> Path:
    """``<achInFile stem>.json``, else ``<par stem>.json``: the scene sphtest ic wrote with the IC."""
    infile = Path(str(par["achInFile"]))
    base_dir = parfile.parent
    for candidate in (infile.with_suffix(scenes.SIDECAR_SUFFIX), parfile.with_suffix(scenes.SIDECAR_SUFFIX)):
        path = candidate if candidate.is_absolute() else (Path.cwd() / candidate)
        for p in (path, base_dir / candidate.name):
            if p.is_file():
                return p
    raise UserError(f"{parfile}: no IC sidecar ({infile.with_suffix('.json').name} beside achInFile, or "
                    f"{parfile.with_suffix('.json').name}); expected the PREFIX.json sphtest ic wrote, or --ic")


def parse_options(items) -> dict:
    """``--code-option NAME=VALUE`` items as a dict."""
    out = {}
    for text in items or ():
        name, sep, value = str(text).partition("=")
        if not sep or not name.strip():
            raise UserError(f"--code-option {text!r}: expected NAME=VALUE, e.g. softening=file")
        out[name.strip()] = value.strip()
    return out


def load_run(parfile: Path, tokens: list, threads: int, sidecar: Path | None = None,
             options: dict | None = None) -> base.RunInput:
    """The run a driver gets: the loaded parameters with overrides, the IC and its scene."""
    par = params_mod.load(parfile, overrides=tokens or None, require_infile=True)
    scene = scenes.load_scene(sidecar or find_sidecar(par, parfile))
    infile = Path(str(par["achInFile"]))
    ic_path = infile if infile.is_absolute() else Path.cwd() / infile
    if not ic_path.is_file():
        raise UserError(f"{par.where('achInFile')}: achInFile {str(infile)!r}: no such file (from {Path.cwd()}); "
                        "expected the IC's Tipsy file")
    n_steps = int(_scalar(par["nSteps"]))
    delta = float(_scalar(par["dDelta"]))
    if n_steps > 0 and not delta > 0:
        raise UserError(f"{par.where('dDelta')}: dDelta = {delta}; expected a positive base step")
    return base.RunInput(par=par, parfile=Path(parfile), scene=scene, ic_path=ic_path,
                         outname=str(par["achOutName"]), n_steps=n_steps, delta=delta,
                         out_interval=int(par.get("iOutInterval", 0)), threads=max(1, threads or 1),
                         options=dict(options or {}))


def _threads(requested: int) -> int:
    if requested and requested > 0:
        return requested
    env = os.environ.get("OMP_NUM_THREADS", "")
    return int(env) if env.isdigit() and int(env) > 0 else (os.cpu_count() or 1)


def run_code(driver: base.Driver, parfile: Path, tokens: list, *, code_paths=(), threads: int = 0,
             budget: float | None = None, stall: float | None = DEFAULT_STALL_SECONDS, sidecar: Path | None = None,
             options: dict | None = None, progress=None) -> dict:
    """Run ``parfile`` on ``driver``'s code in the current folder; returns (and writes) the run record."""
    say = progress or (lambda line: None)
    if not driver.runs:
        raise UserError(f"--code {driver.name}: {driver.title} reads snapshots only; run the code yourself and "
                        "score its snapshots with `sphtest compare SNAP --ic PREFIX.json`")
    driver.check_options(options or {})
    run, folder = _in_its_folder(load_run(parfile, tokens, _threads(threads), sidecar, options))
    record = _new_record(driver, parfile, run, budget, stall)
    path = record_path(folder, run.outname)

    def finish(status: str, reason: str = "") -> dict:
        record["status"], record["reason"] = status, reason
        write_text(path, json.dumps(plain(record), indent=1) + "\n")
        return record

    binaries = driver.find(code_paths)
    try:
        binary = driver.choose(binaries, run)
    except base.NotApplicable as why:
        record["candidates"] = [b.as_dict() for b in binaries]
        say(f"sphtest: {driver.name}: not applicable: {why}")
        return finish("not_applicable", str(why))
    record.update(binary=binary.path, binary_source=binary.source, version=binary.version, build=binary.build)
    for old in driver.snapshots(run, folder):  # a previous run's outputs are not this run's
        old.path.unlink(missing_ok=True)
    plan = _prepared(driver, run, binary, folder, record, say)
    env = dict(os.environ, **plan.env)
    started = time.time()
    outcome = watch.run(plan.argv, folder, env, folder / f"{run.outname}.{driver.name}.out",
                        folder / f"{run.outname}.{driver.name}.err", budget_seconds=budget, stall_seconds=stall,
                        watch=plan.watch, logs=plan.logs)
    record.update(exit_code=outcome.exit_code, wall_seconds=outcome.wall_seconds, cpu_seconds=outcome.cpu_seconds,
                  last_lines=outcome.last_lines, started=started)
    driver.collect(run, folder)
    record["snapshots"] = [s.as_dict() for s in driver.snapshots(run, folder)]
    record["cost"] = driver.cost(run, folder).as_dict()
    if outcome.status == "ok" and not record["snapshots"]:
        return finish("crash", "exited 0 but wrote no snapshot")
    say(f"sphtest: {driver.name}: {outcome.status}{': ' + outcome.reason if outcome.reason else ''}; "
        f"{len(record['snapshots'])} snapshots, {outcome.wall_seconds:.1f} s")
    return finish(outcome.status, outcome.reason)


def _in_its_folder(run: base.RunInput) -> tuple[base.RunInput, Path]:
    """(the run with the bare output name, the folder it runs in), the folder made.

    achOutName (or -o) may name a folder: the code runs in it and sees the bare name, as
    pkdgrav3 and SWIFT resolve their own output names against the folder they run in.
    """
    named = Path(run.outname)
    folder = (Path.cwd() / named.parent).resolve()
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise UserError(f"{run.par.where('achOutName')}: achOutName {run.outname!r}: cannot make the folder "
                        f"{folder}: {err.strerror}; expected a folder this user may write") from None
    return dataclasses.replace(run, outname=named.name), folder


def _new_record(driver: base.Driver, parfile: Path, run: base.RunInput, budget, stall) -> dict:
    """The run record before the run: every key, the outcome's still empty."""
    return {"sphtest_run": 1, "code": driver.name, "sphtest_version": __version__, "parfile": str(parfile),
            "outname": run.outname, "threads": run.threads, "options": run.options, "status": None, "reason": "",
            "exit_code": None, "budget_seconds": budget, "stall_seconds": stall, "binary": None, "version": None,
            "build": {}, "settings": [], "unmapped": [], "last_lines": [], "snapshots": [], "cost": {},
            "wall_seconds": None, "cpu_seconds": None}


def _prepared(driver: base.Driver, run: base.RunInput, binary: base.Binary, folder: Path, record: dict,
              say) -> base.Plan:
    """The driver's plan for the run, its settings, warnings and command line into ``record`` (and said)."""
    plan = driver.prepare(run, binary, folder)
    record["settings"] = [s.as_dict() for s in plan.settings]
    record["unmapped"] = plan.warnings()
    record["argv"] = [str(a) for a in plan.argv]
    for line in record["unmapped"]:
        say(f"sphtest: {driver.name}: warning: {line}")
    say(f"sphtest: running {' '.join(record['argv'])}")
    return plan


def read_record(folder: Path, outname: str) -> dict | None:
    path = record_path(folder, outname)
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None
