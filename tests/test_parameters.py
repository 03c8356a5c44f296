"""The one parameter table: the engine's settings, the binding, check's listing and the README come from it."""
import dataclasses
import re

import pytest
from conftest import REPO

from sphtest import _engine
from sphtest.engine import EngineConfig, parameters
from sphtest.io import params


def test_readme_holds_the_generated_table_of_sphtests_parameters():
    text = (REPO / "README.md").read_text()
    assert parameters.markdown_table() in text, (
        "README's table of sphtest's parameters differs from the table; print it with "
        "python -c 'from sphtest.engine.parameters import markdown_table; print(markdown_table())'")
    named = set(re.findall(r"^\| `(\w+)` \|", text, flags=re.M))
    assert {s.parameter for s in parameters.sphtest_parameters()} <= named


def test_the_compiled_binding_matches_the_table_and_a_mismatch_names_the_setting():
    parameters.check_binding(_engine.Config)
    assert parameters.binding_fields(_engine.Config) == {s.field for s in parameters.ENGINE}

    class Missing:
        pass
    for s in parameters.ENGINE:
        if s.field != "density_tol":
            setattr(Missing, s.field, property(lambda self: 0))
    with pytest.raises(RuntimeError, match="no setting 'density_tol' \\(parameter dSphDensityTol\\)"):
        parameters.check_binding(Missing)

    class Extra(Missing):
        density_tol = property(lambda self: 0)
        new_switch = property(lambda self: 0)
    with pytest.raises(RuntimeError, match="Config.new_switch has no row"):
        parameters.check_binding(Extra)


def _changed(value):
    if isinstance(value, bool):
        return not value
    if isinstance(value, tuple):
        return tuple(v + 0.5 for v in value)
    return value + 1 if isinstance(value, int) else value * 0.5 + 0.25


def test_python_sets_every_engine_setting_so_no_cpp_default_decides():
    defaults = EngineConfig()
    changed = EngineConfig(**{k: _changed(v) for k, v in dataclasses.asdict(defaults).items()})
    native, fresh = changed.to_native(), _engine.Config()
    for s in parameters.ENGINE:
        want = getattr(changed, s.field)
        got = getattr(native, s.field)
        assert (tuple(got) if s.field == "box" else got) == pytest.approx(want), s.field
        assert got != getattr(fresh, s.field), f"{s.field}: the changed value did not reach the engine"


def test_a_parameter_file_at_its_defaults_gives_the_engines_defaults():
    from_file = EngineConfig.from_params(params.defaults(parameters.DIALECT))
    assert from_file == EngineConfig()
    # One source: sphtest's own parameters are the table's, with its defaults and checks.
    assert {n: p.default for n, p in params.SPHTEST_PARAMETERS.items()} == {
        s.parameter: s.default for s in parameters.sphtest_parameters()}
    with pytest.raises(Exception, match="dSphDensityTol' must be a tolerance in \\(0, 1\\)"):
        params.loads("dSphDensityTol = 2\n")


def test_check_lists_every_parameter_a_run_reads_even_at_its_defaults(tmp_path, capsys):
    from sphtest.cli import main

    path = tmp_path / "a.par"
    path.write_text("achInFile = 'ic.tipsy'\n")
    with pytest.raises(SystemExit) as done:
        main(["check", str(path)])
    out = capsys.readouterr().out
    assert done.value.code == 0
    shown = {line.split()[0] for line in out.splitlines()[2:] if line.startswith("  ") and not line.startswith("  (")}
    expected = {n for n in parameters.listed_parameters() if n in params.defaults("2023")}
    assert expected <= shown and "dSphDensityTol" in shown and "dBallSizeLimit" in shown


# -- domains: what a run can use, refused alike by `check` and `run` -----------------------------

