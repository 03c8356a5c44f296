"""`sphtest suite NAME|FILE.toml`: run a suite's cases end to end and judge them against their bounds."""
from __future__ import annotations

import json
import sys
from pathlib import Path

import click

from ..errors import UserError
from ..io.atomic import write_text
from ..io.cache import root as cache_root
from ..progress import Progress
from . import SHORT_HELP


def _parse_max(items) -> dict:
    out = {}
    for text in items:
        name, sep, value = text.partition("=")
        try:
            number = float(value)
        except ValueError:
            number = -1.0
        if not sep or not name.strip() or not number >= 0:
            raise UserError(f"--max: {text!r} is not NAME=VALUE with a number >= 0; expected e.g. --max L1_rho=0.02")
        out[name.strip()] = number
    return out


@click.command("suite", short_help=SHORT_HELP["suite"])
@click.argument("name", metavar="NAME|FILE.toml", required=False)
@click.option("-o", "--output", "out_dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Results folder [default: sphtest-results/<suite>].")
@click.option("--case", "cases", multiple=True, metavar="NAME",
              help="Run only this case (or ladder); repeatable.")
@click.option("--max", "maxes", multiple=True, metavar="NAME=VALUE",
              help="Bound |metric| <= VALUE in every case (over the suite's bound); repeatable.")
@click.option("--engine", default=None, metavar="'CMD {par}'",
              help="Run the cases on another code: passed to `sphtest run --engine`.")
@click.option("--code", default="builtin", show_default=True, metavar="NAME",
              help="Run every case on this code: builtin, pkdgrav3, swift, pysph (see `sphtest codes`).")
@click.option("--code-path", "code_paths", multiple=True, metavar="BIN",
              help="The code's binary or a folder of binaries (repeatable) [default: $SPHTEST_<CODE>, config, PATH].")
@click.option("--budget", type=float, default=None, metavar="SECONDS",
              help="Wall-clock budget of each case's run on another code [default: the built-in engine's run of "
                   "the case (from --reference) x the code's typical slowdown x 10, at least 120 s].")
@click.option("--stall", type=float, default=300.0, show_default=True, metavar="SECONDS",
              help="Stop another code's run as a hang after this long without new output, log line or snapshot.")
@click.option("--code-option", "code_options", multiple=True, metavar="NAME=VALUE",
              help="A driver's own option for every case (repeatable), e.g. pkdgrav3's softening=file.")
@click.option("--reference", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="A built-in engine's results folder of the same suite, for the budgets [default: "
                   "sphtest-results/<suite> beside the output when it exists].")
@click.option("--threads", type=int, default=None,
              help="Engine threads per case [default: the suite's, else all cores / --jobs; "
                   "jobs x threads cut to the cores unless both are given].")
@click.option("--jobs", type=int, default=None, help="Cases run at once [default: the suite's, else 1].")
@click.option("--cache", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="sphtest's cache of glasses and ICs, shared with `sphtest ic` [default: $SPHTEST_CACHE, "
                   "else $XDG_CACHE_HOME/sphtest, else ~/.cache/sphtest].")
@click.option("--list", "list_only", is_flag=True, help="List the built-in suites (or NAME's cases) and exit.")
@click.option("--quiet", "-q", is_flag=True,
              help="Only the summary table (for CI); else progress: the cases done, each running case's stage "
                   "and step, a bar with ETA on a terminal, a line every 30 s otherwise.")
