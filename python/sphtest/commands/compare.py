"""``sphtest compare``: score snapshots against the exact solution of their IC's scene."""
from __future__ import annotations

import functools
import json
import math
import subprocess
import time as wallclock
from pathlib import Path

import click

from .. import __version__, problems
from ..io import scene as scenes, snapshots
from ..scoring import score
from ..scoring.bounds import bounds_for, preset_bounds
from ..scoring.judge import judge
from ..scoring.snapshot import OutsideValidity
from ..io.atomic import write_text
from ..engine.parameters import KERNEL_NAMES
from ..errors import UserError
from ..io.jsonsafe import plain
from . import SHORT_HELP

# Parameters worth carrying into a record (pkdgrav3 names; sphtest's own when set).
_RECORDED_PARAMETERS = ("iKernelType", "nSmooth", "dConstAlpha", "dConstBeta", "dConstGamma", "dDelta", "nSteps",
                        "dEtaCourant", "dEta", "bGasIsentropic", "dMeanMolWeight", "dKpcUnit", "dMsolUnit",
                        "achInFile", "achOutName", "iSphDimension", "bSphCourantStep", "bSphAccelStep",
                        "bSphRungLimiter", "bSphBalsara", "dSphConductivity")
# pkdgrav3's .log has 14 columns: time z E T U Eth Lx Ly Lz Fx Fy Fz W seconds.
_PKDGRAV_LOG_COLUMNS = 14


def _parse_bound(text: str) -> tuple[str, float]:
    name, sep, value = text.partition("=")
    try:
        number = float(value)
    except ValueError:
        number = math.nan
    if not sep or not name.strip() or not math.isfinite(number) or number < 0:
        raise UserError(f"--max: {text!r} is not NAME=VALUE with a number >= 0; expected e.g. --max L1_rho=0.02")
    return name.strip(), number


