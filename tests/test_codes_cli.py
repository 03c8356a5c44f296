"""`sphtest codes` and the binaries' discovery: --code-path, SPHTEST_<CODE>, the config file, PATH."""
import json

import pytest

from sphtest import cli
from sphtest.codes import swift

from code_helpers import SWIFT_1D, SWIFT_3D_53, fake_code


def _codes(capsys, *args):
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["codes", *args])
    out = capsys.readouterr()
    return exit_info.value.code, out.out, out.err


def test_codes_lists_every_driver_with_the_binaries_and_build_options(tmp_path, monkeypatch, capsys):
    bins = tmp_path / "bins"
    fake_code(bins, "swift", "swift-1d", SWIFT_1D)
    fake_code(bins, "swift", "swift-3d", SWIFT_3D_53)
    fake_code(bins, "pkdgrav3")
    config = tmp_path / "codes.toml"
    config.write_text(f'[pysph]\npath = "{fake_code(tmp_path / "py", "pysph", "python")}"\n')
    monkeypatch.delenv("SPHTEST_PYSPH", raising=False)
    monkeypatch.setenv("SPHTEST_SWIFT", str(bins))
    monkeypatch.setenv("SPHTEST_PKDGRAV3", str(bins / "pkdgrav3"))
    monkeypatch.setenv("SPHTEST_CODES_CONFIG", str(config))
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    code, out, _ = _codes(capsys, "--json")
    assert code == 0
    found = {c["code"]: c for c in json.loads(out)["codes"]}
    assert list(found) == ["sphtest", "pkdgrav3", "swift", "pysph", "gadget"]
    swifts = found["swift"]["binaries"]
    assert [b["path"].rsplit("/", 1)[1] for b in swifts] == ["swift-1d", "swift-3d"]
    assert swifts[1]["build"]["dimension"] == 3 and swifts[1]["build"]["adiabatic_index"] == "5/3"
    assert swifts[1]["build"]["hydro"] == "minimal" and swifts[0]["source"] == "SPHTEST_SWIFT"
    assert found["pkdgrav3"]["binaries"][0]["version"] == "3.1.2"
    assert found["pysph"]["binaries"][0]["version"] == "1.0b2-fake"
    assert found["pysph"]["binaries"][0]["source"].startswith("config ")
    assert found["gadget"]["runs"] is False
    code, out, _ = _codes(capsys)
    assert "swift-3d [SPHTEST_SWIFT]: version 0.0-fake (fake); dimension=3, adiabatic_index=5/3, hydro=minimal" in out


def test_a_binary_that_does_not_answer_is_listed_with_its_problem(tmp_path, monkeypatch):
    bad = tmp_path / "swift"
    bad.write_text("#!/bin/sh\necho no greeting; exit 1\n")
    bad.chmod(0o755)
    monkeypatch.setenv("SPHTEST_CODES_CONFIG", str(tmp_path / "none.toml"))
    (found,) = swift.DRIVER.find([str(bad)])
    assert found.problem == f"`{bad} --help` printed no configuration (last line: no greeting)"
    assert swift.DRIVER.find([str(tmp_path / "missing")])[0].problem == "not an executable file"


@pytest.mark.parametrize("argv, words", [
    (["run", "x.par", "--code", "nosuch"], "--code nosuch: unknown code; expected one of sphtest, pkdgrav3"),
    (["run", "x.par", "--code", "swift", "--engine", "cat {par}"], "--engine and --code swift: both name"),
    (["run", "x.par", "--code", "gadget"], "--code gadget: Gadget-style HDF5 reader (Gadget-4, GIZMO, AREPO) reads "
                                           "snapshots only"),
])
def test_bad_code_options_give_one_line(tmp_path, monkeypatch, capsys, argv, words):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "x.par").write_text("achInFile = 'x.tipsy'\nachOutName = 'x'\n")
    with pytest.raises(SystemExit) as exit_info:
        cli.main(argv)
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and words in err and err.count("\n") == 1
