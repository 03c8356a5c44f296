"""`sphtest run FILE.par`: run a pkdgrav3 parameter file on the built-in engine or another code."""
from __future__ import annotations

import os
import shlex
import subprocess
import sys
from pathlib import Path

import click

from ..io import params as params_mod
from ..errors import UserError
from ..progress import Progress
from . import SHORT_HELP, help_if_first_is_h


@click.command("run", short_help=SHORT_HELP["run"],
               context_settings={"ignore_unknown_options": True, "allow_extra_args": True,
                                 "help_option_names": ["--help"]})
@click.argument("parfile", type=click.Path(dir_okay=False, path_type=Path))
@click.argument("overrides", nargs=-1, type=click.UNPROCESSED)
@click.option("--set", "sets", multiple=True, metavar="NAME=VALUE", help="Override a parameter (repeatable).")
@click.option("--dialect", type=click.Choice(["2023", "3.3"]), default=None,
              help="Force the pkdgrav3 parameter dialect (default: recognised from the names).")
@click.option("--threads", type=int, default=0,
              show_default="by the particle count, at most OMP_NUM_THREADS or the cores",
              help="OpenMP threads for the built-in engine.")
@click.option("--restart", is_flag=True, help="Continue from the newest checkpoint ({achOutName}.chk.npz).")
@click.option("--engine", "engine_cmd", default=None, metavar="'CMD {par}'",
              help="Run another code instead, e.g. --engine '/path/pkdgrav3 {par}'; {par} is the parameter file.")
@click.option("--code", "code", default="builtin", show_default=True, metavar="NAME",
              help="The code to run it on: builtin (sphtest's engine), pkdgrav3, swift, pysph "
                   "(`sphtest codes` lists what is found).")
@click.option("--code-path", "code_paths", multiple=True, metavar="BIN",
              help="The code's binary (pysph: a Python with PySPH), or a folder of binaries; repeatable. "
                   "Default: $SPHTEST_<CODE>, the config file, PATH.")
@click.option("--budget", type=float, default=None, metavar="SECONDS",
              help="Another code's wall-clock budget: stopped and recorded as a hang after it [default: none].")
@click.option("--stall", type=float, default=300.0, show_default=True, metavar="SECONDS",
              help="Another code is stopped as a hang after this long without a new output, log line or snapshot.")
@click.option("--code-option", "code_options", multiple=True, metavar="NAME=VALUE",
              help="A driver's own option (repeatable), e.g. pkdgrav3's softening=file (see docs/codes/).")
@click.option("--ic", "sidecar", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="The IC's sidecar for another code [default: <achInFile stem>.json].")
@click.option("--quiet", "-q", is_flag=True,
              help="No progress (a bar with rate and ETA on a terminal, a line every 10 % otherwise).")
def command(parfile, overrides, sets, dialect, threads, restart, engine_cmd, code, code_paths, budget, stall,
            code_options, sidecar, quiet):
    """Run PARFILE (pkdgrav3 style) and write Tipsy snapshots and a log.

    Snapshots are {achOutName}.{step:05d} every iOutInterval steps and at the end,
    in the byte order bStandard asks for; the log is {achOutName}.log (pkdgrav3's
    14 columns) plus {achOutName}.steps.jsonl (one JSON record per base step).
    Overrides in pkdgrav3's style follow the file: -n 0, -o NAME, +GasIsentropic.
    nSteps = 0 only computes density, smoothing length and temperature and
    writes {achOutName}.00000. Ctrl-C or SIGTERM stops the run at the end of the
    step under way (between substeps with bSphKeepStepStart = 1), checkpoints the
    last finished step and exits with 130 or 143 (a second one ends it at once);
    --restart continues it, and refuses if the parameters or the IC changed. A run
    holds the output folder's .lockfile (pkdgrav3's): a second run into the folder
    is refused while it lives, and a lockfile left by a killed run refuses a new one
    unless bOverwrite = 1 or --restart.

    --code NAME runs it on another SPH code instead: the driver writes the IC and
    parameters in the code's formats beside the outputs, runs it in its own process
    group under --budget and --stall, and writes {achOutName}.run.json (code,
    binary, version, build options, which settings had no equivalent, the end:
    ok, crash, hang or not_applicable, the last log lines, the snapshots, the cost).
    Exit status 0 (ok), 4 (hang), 5 (crash), 6 (not applicable: the reason is printed).
    """
    help_if_first_is_h(parfile)
    tokens = list(overrides)
    for item in sets:
        tokens += ["--set", item]
    if engine_cmd:
        if code not in ("builtin", "sphtest"):
            raise UserError(f"--engine and --code {code}: both name the code to run; expected one of them")
        sys.exit(run_external(engine_cmd, parfile, tokens, quiet))
    from .. import codes

    if not codes.is_builtin(code):
        sys.exit(run_code(code, parfile, tokens, code_paths, threads, budget, stall, code_options, sidecar, quiet))
    from ..codes import builtin

    say = None if quiet else (lambda line: click.echo(line, err=True))
    settings = builtin.settings(parfile, tokens, dialect=dialect, threads=threads,
                                warn=say and (lambda text: say(f"sphtest: warning: {text}")))
    with Progress(None, f"run {parfile.name}", "step", quiet=quiet) as steps:
        result = builtin.run(settings, restart=restart, progress=steps.write, steps=steps)
    if not quiet:
        click.echo(f"{result.steps_done} steps, {len(result.snapshots)} snapshots, "
                   f"{result.wall_seconds:.1f} s", err=True)
    sys.exit(result.exit_code)


def run_code(name, parfile, tokens, code_paths, threads, budget, stall, code_options, sidecar, quiet) -> int:
    """Run on another code through its driver; the exit status says how it ended."""
    from .. import codes
    from ..codes import external

    driver = codes.get(name).DRIVER
    progress = None if quiet else (lambda line: click.echo(line, err=True))
    record = external.run_code(driver, parfile, tokens, code_paths=code_paths, threads=threads, budget=budget,
                               stall=stall, sidecar=sidecar, options=external.parse_options(code_options),
                               progress=progress)
    if record["status"] != "ok":
        lines = "\n".join("  " + ln for ln in record["last_lines"][-5:])
        click.echo(f"sphtest: {name}: {record['status']}: {record['reason']}" + (f"\n{lines}" if lines else ""),
                   err=True)
    return external.EXIT_CODES[record["status"]]


def run_external(template: str, parfile: Path, tokens: list, quiet: bool) -> int:
    """Hand the same parameter file to another code; list the snapshots it wrote."""
    if "{par}" not in template:
        raise UserError(f"--engine {template!r}: no {{par}} placeholder; expected e.g. 'pkdgrav3 {{par}}'")
    par = params_mod.load(parfile, overrides=tokens or None, strict=False)
    outname = str(par["achOutName"])
    before = set(Path(".").glob(f"{outname}.[0-9][0-9][0-9][0-9][0-9]"))
    cmd = template.replace("{par}", shlex.quote(str(parfile))) + "".join(" " + shlex.quote(t) for t in tokens)
    if not quiet:
        click.echo(f"sphtest: running {cmd}", err=True)
    proc = subprocess.run(cmd, shell=True, env=os.environ.copy())
    after = sorted(set(Path(".").glob(f"{outname}.[0-9][0-9][0-9][0-9][0-9]")) - before)
    if not quiet:
        click.echo(f"sphtest: {len(after)} new snapshots: {' '.join(map(str, after))}", err=True)
    if proc.returncode != 0:
        raise UserError(f"--engine: {cmd!r} exited with {proc.returncode}", exit_code=proc.returncode)
    return 0