@functools.lru_cache(maxsize=1)
def _git_revision() -> str | None:
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(["git", "-C", str(here), "rev-parse", "--short=12", "HEAD"], capture_output=True,
                             text=True, timeout=5, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


def _steps_wall_time(path: Path, until: float) -> float | None:
    """Sum of ``wall_seconds`` over the ``.steps.jsonl`` records up to time ``until``."""
    total, seen = 0.0, False
    for line in path.read_text(encoding="utf-8", errors="replace").splitlines():
        try:
            rec = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(rec, dict) and "wall_seconds" in rec and rec.get("time", -math.inf) <= until * (1 + 1e-9) + 1e-12:
            total += float(rec["wall_seconds"])
            seen = True
    return total if seen else None


def _pkdgrav_log_wall_time(path: Path, until: float) -> tuple[bool, float | None]:
    """(is a pkdgrav3 log, sum of its seconds column up to time ``until``)."""
    is_pkdgrav, total = False, 0.0
    for line in path.read_text(encoding="utf-8", errors="replace").splitlines():
        cols = line.split()
        if len(cols) != _PKDGRAV_LOG_COLUMNS or line.lstrip().startswith("#"):
            continue
        try:
            values = [float(c) for c in cols]
        except ValueError:
            continue
        is_pkdgrav = True
        if values[0] <= until * (1 + 1e-9) + 1e-12:
            total += values[-1]
    return is_pkdgrav, (total if is_pkdgrav else None)


def run_info(snapshot_path: Path, header_time: float) -> dict:
    """Which code wrote the run and its wall time so far, from ``<run>.steps.jsonl`` / ``<run>.log``."""
    run = scenes.run_name(snapshot_path)
    folder = snapshot_path.parent
    steps, log = folder / f"{run}.steps.jsonl", folder / f"{run}.log"
    info = {"code": "unknown", "wall_seconds": None, "log": None}
    record = folder / f"{run}.run.json"  # another code run by `sphtest run --code`
    if record.is_file():
        try:
            data = json.loads(record.read_text())
            info.update(code=str(data["code"]), log=str(record), wall_seconds=(data.get("cost") or {}).get("seconds"))
            return info
        except (OSError, ValueError, KeyError, TypeError):
            pass
    if steps.is_file():
        info.update(code="sphtest", log=str(steps), wall_seconds=_steps_wall_time(steps, header_time))
    elif log.is_file():
        is_pkdgrav, wall = _pkdgrav_log_wall_time(log, header_time)
        text = log.read_text(encoding="utf-8", errors="replace")[:4096]
        code = "sphtest" if "sphtest" in text else ("pkdgrav3" if is_pkdgrav else "unknown")
        info.update(code=code, log=str(log), wall_seconds=wall)
    return info


def _find_par(snapshot_path: Path) -> Path | None:
    run = scenes.run_name(snapshot_path)
    named = snapshot_path.parent / f"{run}.par"
    if named.is_file():
        return named
    from ..io import params
    for candidate in sorted(snapshot_path.parent.glob("*.par")):
        try:
            if params.load(candidate, strict=False).get("achOutName") == run:
                return candidate
        except UserError:
            continue
    return None


def run_parameters(snapshot_path: Path) -> dict | None:
    """Kernel, nSmooth, alpha, beta... from the run's ``.par`` beside the snapshot, if readable."""
    par = _find_par(snapshot_path)
    if par is None:
        return None
    try:
        from ..io import params
        loaded = params.load(par, strict=False)
    except (ImportError, UserError) as err:
        return {"file": str(par), "error": str(err)}
    # Effective kernel/nSmooth/alpha/beta (defaults included); "values" only what the file set.
    explicit = loaded.explicit()
    values = {n: explicit[n] for n in _RECORDED_PARAMETERS if n in explicit}
    kernel = loaded.get("iKernelType")
    return plain({"file": str(par), "kernel": KERNEL_NAMES.get(int(kernel), kernel) if kernel is not None else None,
                       "nSmooth": loaded.get("nSmooth"), "alpha": loaded.get("dConstAlpha"),
                       "beta": loaded.get("dConstBeta"), "values": values})


def _format(value) -> str:
    if value is None:
        return "n/a"
    if isinstance(value, float) and value == int(value) and abs(value) < 1e6:
        return f"{int(value)}"
    return f"{value:.4g}"


def report_text(record: dict) -> str:
    """The human-readable table of one record."""
    sc = record["scene"]
    lines = [f"{record['snapshot']}: {sc['test']} {sc['dim']}D, t = {record['time']:.6g} since t0, "
             f"N = {record['n_particles']}, preset {record['preset']}, code {record['code']}"]
    if sc["test"] == "sod" and record["details"].get("h_left"):
        d = record["details"]
        h_right = f", shock in h_R = {d['h_right']:.4g}" if d.get("h_right") else ""
        lines.append(f"  positions in units of h_L = {d['h_left']:.4g} (from {d['h_left_from']}){h_right}; "
                     f"window {d['window']}")
    if record.get("resolution"):
        lines.append("  resolution: " + resolution_text(record["resolution"], sc["test"]) + " (preset bounds scale with it)")
    lines.append(f"  {'metric':<24}{'value':>12}{'max |value|':>14}  status")
    failed = {f["metric"]: f for f in record["failures"]}
    skipped = {f["metric"] for f in record.get("not_judged", [])}
    for name, value in record["metrics"].items():
        bound = record["bounds"].get(name)
        status = "" if bound is None else ("FAIL" if name in failed else ("not judged" if name in skipped else "ok"))
        lines.append(f"  {name:<24}{_format(value):>12}{_format(bound) if bound is not None else '':>14}  {status}")
    if record["verdict"] == "pass":
        lines.append("  verdict: PASS")
    else:
        lines.append("  verdict: FAIL")
        for f in record["failures"]:
            lines.append("    " + failure_line(f))
    if skipped:
        lines.append("  not judged (not measurable at this resolution, not a failure):")
        for f in record["not_judged"]:
            lines.append(f"    {f['metric']}: {f['reason']}")
    return "\n".join(lines)


def resolution_text(resolution: dict, test: str) -> str:
    """``compared window 200 h_L, star region 3.55 h_R`` from a score's resolution."""
    words = problems.get(test).resolution_words
    return ", ".join(words.get(k, k + " {:.4g}").format(v) for k, v in resolution.items() if v is not None)


def failure_line(failure: dict) -> str:
    """One line saying which metric failed and by how much."""
    if failure["value"] is None:
        why = f": {failure['reason']}" if failure.get("reason") else ""
        return f"{failure['metric']}: could not be measured (bound {failure['max']:g}){why}"
    excess = failure["by"]
    rel = f", {100 * excess / failure['max']:.0f}% over" if failure["max"] > 0 else ""
    return (f"{failure['metric']} = {failure['value']:.4g}: |value| exceeds {failure['max']:g} "
            f"by {excess:.3g}{rel}")


def _figure_info(record: dict) -> dict:
    params = record.get("parameters") or {}
    return {"snapshot": Path(record["snapshot"]).name, "code": record["code"],
            "scheme": "SPH (grad-h, Monaghan AV)" if record["code"] == "sphtest" else record["code"],
            "kernel": params.get("kernel"), "nSmooth": params.get("nSmooth"), "alpha": params.get("alpha"),
            "beta": params.get("beta"), "N": record["n_particles"], "time": record["time"],
            "preset": record["preset"]}


def compare_snapshot(path: Path, scene: dict, preset: str | None, overrides: dict) -> tuple[dict, object]:
    """Score one snapshot: (JSON record, score.Score)."""
    started = wallclock.perf_counter()
    snap = snapshots.read(path, scene)
    here = scenes.scene_for_snapshot(snap, scene, path)
    if here["elapsed"] <= 0:
        raise OutsideValidity(f"{path}: at the scene's start time t0; nothing to compare yet")
    known = score.metrics_of(here["test"])
    for name in overrides:
        if name not in known:
            raise UserError(f"--max: {name!r} is not a metric of a {here['test']} scene; "
                            f"expected one of {', '.join(known)}")
    result = score.score_snapshot(snap, here)
    resolution = result.details.get("resolution")
    preset_name, bounds = bounds_for(here, preset, overrides, resolution=resolution)
    # A bound on a metric this snapshot's resolution cannot measure is not judged (and said so).
    judged = judge(result.metrics, bounds, result.details.get("unmeasurable"))
    run = run_info(path, snap.time)
    record = plain({
        "snapshot": str(path),
        "scene": {"test": here["test"], "dim": here["dim"], "gamma": here["gamma"], "preset": here.get("preset"),
                  "sidecar": here.get("sidecar")},
        "time": here["elapsed"], "header_time": snap.time, "n_particles": snap.n_gas,
        "preset": preset_name, "metrics": result.metrics, "bounds": bounds, "verdict": judged.verdict,
        "failed": judged.failed, "failures": judged.failures,
        "resolution": resolution, "not_judged": judged.not_judged,
        "code": run["code"], "parameters": run_parameters(path),
        "provenance": {"sphtest_version": __version__, "git_revision": _git_revision(),
                       "n_particles": snap.n_gas, "run_wall_seconds": run["wall_seconds"], "run_log": run["log"],
                       "compare_seconds": wallclock.perf_counter() - started},
        "details": result.details,
    })
    return record, result


def _scenes(snapshots, sidecar):
    """(snapshot, its scene) for each snapshot: the given sidecar's, or the one found beside each (read once)."""
    fixed_scene = scenes.load_scene(sidecar) if sidecar else None
    loaded: dict = {}
    for path in snapshots:
        if fixed_scene is not None:
            yield path, fixed_scene
            continue
        found = scenes.find_sidecar(path)
        if found not in loaded:
            loaded[found] = scenes.load_scene(found)
        yield path, loaded[found]


def _compare_all(snapshots, sidecar, preset, overrides, quiet, to_stderr) -> tuple[list, list]:
    """Records and scores of every snapshot that can be compared; each reported as it is scored."""
    records, results = [], []
    for path, scene in _scenes(snapshots, sidecar):
        try:
            record, result = compare_snapshot(path, scene, preset, overrides)
        except OutsideValidity as err:
            click.echo(f"sphtest compare: skipped {err}", err=True)
            continue
        records.append(record)
        results.append(result)
        if not quiet:
            click.echo(report_text(record) + "\n", err=to_stderr)
        elif record["verdict"] == "fail":
            for failure in record["failures"]:
                click.echo(f"{path}: FAIL {failure_line(failure)}", err=to_stderr)
    if not records:
        raise UserError(f"{snapshots[0]}: no snapshot could be compared (all at t0 or outside the exact "
                        "solution's validity); expected snapshots taken after t0")
    return records, results


def _figures(records: list, results: list, plot_dir: Path) -> None:
    from ..scoring import plots

    for record, result in zip(records, results):
        if result.profile:  # a snapshot with bad fields has no profile to draw
            plots.snapshot_figure(result, plot_dir / f"{Path(record['snapshot']).name}.png",
                                  _figure_info(record), record["verdict"])
    if len(records) > 1:
        run = scenes.run_name(records[0]["snapshot"])
        plots.time_series_figure(records, plot_dir / f"{run}.metrics.png")


@click.command("compare", short_help=SHORT_HELP["compare"])
@click.argument("snapshots", nargs=-1, required=True, type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option("--ic", "sidecar", type=click.Path(exists=True, dir_okay=False, path_type=Path), default=None,
              help="The IC's sidecar <prefix>.json. Default: <run>.json beside each snapshot (run = the name "
                   "before .NNNNN), else the only sphtest sidecar in its folder.")
@click.option("--json", "json_out", metavar="FILE|-", default=None,
              help="Write one JSON record per snapshot (a list) to FILE, or to stdout with '-' (the table "
                   "then goes to stderr).")
@click.option("--max", "maxima", multiple=True, metavar="NAME=VALUE",
              help="Bound |metric| <= VALUE, over the preset's own bound or as a new one. Repeatable.")
@click.option("--plot", "plot_dir", type=click.Path(file_okay=False, path_type=Path), default=None, metavar="DIR",
              help="Write figures into DIR: one per snapshot, plus metrics against time for several.")
@click.option("--preset", default=None,
              help=f"Bounds preset: {', '.join(preset_bounds())}. Default: the sidecar's preset, "
                   "else <test>-<dim>d.")
@click.option("--quiet", "-q", is_flag=True, help="Print only failures (no tables).")
def command(snapshots, sidecar, json_out, maxima, plot_dir, preset, quiet):
    """Score SNAPSHOT... (Tipsy, SWIFT or Gadget-style HDF5, recognised by content) against the exact
    solution of their scene: Sod (exact Riemann solution in the tube's valid window) or Sedov
    (Sedov-Taylor blast). Time = header time - the scene's t0 (code units); temperatures (K) are
    turned into u and P with the sidecar's units, gamma and mean molecular weight.

    Prints a table of metrics and bounds per snapshot. The preset's bounds scale with the
    snapshot's resolution (Sod: the compared window in h_L and the star region in h_R; Sedov:
    the blast radius in h0), calibrated on sphtest's own healthy runs (see sphtest.scoring.bounds). A
    metric the resolution cannot resolve yet (e.g. a shock width before a post-shock plateau
    forms) is reported as not judged, with the reason, instead of failing, whether its bound is
    the preset's or one given with --max.
    Exit status 0 when every judged metric is within its bound, 1 when one is not (the report
    names it and by how much), 2 on bad input. Snapshots at t0 or after the Sod tube's waves
    meet are skipped with a note.
    """
    overrides = dict(_parse_bound(text) for text in maxima)
    if preset is not None and preset not in preset_bounds():
        raise UserError(f"--preset: {preset!r} is not a known preset; expected one of {', '.join(preset_bounds())}")
    to_stderr = json_out == "-"
    records, results = _compare_all(snapshots, sidecar, preset, overrides, quiet, to_stderr)
    if json_out is not None:
        text = json.dumps(records, indent=1) + "\n"
        if json_out == "-":
            click.echo(text, nl=False)
        else:
            write_text(json_out, text)
    if plot_dir is not None:
        _figures(records, results, plot_dir)
    failed = [r for r in records if r["verdict"] == "fail"]
    if failed:
        if not quiet:
            click.echo(f"sphtest compare: {len(failed)} of {len(records)} snapshots failed", err=True)
        click.get_current_context().exit(1)
