"""The command line as a whole: help without importing the verbs, -h and -q alike on every verb."""
import json
import pkgutil
import subprocess
import sys

import pytest
from conftest import sphtest_env

import sphtest.commands
from sphtest import cli
from sphtest.commands import SHORT_HELP


def run_cli(args, capsys):
    """Run ``sphtest ARGS`` in-process; returns (exit code, stdout, stderr)."""
    with pytest.raises(SystemExit) as stop:
        cli.main([str(a) for a in args])
    out, err = capsys.readouterr()
    return stop.value.code, out, err


def _verb_modules():
    return sorted(m.name for m in pkgutil.iter_modules(sphtest.commands.__path__) if not m.name.startswith("_"))


def test_every_verb_module_is_listed_with_its_short_help():
    assert sorted(SHORT_HELP) == _verb_modules()
    for verb in SHORT_HELP:
        command = cli.cli.get_command(None, verb)
        assert command.name == verb and command.get_short_help_str(limit=200) == SHORT_HELP[verb]


def test_help_lists_the_verbs_without_importing_them():
    probe = ("import sys\nfrom sphtest import cli\ntry:\n    cli.main(['--help'])\nexcept SystemExit:\n    pass\n"
             "heavy = [m for m in sys.modules if m.startswith('sphtest.commands.') or m.split('.')[0] in "
             "('numpy', 'scipy', 'matplotlib', 'sphtest._engine')]\nprint('IMPORTED', sorted(heavy))\n")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, env=sphtest_env(), timeout=60)
    assert done.returncode == 0, done.stderr
    for verb, text in SHORT_HELP.items():
        assert verb in done.stdout and text.split()[0] in done.stdout
    assert "IMPORTED []" in done.stdout


@pytest.mark.parametrize("verb", ["check", "run"])
def test_dash_h_before_the_file_is_help(verb, capsys):
    code, out, err = run_cli([verb, "-h"], capsys)
    assert code == 0 and out.startswith(f"Usage: sphtest {verb}") and err == ""


def test_dash_h_after_the_file_is_pkdgrav3s_hubble_flag(tmp_path, capsys):
    path = tmp_path / "new.par"
    path.write_text("from PKDGRAV import HYDRO_MODEL\nhydro_model = HYDRO_MODEL.SPH\ndPeriod = [1, 1, 1]\n"
                    "bDoGravity = 0\nachInFile = 'ic.tipsy'\n", "utf-8")
    code, out, err = run_cli(["check", path, "-h", "0.7", "--json"], capsys)
    assert code == 0, err
    doc = json.loads(out)
    assert doc["parameters"]["h"] == 0.7 and doc["sources"]["h"] == "command line"


def test_every_verb_that_reports_progress_takes_dash_q():
    for verb in ("relax", "ic", "run", "compare", "suite", "sweep"):
        command = cli.cli.get_command(None, verb)
        quiet = [p for p in command.params if p.name == "quiet"]
        assert quiet and set(quiet[0].opts) == {"-q", "--quiet"}, verb


def test_suite_list_names_every_built_in_suite(capsys):
    code, out, _ = run_cli(["suite", "--list"], capsys)
    names = [line.split()[0] for line in out.splitlines()]
    assert code == 0 and set(names) == {"smoke", "convergence", "thesis", "stability"}
    assert all(len(line.split()) > 3 for line in out.splitlines())  # each with its description
