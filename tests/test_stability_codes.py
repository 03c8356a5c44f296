"""`sphtest suite stability --code X`: each case x variant on another code where its driver can express the
variant's settings, `not applicable` naming the setting where not, judged only where both verdicts ran."""
import json
import subprocess
import sys

import pytest

from sphtest.workflows import stability, stability_codes

from code_helpers import fake_code
from conftest import sphtest_env

pytest.importorskip("h5py", reason="h5py is the optional extra 'hdf5'")

# A 1D SWIFT built with the Minimal scheme: no artificial conductivity.
SWIFT_1D_MINIMAL = ("--with-hydro-dimension=1 --with-adiabatic-index=7/5 --with-hydro=minimal "
                    "--with-kernel=cubic-spline")


def _stability(tmp_path, *args, **env):
    fake_code(tmp_path / "bins", "swift", "swift-1d", SWIFT_1D_MINIMAL)
    out = subprocess.run([sys.executable, "-m", "sphtest.cli", "suite", "stability", "--code", "swift",
                          "--code-path", "bins", "--cache", str(tmp_path / "cache"), "-q", "--threads", "1", *args],
                         cwd=tmp_path, capture_output=True, text=True, env=sphtest_env(**env), timeout=600)
    folder = tmp_path / "sphtest-results" / "stability-swift"
    records = json.loads((folder / "stability.json").read_text()) if (folder / "stability.json").is_file() else None
    return out, {r["variant"]: r for r in records or []}


def test_a_variant_without_an_equivalent_is_not_applicable_and_its_pair_not_judged(tmp_path):
    out, rec = _stability(tmp_path, "--case", "contact-blip", "--case", "pairing")
    assert out.returncode == 0, out.stdout + out.stderr
    ran, na = rec["no-conductivity"], rec["conductivity"]
    assert na["observed"] == "not applicable" and na["ok"] is None
    assert na["reason"] == ("dSphConductivity = 1.0: no equivalent in the code; the minimal scheme has no "
                            "artificial conductivity")
    # The variant that maps ran on the code and was measured, but nothing to judge it against.
    assert ran["observed"] in ("fails", "passes") and ran["value"] > 0 and ran["ok"] is None
    assert ran["reason"] == "not judged: no variant expected to pass ran"
    assert ran["code"]["name"] == "swift" and ran["code"]["build"]["hydro"] == "minimal"
    assert any("dConstBeta" in line for line in ran["code"]["unmapped"])
    run = json.loads((tmp_path / "sphtest-results" / "stability-swift" / "contact-blip" / "no-conductivity" /
                      "no-conductivity.run.json").read_text())
    assert run["status"] == "ok" and [s["step"] for s in run["snapshots"]] == list(range(1, 51))
    for name in ("cubic-spline", "wendland-c2"):  # the glass is relaxed by sphtest's engine: not a run
        assert rec[name]["observed"] == "not applicable" and "sphtest's own engine" in rec[name]["reason"]
    assert "not applicable" in out.stdout and "not judged" in out.stdout
    md = (tmp_path / "sphtest-results" / "stability-swift" / "stability.md").read_text()
    assert "the minimal scheme has no artificial conductivity" in md


def test_a_crash_on_the_code_fails_the_suite_with_the_codes_last_lines(tmp_path):
    out, rec = _stability(tmp_path, "--case", "contact-blip", FAKE_CRASH="3")
    assert out.returncode == 1, out.stdout + out.stderr
    crash = rec["no-conductivity"]
    assert crash["observed"] == "crash" and crash["ok"] is False and "exit" in crash["reason"]
    assert any("crashing" in line for line in crash["last_lines"])
    assert rec["conductivity"]["observed"] == "not applicable"


def test_no_usable_binary_is_one_line(tmp_path):
    out = subprocess.run([sys.executable, "-m", "sphtest.cli", "suite", "stability", "--code", "swift",
                          "--code-path", "missing", "-q"], cwd=tmp_path, capture_output=True, text=True,
                         env=sphtest_env(), timeout=300)
    assert out.returncode == 2 and out.stderr.count("\n") == 1
    assert "--code swift:" in out.stderr and "missing: not an executable file" in out.stderr


def test_the_settings_telling_variants_apart():
    assert stability_codes.distinguishing_keys(stability.get_case("sedov-accel")) == {
        "bSphPkdgravSteps", "bSphAccelStep", "bSphRungLimiter"}
    assert stability_codes.distinguishing_keys(stability.get_case("pairing")) == {"iKernelType"}
    assert stability_codes.distinguishing_keys(stability.get_case("max-rung")) == {"iMaxRung"}


def test_binary_paths_are_made_absolute_but_symlinks_kept(tmp_path, monkeypatch):
    from sphtest.workflows.suite_chain import ChainOptions

    target = fake_code(tmp_path / "real", "swift", "swift-1d", SWIFT_1D_MINIMAL)
    (tmp_path / "bin").mkdir()
    (tmp_path / "bin" / "swift").symlink_to(target)    # as a venv's bin/python is a link out of the venv
    monkeypatch.chdir(tmp_path)
    options = stability_codes.code_options(ChainOptions(cache="", code="swift", code_paths=("bin/swift",)))
    assert options.code_paths == (str(tmp_path / "bin" / "swift"),)