@click.option("--json", "json_path", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Also write the case records (stability: case x variant) to this file.")
def command(name, out_dir, cases, maxes, engine, code, code_paths, budget, stall, code_options, reference,
            threads, jobs, cache, list_only, quiet, json_path):
    """Run the suite NAME (built in: smoke, convergence, thesis, stability) or FILE.toml end to end.

    A suite of kind `stability` (the built-in `stability`) is different: each case
    is a scene, method variants, a detector and the verdict it must give (the
    thesis's chapter 4 failures); it writes a case x variant matrix
    (stability.md/.csv/.json/.png, index.html) and fails when any observed verdict
    differs from the expected one.

    Every case runs relax -> ic -> check -> run -> compare (-> analytic) as sphtest
    subprocesses in its own folder <out>/<case>/ (stage logs in logs/), reusing
    glasses and ICs cached by their recipe. Prints a table (case, scene, N, bounded
    metrics against their bounds, verdict, wall and CPU seconds) and writes
    summary.json, results.csv (for `sphtest chart`), summary.txt and index.html
    (open it in a browser, no server needed).

    Exit status 0 when every bound holds, 1 when one fails, 3 when a stage failed
    (the case's verdict is then `error` with the stage's last stderr line).

    --code NAME runs every case on another SPH code (ICs and scoring stay sphtest's):
    a case the code cannot run is `not applicable` with the reason (not a failure); a
    run stopped by its --budget or --stall watch is a `hang`, a non-zero exit a
    `crash` (both fail the case, with the code's last lines; neither stops the suite).
    Results go to sphtest-results/<suite>-<code>; results.csv carries the code, its
    version and build options, and the cost by the code's own logs.
    On the stability suite a variant is `not applicable` when the code has no
    equivalent of a setting telling it from the case's other variants (the reason
    names it), and a case is judged only where a variant of each verdict ran.

    `sphtest suite smoke` takes about 3 minutes on 2 cores from an empty cache and
    needs nothing prepared.
    """
    from ..workflows import suite as suite_mod, suite_cases, suite_chain, suite_report

    if name is None:
        return _list_builtin_suites(list_only)
    suite = suite_cases.load_suite(name)
    if list_only:
        for case in suite.cases:
            click.echo(f"{case.name:24s} {case.description}")
        return 0
    code, external = _runnable_code(code, engine)
    out_dir = out_dir or Path("sphtest-results") / (f"{suite.name}-{code}" if external else suite.name)
    reference_seconds = _reference_seconds(reference, out_dir, suite.name) if external else {}
    options = suite_chain.ChainOptions(cache=str(cache_root(cache)),
                                       engine=engine, max_bounds=_parse_max(maxes), quiet=quiet, code=code,
                                       code_paths=tuple(str(p) for p in code_paths), budget=budget, stall=stall,
                                       reference=reference_seconds, code_options=tuple(code_options))
    with Progress(None, f"suite {suite.name}", "case", quiet=quiet) as watch:
        summary = suite_mod.run_suite(suite, out_dir, options, only=list(cases) or None, jobs=jobs, threads=threads,
                                      watch=watch)
    if json_path is not None:
        write_text(json_path, json.dumps(summary["cases"], indent=1, default=str) + "\n")
    click.echo(suite_report.summary_text(summary), nl=False)
    click.echo(f"suite {suite.name}: {summary['verdict'].upper()} in {summary['wall_seconds']:.1f} s; "
               f"{out_dir / 'index.html'}")
    sys.exit({"pass": 0, "fail": 1}.get(summary["verdict"], 3))


def _list_builtin_suites(list_only: bool) -> int:
    """`sphtest suite --list` without a NAME: the built-in suites; without --list, no NAME is an error."""
    from ..workflows.suite_cases import builtin_suites

    if not list_only:
        raise UserError("suite: no NAME; expected a built-in suite (sphtest suite --list) or FILE.toml")
    for key, desc in builtin_suites().items():
        click.echo(f"{key:12s} {desc}")
    return 0


def _runnable_code(code: str, engine: str | None) -> tuple[str, bool]:
    """(the code's canonical name, whether it is another code than the built-in engine); refused if it cannot run."""
    from .. import codes

    code = codes.canonical(code)
    driver = codes.get(code)  # an unknown name is refused before anything runs
    external = not codes.is_builtin(code)
    if external and not driver.DRIVER.runs:
        raise UserError(f"--code {code}: {driver.DRIVER.title} reads snapshots only; expected a code sphtest runs "
                        f"({', '.join(n for n in codes.names() if n != code)})")
    if engine and external:
        raise UserError(f"--engine and --code {code}: both name the code to run; expected one of them")
    return code, external


def _reference_seconds(reference: Path | None, out_dir: Path, suite_name: str) -> dict:
    """{case: the built-in engine's run seconds}, from --reference or the built-in results beside ``out_dir``."""
    from ..workflows import suite_codes

    reference_seconds = suite_codes.reference_seconds(reference or out_dir.parent / suite_name)
    if reference and not reference_seconds:
        raise UserError(f"--reference {reference}: no summary.json (or stability.json) of a built-in engine's "
                        f"run; expected the results folder of `sphtest suite {suite_name}`")
    return reference_seconds
