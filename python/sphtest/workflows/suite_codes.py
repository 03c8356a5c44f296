"""A suite case on another code (`sphtest suite NAME --code swift`): the run's arguments and budget,
and its run record turned into the case's verdict, code columns and cost.

A case the code cannot run (a 1D scene on a 3D-only build, a glass case) is
``not applicable`` with the reason, not a failure; a run stopped by its budget or
the no-progress watch is a ``hang``, one that exits non-zero a ``crash``: both fail
the case with the code's last lines and neither stops the suite.
"""
from __future__ import annotations

import json
from pathlib import Path

NOT_APPLICABLE = "not applicable"


class RunEnded(Exception):
    """The case's chain stops here with its verdict set (not applicable, hang, crash): not an error."""
VERDICTS = {"hang": "hang", "crash": "crash", "not_applicable": NOT_APPLICABLE}
# The budget of a case run on another code: the built-in engine's run of the same case times the
# code's typical slowdown times this margin, and never below the floor.
BUDGET_MARGIN = 10.0
MIN_BUDGET_SECONDS = 120.0


def is_external(options) -> bool:
    from .. import codes

    return not codes.is_builtin(getattr(options, "code", None))


def not_applicable(record: dict, reason: str) -> None:
    """End the case as not applicable (raises RunEnded)."""
    record["verdict"], record["reason"] = NOT_APPLICABLE, reason
    raise RunEnded(reason)


def reference_seconds(folder) -> dict:
    """``{case: run wall seconds}`` of a built-in engine's results folder: its summary.json, or a
    stability suite's stability.json (a case's longest variant)."""
    folder = Path(folder)
    try:
        summary = json.loads((folder / "summary.json").read_text())
    except (OSError, ValueError):
        return _stability_seconds(folder)
    out = {}
    for rec in summary.get("cases", []):
        seconds = (rec.get("cost") or {}).get("wall_seconds")
        if _builtin(rec) and isinstance(seconds, (int, float)):
            out[rec["case"]] = float(seconds)
    return out


def _builtin(rec: dict) -> bool:
    from .. import codes

    return codes.is_builtin((rec.get("code") or {}).get("name"))


def _stability_seconds(folder: Path) -> dict:
    try:
        records = json.loads((folder / "stability.json").read_text())
    except (OSError, ValueError):
        return {}
    out = {}
    for rec in records if isinstance(records, list) else []:
        seconds = rec.get("seconds") if isinstance(rec, dict) else None
        if _builtin(rec) and rec.get("observed") != NOT_APPLICABLE and isinstance(seconds, (int, float)):
            out[rec["case"]] = max(out.get(rec["case"], 0.0), float(seconds))
    return out


def budget(options, case_name: str) -> float | None:
    """``--budget`` if given, else the reference run's seconds x the code's slowdown x the margin."""
    if options.budget:
        return float(options.budget)
    seconds = options.reference.get(case_name)
    if seconds is None:
        return None
    from .. import codes

    return max(MIN_BUDGET_SECONDS, BUDGET_MARGIN * codes.get(options.code).DRIVER.slowdown * seconds)


def run_arguments(options, case_name: str, threads) -> list:
    """`sphtest run` options for the case on ``options.code``."""
    args = ["--code", options.code, "--threads", threads]
    for path in options.code_paths:
        args += ["--code-path", path]
    limit = budget(options, case_name)
    if limit:
        args += ["--budget", f"{limit:.0f}"]
    if options.stall:
        args += ["--stall", f"{options.stall:g}"]
    for item in options.code_options:
        args += ["--code-option", item]
    return args


def code_columns(run_record: dict | None, name: str = "sphtest", external: bool = False) -> dict:
    """What ran: name, version, build options (the results table's code columns)."""
    if run_record is None and external:  # it did not come to a run: nothing is known of its binary
        return {"name": name, "version": None, "build": {}, "binary": None}
    if run_record is None:
        from ..codes import builtin

        info = builtin.describe()
        return {"name": info["code"], "version": info["version"], "build": info["build"], "binary": None}
    return {"name": run_record.get("code"), "version": run_record.get("version"),
            "build": run_record.get("build") or {}, "binary": run_record.get("binary"),
            "unmapped": run_record.get("unmapped", [])}


def apply_outcome(record: dict, run_record: dict) -> None:
    """A run that did not end well sets the case's verdict, reason and last lines, and ends it (RunEnded)."""
    status = run_record.get("status")
    if status == "ok":
        return
    record["verdict"] = VERDICTS.get(status, "error")
    record["reason"] = run_record.get("reason", "")
    record["last_lines"] = run_record.get("last_lines", [])
    raise RunEnded(record["reason"])


def cost_columns(run_record: dict) -> dict:
    """The run's cost by the code's own logs, in the suite's cost columns."""
    cost = run_record.get("cost") or {}
    return {"wall_seconds": run_record.get("wall_seconds"), "cpu_seconds": run_record.get("cpu_seconds"),
            "particle_steps": cost.get("particle_updates"), "engine_seconds": cost.get("seconds"),
            "steps": cost.get("steps"), "seconds_per_update": cost.get("seconds_per_update"),
            "density_interactions": None, "force_interactions": None, "neighbour_interactions": None}


def seconds_per_update(cost: dict) -> float | None:
    seconds, updates = cost.get("engine_seconds"), cost.get("particle_steps")
    if isinstance(seconds, (int, float)) and isinstance(updates, (int, float)) and updates > 0:
        return seconds / updates
    return None
