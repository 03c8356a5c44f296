"""sphtest's one cache: where it is, that `ic` and suites share it, that two processes relax a glass once."""
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
from conftest import sphtest_env

from sphtest.io import cache


def test_root_explicit_then_sphtest_cache_then_xdg_then_home(tmp_path, monkeypatch):
    monkeypatch.setenv("SPHTEST_CACHE", str(tmp_path / "env"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache.root(tmp_path / "given") == tmp_path / "given"
    assert cache.root() == tmp_path / "env" and cache.glasses() == tmp_path / "env" / "glasses"
    monkeypatch.delenv("SPHTEST_CACHE")
    assert cache.root() == tmp_path / "xdg" / "sphtest"
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/path")  # invalid by the XDG specification: ignored
    assert cache.root() == tmp_path / "home" / ".cache" / "sphtest"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert cache.root() == tmp_path / "home" / ".cache" / "sphtest"


# A child that asks for one glass; its relaxation is held up for a second so that two
# children started together are sure to overlap, and each relaxation is logged.
_CHILD = textwrap.dedent("""
    import sys, time
    from sphtest.glass import make
    real = make.make_glass
    def logged(**recipe):
        with open(sys.argv[2], "a") as log:
            log.write("relaxed\\n")
        time.sleep(1.0)
        return real(**recipe)
    make.make_glass = logged
    glass = make.cached_glass(cache_dir=sys.argv[1], shape=(16, 16), box=(1.0, 1.0), steps=20, gamma=1.4)
    print(float(glass.pos.sum()))
""")


def test_two_processes_asking_for_one_glass_relax_it_once(tmp_path):
    log = tmp_path / "relaxations.log"
    children = [subprocess.Popen([sys.executable, "-c", _CHILD, str(tmp_path / "cache"), str(log)],
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=sphtest_env())
                for _ in range(2)]
    outputs = [child.communicate(timeout=300) for child in children]
    assert all(child.returncode == 0 for child in children), [err for _, err in outputs]
    assert log.read_text() == "relaxed\n"
    assert outputs[0][0] == outputs[1][0]  # the second read what the first wrote
    written = list((tmp_path / "cache" / "glasses").iterdir())
    assert [p.suffix for p in written if p.suffix != ".lock"] == [".npz"]  # no temporary file left


def _glasses(root: Path) -> dict:
    return {p.name: p.stat().st_mtime_ns for p in (root / "glasses").glob("glass-*.npz")}


def test_ic_and_a_suite_share_the_cache_and_relax_each_glass_once(tmp_path):
    root = tmp_path / "cache"
    env = sphtest_env(SPHTEST_CACHE=str(root))
    ic = subprocess.run([sys.executable, "-m", "sphtest.cli", "ic", "sod", "--preset", "ci-2d", "--resolution", "32",
                         "-q", "-o", str(tmp_path / "by-hand")], capture_output=True, text=True, env=env, timeout=600)
    assert ic.returncode == 0, ic.stderr
    made = _glasses(root)
    assert len(made) == 2  # the dense and the sparse side
    suite_file = tmp_path / "s.toml"
    suite_file.write_text(textwrap.dedent("""
        [[case]]
        name = "strip"
        ic = { test = "sod", preset = "ci-2d", resolution = 32 }
        set = { nSteps = 2, iOutInterval = 2 }
        compare = { plot = false }
        bounds = { L1_rho = 10.0 }
    """))
    run = subprocess.run([sys.executable, "-m", "sphtest.cli", "suite", str(suite_file), "-q", "-o", "out"],
                         cwd=tmp_path, capture_output=True, text=True, env=env, timeout=600)
    assert run.returncode in (0, 1), run.stderr
    assert _glasses(root) == made  # read, not relaxed again, not rewritten
    assert len([p for p in (root / "ic").iterdir() if p.is_dir()]) == 1  # the suite's IC, in the same cache
    by_hand = np.fromfile(tmp_path / "by-hand.tipsy", dtype=np.uint8)
    in_suite = np.fromfile(tmp_path / "out" / "strip" / "sim.tipsy", dtype=np.uint8)
    assert np.array_equal(by_hand, in_suite)  # the same IC from the same glasses
