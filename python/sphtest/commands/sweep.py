"""`sphtest sweep SWEEP.toml`: run every point of a parameter grid, in parallel and resumable."""
from __future__ import annotations

import sys
from pathlib import Path

import click

from . import SHORT_HELP
from ..progress import Progress


@click.command("sweep", short_help=SHORT_HELP["sweep"])
@click.argument("sweep_file", metavar="SWEEP.toml", type=click.Path(dir_okay=False, path_type=Path))
@click.option("-o", "--output", "out_dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Results folder: one subfolder per point, results.csv [default: sphtest-results/sweep-<name>].")
@click.option("--jobs", type=int, default=None, help="Points run at once [default: cores / threads-per-job].")
@click.option("--threads-per-job", type=int, default=None,
              help="Engine threads of each point [default: the file's threads_per_job, else 1].")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="Run the points on a Dask cluster: tcp://HOST:PORT or a scheduler JSON file "
                   "(needs pip install 'sphtest[dask]'; the results folder must be on a shared file system).")
@click.option("--cache", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="sphtest's cache of glasses and ICs, shared with `sphtest ic` [default: $SPHTEST_CACHE, "
                   "else $XDG_CACHE_HOME/sphtest, else ~/.cache/sphtest].")
@click.option("--engine", default=None, metavar="'CMD {par}'", help="Run the points on another code.")
@click.option("--stage-timeout", type=click.FloatRange(min=0), default=None, metavar="SECONDS",
              help="Time limit of each stage of a point; a stage past it is killed and the point recorded "
                   "as an error [default: the file's stage_timeout, else 1800; 0: none].")
@click.option("--retry-errors", is_flag=True, help="Run again the points that finished with an error.")
@click.option("--list", "list_only", is_flag=True, help="List the points (and their folders) and exit.")
@click.option("--quiet", "-q", is_flag=True,
              help="No progress (points done, each running point's stage and step; a bar with ETA on a "
                   "terminal, a line every 30 s otherwise).")
def command(sweep_file, out_dir, jobs, threads_per_job, scheduler, cache, engine, stage_timeout, retry_errors,
            list_only, quiet):
    """Run the points of SWEEP.toml (a [base] case and a [grid] / [[point]] list of overrides).

    Each point is a suite case (ic -> check -> run -> compare) in its own folder
    OUT/<point>/, finished when its point.json is written. A rerun skips finished
    points of the same configuration (an edit of [base] or of a file it names runs
    them again), so a killed sweep continues where it stopped; a point that fails,
    or a stage past its time limit, is recorded with its error and the others go on. The table of every parameter,
    metric and cost (wall and CPU seconds of the run, particle-steps, neighbour
    interactions, peak memory) is OUT/results.csv (and results.parquet with pyarrow);
    chart it with `sphtest chart OUT`.

    Keys of [grid] and [[point]]: a run parameter by its pkdgrav3 name (nSmooth,
    iKernelType, dConstAlpha, bSphAccelStep, ...), ic.<option> (ic.resolution,
    ic.dim, ic.preset, ...), compare.<option>, bounds.<metric>, threads.
    Format and a worked example: configs/sweeps/README.md.

    Exit status 0 when every point finished without an error, 1 when some failed
    a bound, 3 when some errored.
    """
    from ..workflows import sweep as sweep_mod

    sweep = sweep_mod.load_sweep(sweep_file)
    if list_only:
        for point in sweep.points:
            click.echo(f"{point.name:40s} {point.overrides}")
        return 0
    out_dir = out_dir or Path("sphtest-results") / f"sweep-{sweep.name}"
    with Progress(None, f"sweep {sweep.name}", "point", quiet=quiet) as watch:
        records = sweep_mod.run_sweep(sweep, out_dir, jobs=jobs, threads_per_job=threads_per_job,
                                      scheduler=scheduler, cache=cache, retry_errors=retry_errors, progress=watch,
                                      engine=engine, stage_timeout=stage_timeout)
    verdicts = [r["verdict"] for r in records]
    counts = ", ".join(f"{verdicts.count(v)} {v}" for v in ("pass", "fail", "error") if verdicts.count(v))
    click.echo(f"sweep {sweep.name}: {len(records)} points ({counts}); table {out_dir / 'results.csv'}")
    sys.exit(3 if "error" in verdicts else 1 if "fail" in verdicts else 0)