def test_every_numeric_parameter_a_run_reads_has_a_domain_holding_its_default():
    for s in parameters.TABLE:
        enum = any(params.dialect_table(d).specs.get(s.parameter, None) is not None
                   and params.dialect_table(d).specs[s.parameter].kind == "enum" for d in params.DIALECTS)
        if s.parameter is None or s.kind not in ("int", "float", "str") or enum:
            continue  # bools take any value; an enum's members are its domain
        assert s.valid is not None and s.expected, f"{s.parameter}: no domain"
        for dialect in params.DIALECTS:
            value = params.defaults(dialect).get(s.parameter)
            for item in value if isinstance(value, list) else [value]:
                assert item is None or s.valid(item), (s.parameter, dialect, item)


BAD_VALUES = [
    ("dEtaCourant = 0", "dEtaCourant", "a Courant factor in (0, 1]", "0.0"),
    ("dEtaCourant = math.inf", "dEtaCourant", "a Courant factor in (0, 1]", "inf"),
    ("dEta = math.nan", "dEta", "an acceleration-criterion factor in (0, 1]", "nan"),
    ("dDelta = math.nan", "dDelta", "a base step >= 0 (finite)", "nan"),
    ("dDelta = -0.01", "dDelta", "a base step >= 0 (finite)", "-0.01"),
    ("dVelocityDamper = -0.5", "dVelocityDamper", "a damping rate >= 0 (finite)", "-0.5"),
    ("nSmooth = 0", "nSmooth", "a neighbour number from 1 to 100000", "0"),
    ("dConstGamma = 1", "dConstGamma", "an adiabatic index > 1 (finite)", "1.0"),
    ("iKernelType = 7", "iKernelType", "0 (M4 cubic spline), 1, 2 or 3 (Wendland C2, C4, C6)", "7"),
    ("dConstAlpha = -1", "dConstAlpha", "a viscosity coefficient >= 0 (finite)", "-1.0"),
    ("dConstBeta = math.inf", "dConstBeta", "a viscosity coefficient >= 0 (finite)", "inf"),
    ("iMaxRung = -1", "iMaxRung", "a rung from 0 to 63", "-1"),
    ("dKpcUnit = 0", "dKpcUnit", "a length unit > 0 (finite)", "0.0"),
    ("dxPeriod = math.nan", "dxPeriod", "a box length (0: not periodic along that axis) >= 0 (finite)", "nan"),
    ("nSteps = -5", "nSteps", "a number of base steps from 0 to", "-5"),
    ("iOutInterval = -1", "iOutInterval", "an interval in base steps (0: never) from 0 to", "-1"),
    ("dSphConductivity = math.inf", "dSphConductivity", "a coefficient >= 0 (finite)", "inf"),
    ("dBallSizeLimit = 0", "dBallSizeLimit", "a length > 0 (math.inf: no limit)", "0.0"),
    ("dMeanMolWeight = -1", "dMeanMolWeight", "a mean molecular weight > 0 (finite)", "-1.0"),
    ("achOutName = ''", "achOutName", "a name (not empty) without NUL bytes", "''"),
    ("achOutName = 'a\\0b'", "achOutName", "a name (not empty) without NUL bytes", "'a\\x00b'"),
]


@pytest.mark.parametrize("line, name, expected, shown", BAD_VALUES, ids=[b[0] for b in BAD_VALUES])
def test_a_value_outside_its_domain_is_refused_by_check_and_run_alike(tmp_path, monkeypatch, capsys, line, name,
                                                                      expected, shown):
    from conftest import one_line_error
    from test_run import sod_1d

    monkeypatch.chdir(tmp_path)
    par = sod_1d(tmp_path)
    text = par.read_text()
    par.write_text(text + ("import math\n" if "math." in line else "") + line + "\n")
    lineno = len(par.read_text().splitlines())
    message = f"sphtest: error: {par}:{lineno}: parameter '{name}' must be {expected}"
    for verb in ("check", "run"):
        got = one_line_error(capsys, [verb, str(par)])
        assert got.startswith(message) and got.endswith(f"; got {shown}"), (verb, got)
    # from the command line too, with the place named so
    value = line.split("=", 1)[1].strip()
    got = one_line_error(capsys, ["check", str(sod_1d(tmp_path)), "--set", f"{name}={value}"])
    assert got.startswith("sphtest: error: command line") and f"parameter '{name}' must be {expected}" in got
    assert not list(tmp_path.glob("sod1d.0*"))
