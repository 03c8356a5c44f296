"""``sphtest check``: validate a pkdgrav3 parameter file and show what a run would use."""
from __future__ import annotations

import json
import math

import click

from ..engine.parameters import listed_parameters
from ..io import params as parameters
from ..errors import UserError
from ..io.safe_eval import Symbol
from . import SHORT_HELP, help_if_first_is_h

# Shown even at their defaults: every parameter a sphtest run reads (the parameter table).
_SPH_DEFAULTS = set(listed_parameters())


def _json_value(value):
    if isinstance(value, Symbol):
        return int(value)
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)          # strict JSON has no inf/nan
    if isinstance(value, list):
        return [_json_value(v) for v in value]
    return value


def _shown(value) -> str:
    if isinstance(value, str):
        return repr(value)
    return repr(value) if not isinstance(value, bool) else str(value)


@click.command(
    "check", short_help=SHORT_HELP["check"],
    context_settings={"ignore_unknown_options": True, "allow_extra_args": True,
                      "allow_interspersed_args": True, "help_option_names": ["--help"]},
)
@click.argument("par_file", metavar="FILE.par", type=click.Path(dir_okay=False))
@click.argument("overrides", nargs=-1, type=click.UNPROCESSED, metavar="[OVERRIDES]...")
@click.option("--dialect", type=click.Choice(sorted(parameters.DIALECTS)), default=None,
              help="pkdgrav3 parameter dialect: 2023 (bDoGas, bNewSPH, dxPeriod) or 3.3 "
                   "(hydro_model, list dPeriod). Default: recognised from the names used.")
@click.option("--set", "settings", multiple=True, metavar="NAME=VALUE",
              help="Override a parameter (value read as a Python literal, else as text). Repeatable.")
@click.option("--json", "as_json", is_flag=True,
              help="Print one JSON object {dialect, parameters, sources, warnings} instead of a table.")
@click.option("--all", "show_all", is_flag=True, help="List every parameter, also those at their defaults.")
def command(par_file, overrides, dialect, settings, as_json, show_all):
    """Validate FILE.par as pkdgrav3 reads it (without executing it) and print the
    effective parameters, where each came from, the dialect and any warnings.

    OVERRIDES are pkdgrav3's command-line flags, which beat the file: `-n 0` or `-n0`
    (nSteps), `-o NAME` (achOutName), `+GasIsentropic` / `-GasIsentropic` (a bool on /
    off); the flags are the `flag=` entries of pkdgrav3's parameters.toml.

    Exit status 0 if the file is valid, 2 if not (the message names FILE:LINE).
    Gravity (bDoGravity = 1, pkdgrav3's default) is valid for pkdgrav3 but not for
    sphtest's built-in engine: check reports it as a warning; `run` refuses it.
    """
    help_if_first_is_h(par_file)
    tokens = list(overrides)
    for setting in settings:
        tokens += ["--set", setting]
    result = parameters.load(par_file, dialect=dialect, overrides=tokens)
    warnings = list(result.warnings)
    try:
        parameters.check_for_builtin_engine(result)
    except UserError as err:
        warnings.append(f"{err} (pkdgrav3 can run it; sphtest's built-in engine cannot)")
    if as_json:
        click.echo(json.dumps({
            "dialect": result.dialect,
            "parameters": {n: _json_value(v) for n, v in result.values.items()},
            "sources": dict(result.sources),
            "warnings": warnings,
        }, indent=1))
        return 0
    rows = [(n, _shown(v), result.sources[n] + (f" (line {result.lines[n]})" if n in result.lines and result.sources[n] == "file" else ""))
            for n, v in result.values.items()
            if show_all or result.sources[n] != "default" or n in _SPH_DEFAULTS]
    hidden = len(result.values) - len(rows)
    click.echo(f"{par_file}: valid pkdgrav3 {result.dialect} parameter file"
               + (" (sphtest-only)" if result.is_sphtest_only() else ""))
    width = max(len(r[0]) for r in rows)
    value_width = min(48, max(len(r[1]) for r in rows))
    click.echo(f"  {'parameter':<{width}}  {'value':<{value_width}}  source")
    for name, value, source in rows:
        click.echo(f"  {name:<{width}}  {value:<{value_width}}  {source}")
    if hidden:
        click.echo(f"  ({hidden} other parameters at their defaults; --all lists them)")
    for warning in warnings:
        click.echo(f"warning: {warning}")
    return 0
