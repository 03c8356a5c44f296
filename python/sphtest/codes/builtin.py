"""The built-in engine (``sphtest._engine``) behind the driver interface of :mod:`sphtest.codes`.

It reads pkdgrav3 parameter files as pkdgrav3 does (:mod:`sphtest.io.params`), runs
them with :mod:`sphtest.engine.runner` and writes pkdgrav3's snapshot names
(``{achOutName}.{step:05d}``), its 14-column log and a per-step JSONL record
(``{achOutName}.steps.jsonl``) from which the cost comes.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

from .. import __version__
from ..io import params as params_mod, tipsy
from ..io.atomic import link_or_copy

NAME = "sphtest"
STEP_GLOB = ".[0-9][0-9][0-9][0-9][0-9]"


def describe() -> dict:
    """sphtest's version and how its engine was built."""
    from .. import _engine

    return {"code": NAME, "version": __version__,
            "build": {"module": Path(_engine.__file__).name, "openmp": bool(_engine.openmp)}}


def prepare(prefix, folder, parameters: dict | None = None) -> Path:
    """``folder`` with the IC (linked, else copied) and ``<name>.par``: the IC's parameters, ``parameters`` on top.

    The input and output names are the folder's basenames, so the run is started there.
    """
    prefix, folder = Path(prefix), Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for suffix in (".tipsy", ".json"):
        source, target = prefix.with_name(prefix.name + suffix), folder / (prefix.name + suffix)
        if source.resolve() != target.resolve():
            link_or_copy(source, target)
    loaded = params_mod.load(prefix.with_name(prefix.name + ".par"), strict=False)
    values = loaded.explicit()
    values.update(parameters or {})
    values["achInFile"] = prefix.name + ".tipsy"
    values.setdefault("achOutName", prefix.name)
    parfile = folder / f"{values['achOutName']}.par"
    params_mod.write(parfile, values, loaded.dialect)
    return parfile


def settings(parfile, overrides=None, *, dialect: str | None = None, threads: int = 0, warn=None):
    """The parameter file as the engine runs it (``runner.RunSettings``), every check of ``sphtest run`` made.

    ``overrides`` are pkdgrav3-style command-line tokens or a {name: value} dict;
    ``warn(text)`` receives the file's warnings.
    """
    from ..engine import runner

    par = params_mod.load(parfile, dialect=dialect, overrides=overrides or None, require_infile=True)
    for warning in par.warnings:
        if warn:
            warn(warning)
    if isinstance(overrides, dict):
        overrides = [token for name, value in overrides.items() for token in ("--set", f"{name}={value!r}")]
    return runner.settings_from(par, threads=threads, command=list(overrides or ()))


def run(run_settings, *, restart: bool = False, progress=None, steps=None):
    """Run in this process (``runner.run``): snapshots, log, per-step records; returns ``runner.RunResult``.

    ``progress(line)`` receives messages, ``steps`` (a ``sphtest.progress.Progress``) counts the steps."""
    from ..engine import runner

    return runner.run(run_settings, restart=restart, progress=progress, steps=steps)


def command(parfile, threads: int = 0) -> list[str]:
    """``sphtest run PARFILE`` with this Python, to start in the parameter file's folder."""
    return [sys.executable, "-m", "sphtest.cli", "run", str(parfile), "--threads", str(threads), "--quiet"]


def snapshots(folder, outname: str) -> dict[int, Path]:
    """{step: path} of the run's snapshots ``{outname}.{step:05d}`` in ``folder``."""
    found = {int(p.suffix[1:]): p for p in Path(folder).glob(f"{outname}{STEP_GLOB}")}
    return dict(sorted(found.items()))


def read_snapshot(path) -> tipsy.Snapshot:
    return tipsy.read(path)


def cost(folder, outname: str) -> dict:
    """Sums over the run's per-step JSONL records (None values when the engine wrote none)."""
    out = {"particle_steps": None, "density_interactions": None, "force_interactions": None,
           "neighbour_interactions": None, "steps": None, "engine_seconds": None}
    path = Path(folder) / f"{outname}.steps.jsonl"
    if not path.is_file():
        return out
    sums = {"particle_updates": 0, "density_interactions": 0, "force_interactions": 0}
    steps, engine = 0, 0.0
    for line in path.read_text().splitlines():
        if not line.strip():
            continue
        rec = json.loads(line)
        steps += 1
        engine += float(rec.get("wall_seconds") or 0.0)
        for key in sums:
            sums[key] += int(rec.get(key) or 0)
    out.update(particle_steps=sums["particle_updates"], density_interactions=sums["density_interactions"],
               force_interactions=sums["force_interactions"],
               neighbour_interactions=sums["density_interactions"] + sums["force_interactions"], steps=steps,
               engine_seconds=engine)
    return out
