"""Progress displays: a bar with rate and ETA on a terminal, a line every tenth otherwise, nothing when quiet."""
import io
import subprocess
import sys
import time

from conftest import sphtest_env

from sphtest.progress import Progress, duration


class Terminal(io.StringIO):
    def isatty(self):
        return True


def test_off_a_terminal_a_line_every_tenth_with_rate_and_eta():
    out = io.StringIO()
    with Progress(1000, "run x.par", "step", stream=out) as p:
        for step in range(1, 1001):
            p.set(step, t=f"{step / 100:g}")
    lines = out.getvalue().splitlines()
    assert len(lines) == 10
    assert lines[0].startswith("run x.par: 100/1000 steps (10 %), ") and "ETA" in lines[0] and "t 1" in lines[0]
    assert lines[-1].startswith("run x.par: 1000/1000 steps (100 %)")


def test_on_a_terminal_one_bar_redrawn_in_place():
    out = Terminal()
    with Progress(None, "relax", "step", stream=out) as p:
        p.start(500)
        for step in range(1, 501):
            p.set(step, noise="0.1 %")
            if step == 250:
                p.write("a message")
    text = out.getvalue()
    assert text.count("\n") <= 3  # the message and the finished bar, not a line per step
    assert "\r" in text and "500/500" in text and "step/s" in text and "noise 0.1 %" in text
    assert "a message\n" in text and "0/500" not in text.split("\r")[0].replace("relax:", "")


def test_quiet_prints_nothing():
    out = Terminal()
    with Progress(100, "run", stream=out, quiet=True) as p:
        for step in range(1, 101):
            p.set(step)
        p.write("message")
        p.running("case", "run")
    assert out.getvalue() == ""


def test_running_work_is_reported_while_nothing_finishes():
    out = io.StringIO()
    with Progress(3, "suite s", "case", stream=out, every_seconds=0.3) as p:
        p.running("sod-3d", lambda: "run 23/60 steps")
        time.sleep(1.6)
        p.done("sod-3d")
    lines = out.getvalue().splitlines()
    assert len(lines) >= 2 and all(line.startswith("suite s: 0/3 cases (0 %)") for line in lines)
    assert "sod-3d: run 23/60 steps" in lines[0]


def test_stopped_early_says_where():
    out = io.StringIO()
    with Progress(100, "relax", stream=out) as p:
        p.set(37)
    assert out.getvalue().splitlines()[-1].startswith("relax: 37/100 steps (37 %)")


def test_duration():
    assert [duration(s) for s in (4.2, 125, 7620)] == ["4 s", "2 min 05 s", "2 h 07 min"]


def test_run_off_a_terminal_prints_sparse_lines_and_nothing_with_q(tmp_path):
    env = sphtest_env()
    cmd = [sys.executable, "-m", "sphtest.cli"]
    made = subprocess.run(cmd + ["ic", "sod", "--resolution", "40", "-q", "-o", "t"], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=300)
    assert made.returncode == 0, made.stderr
    run = subprocess.run(cmd + ["run", "t.par", "--threads", "1", "--set", "nSteps=100"], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    steps = [line for line in run.stderr.splitlines() if line.startswith("run t.par:")]
    assert len(steps) == 10 and steps[-1].startswith("run t.par: 100/100 steps (100 %)")
    assert "wrote t.00100" in steps[-1]  # the newest snapshot on the line, not a line of its own
    assert len(run.stderr.splitlines()) <= 12  # + the warning that the file is sphtest-only, + the summary
    quiet = subprocess.run(cmd + ["run", "t.par", "--threads", "1", "-q"], cwd=tmp_path, env=env,
                           capture_output=True, text=True, timeout=300)
    assert quiet.returncode == 0 and quiet.stderr == ""
