"""`sphtest run` under faults: signals mid-step, runaway substeps, two runs into one folder,
restarts after SIGKILL or with changed settings, outputs that would overwrite the inputs."""
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from conftest import one_line_error, sphtest_env
from sphtest.engine import outputs, runner
from sphtest.errors import UserError
from sphtest.io import params, tipsy

from test_run import reference_and_twin, run_file, sod_1d


def test_huge_ddelta_is_refused_by_run_in_one_line(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    par = sod_1d(tmp_path)
    start = time.perf_counter()
    line = one_line_error(capsys, ["run", str(par), "-q", "--set", "dDelta=1e6", "--set", "iSphMaxSubsteps=512"],
                          code=3)
    assert "needs more than 512 substeps (iSphMaxSubsteps)" in line and time.perf_counter() - start < 30
    assert not (tmp_path / ".lockfile").exists() and not list(tmp_path.glob("sod1d.000*"))


# -- signals: a stop mid-step checkpoints the last finished step ---------------------------------

def test_signal_mid_step_checkpoints_the_step_before_and_restart_matches(tmp_path, monkeypatch):
    par = reference_and_twin(tmp_path, monkeypatch, n_steps=8, bSphKeepStepStart=1)
    settings = runner.settings_from(params.load(par, require_infile=True))
    armed, calls = [], []
    real = runner._StopRequest.requested

    def requested(self):  # the third call after step 3 is a poll inside step 4's first substep
        if armed:
            calls.append(1)
            if len(calls) == 3:
                os.kill(os.getpid(), signal.SIGTERM)
        return real(self)

    monkeypatch.setattr(runner._StopRequest, "requested", requested)
    res = runner.run(settings, steps=AtStep(3, lambda: armed.append(1)))
    assert res.exit_code == 143 and res.steps_done == 3 and len(calls) == 3
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL or callable(signal.getsignal(signal.SIGTERM))
    assert [json.loads(line)["step"] for line in open("sod1d.steps.jsonl")] == [1, 2, 3]
    assert len(np.loadtxt("sod1d.log")) == 4 and not os.path.exists(".lockfile")
    monkeypatch.setattr(runner._StopRequest, "requested", real)
    assert runner.run(settings, restart=True).exit_code == 0
    assert (tmp_path / "a" / "sod1d.00008").read_bytes() == (tmp_path / "b" / "sod1d.00008").read_bytes()
    assert [json.loads(line)["step"] for line in open("sod1d.steps.jsonl")] == list(range(1, 9))
    assert (tmp_path / "a" / "sod1d.log").read_text().splitlines()[0] == open("sod1d.log").read().splitlines()[0]
    assert len(np.loadtxt("sod1d.log")) == 9


def test_a_second_signal_is_left_to_its_default_action():
    with runner._StopRequest() as stop:
        signal.raise_signal(signal.SIGTERM)
        assert stop.requested() and signal.getsignal(signal.SIGINT) is signal.SIG_DFL
        assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def start_run(folder, *args):
    return subprocess.Popen([sys.executable, "-m", "sphtest.cli", "run", "sod1d.par", "-q", *args], cwd=folder,
                            env=sphtest_env(OMP_NUM_THREADS="1"), stderr=subprocess.PIPE, text=True)


class AtStep:
    """A stand-in for the run's step display that calls ``action()`` once step ``n`` is shown."""

    def __init__(self, n, action):
        self.n, self.action = n, action

    def start(self, total, initial=0):
        pass

    def set(self, step, **fields):
        if step == self.n:
            self.action()


def wait_for(predicate, seconds=60.0):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.02)
    return False


def test_sigint_stops_a_step_that_would_never_end_within_a_second(tmp_path):
    sod_1d(tmp_path, dDelta=1e6, iSphMaxSubsteps=1 << 40, bSphKeepStepStart=1)
    proc = start_run(tmp_path)
    try:
        assert wait_for(lambda: (tmp_path / "sod1d.log").exists())  # the first step has begun
        time.sleep(0.3)
        sent = time.monotonic()
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=30)
        waited = time.monotonic() - sent
    finally:
        proc.kill()
    # Within a substep (microseconds here) plus the process's exit; the bound leaves room for a
    # loaded machine (before, the signal waited for the step's end: never).
    assert proc.returncode == 130 and waited < 5.0, (proc.returncode, waited, proc.stderr.read())
    assert not (tmp_path / ".lockfile").exists() and not (tmp_path / "sod1d.chk.npz").exists()


def test_without_the_kept_start_a_sigint_waits_for_the_step_and_a_second_ends_the_process(tmp_path):
    sod_1d(tmp_path, dDelta=1e6, iSphMaxSubsteps=1 << 40)
    proc = start_run(tmp_path)
    try:
        assert wait_for(lambda: (tmp_path / "sod1d.log").exists())  # the first step has begun
        time.sleep(0.3)
        proc.send_signal(signal.SIGINT)
        with pytest.raises(subprocess.TimeoutExpired):  # the step runs on (it would never end)
            proc.wait(timeout=1.0)
        proc.send_signal(signal.SIGINT)  # the default action now: the process ends at once
        proc.wait(timeout=30)
    finally:
        proc.kill()
    assert proc.returncode == -signal.SIGINT, (proc.returncode, proc.stderr.read())
    assert not (tmp_path / "sod1d.chk.npz").exists()


# -- restart after SIGKILL: no repeated records, the same result ---------------------------------

def test_restart_after_sigkill_repeats_no_record_and_leaves_no_temporary(tmp_path, monkeypatch):
    reference_and_twin(tmp_path, monkeypatch, n_steps=40, iCheckInterval=5, iOutInterval=4, bOverwrite=0)
    proc = start_run(tmp_path / "b")
    steps = tmp_path / "b" / "sod1d.steps.jsonl"
    try:
        assert wait_for(lambda: steps.exists() and len(steps.read_text().splitlines()) >= 12)
    finally:
        proc.kill()
        proc.wait()
    killed_at = len(steps.read_text().splitlines())
    (tmp_path / "b" / ".sod1d.chk.npz.abcd1234.tmp").write_bytes(b"half")  # a write the kill cut short
    # The killed run's lockfile stops a new run (bOverwrite = 0), not its continuation.
    assert "did not finish (killed?) and left its lockfile" in str(pytest.raises(UserError, run_file, "sod1d.par").value)
    settings = runner.settings_from(params.load("sod1d.par", require_infile=True))
    assert runner.run(settings, restart=True).exit_code == 0
    records = [json.loads(line)["step"] for line in steps.read_text().splitlines()]
    assert records == list(range(1, 41)), (killed_at, records)
    assert len(np.loadtxt("sod1d.log")) == 41
    for step in range(4, 41, 4):
        name = f"sod1d.{step:05d}"
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name
    assert sorted(p.name for p in (tmp_path / "b").iterdir() if p.name.startswith(".")) == []


# -- two runs into one folder --------------------------------------------------------------------

def test_a_second_run_into_a_locked_folder_is_refused_and_changes_nothing(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    par = sod_1d(tmp_path)
    run_file(par)
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()}
    with outputs.OutputLock("other", overwrite=False, restart=False):  # another run, writing here
        line = one_line_error(capsys, ["run", str(par), "-q"])
        assert f"another run (achOutName 'other', pid {os.getpid()}) is writing into {tmp_path}" in line
        assert run_file(par, "-o", "sub/x").exit_code == 0  # another folder is free
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()} == before
    assert (tmp_path / "sub" / "x.00010").exists()


def test_two_cli_runs_into_one_folder_do_not_interleave(tmp_path):
    sod_1d(tmp_path, n_steps=4000, iOutInterval=500)  # long enough to be caught holding the lock
    first = start_run(tmp_path)
    try:
        assert wait_for(lambda: (tmp_path / ".lockfile").exists() and (tmp_path / "sod1d.log").exists())
        # Held still while the second tries: on a quiet machine the steps end in seconds.
        first.send_signal(signal.SIGSTOP)
        second = subprocess.run([sys.executable, "-m", "sphtest.cli", "run", "sod1d.par", "-q", "-n", "10"],
                                cwd=tmp_path, env=sphtest_env(), capture_output=True, text=True, timeout=120)
        assert first.poll() is None  # the first one is still there, undisturbed
        first.send_signal(signal.SIGCONT)
        assert second.returncode == 2 and "another run (achOutName 'sod1d'" in second.stderr
        first.wait(timeout=600)
    finally:
        first.kill()
    assert first.returncode == 0
    assert [json.loads(line)["step"] for line in open(tmp_path / "sod1d.steps.jsonl")] == list(range(1, 4001))
    assert not (tmp_path / ".lockfile").exists()


def test_overwrite_and_restart_pass_a_killed_runs_lockfile(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    par = sod_1d(tmp_path, bOverwrite=0)
    (tmp_path / ".lockfile").write_text("sod1d\n")
    line = one_line_error(capsys, ["run", str(par), "-q"])
    assert line == ("sphtest: error: .lockfile: an earlier run of 'sod1d' here did not finish (killed?) and left "
                    "its lockfile; expected none: continue that run with --restart, delete the lockfile, or set "
                    "bOverwrite = 1 (pkdgrav3's rule)")
    assert not list(tmp_path.glob("sod1d.0*"))
    (tmp_path / ".lockfile").write_text("another\n")  # pkdgrav3's rule is about this achOutName only
    assert run_file(par).exit_code == 0
    (tmp_path / ".lockfile").write_text("sod1d\n")
    assert run_file(par, "+overwrite").exit_code == 0 and not (tmp_path / ".lockfile").exists()


# -- restarts of another run are refused ---------------------------------------------------------

def interrupted_run(folder, monkeypatch, *tokens):
    monkeypatch.chdir(folder)
    par = sod_1d(folder, n_steps=12)
    settings = runner.settings_from(params.load(par, overrides=list(tokens) or None, require_infile=True),
                                    command=list(tokens))
    res = runner.run(settings, steps=AtStep(4, lambda: os.kill(os.getpid(), signal.SIGTERM)))
    assert res.exit_code == 143
    return par


@pytest.mark.parametrize("change, message", [
    (["--set", "nSmooth=6"], "the checkpoint's run had nSmooth = 5, this one has 6 (command line)"),
    (["--set", "iKernelType=1"], "the checkpoint's run had iKernelType = 0, this one has 1 (command line)"),
    (["--set", "dConstAlpha=1.0"], "the checkpoint's run had dConstAlpha = 1.5, this one has 1.0 (command line)"),
    (["--set", "dConstBeta=2"], "the checkpoint's run had dConstBeta = 3.0, this one has 2.0 (command line)"),
])
def test_restart_refuses_changed_settings_and_keeps_the_overrides_in_its_hint(tmp_path, monkeypatch, capsys,
                                                                               change, message):
    par = interrupted_run(tmp_path, monkeypatch, "--set", "iOutInterval=3")
    line = one_line_error(capsys, ["run", str(par), "-q", "--restart", "--set", "iOutInterval=3", *change])
    assert message in line, line
    assert f"continue it with `sphtest run {par} --set iOutInterval=3 --restart`" in line
    assert [json.loads(x)["step"] for x in open("sod1d.steps.jsonl")] == [1, 2, 3, 4]  # nothing touched


def test_restart_refuses_a_changed_ic(tmp_path, monkeypatch, capsys):
    par = interrupted_run(tmp_path, monkeypatch)
    snap = tipsy.read("sod1d.tipsy")
    snap.gas["temp"][0] *= 1.01
    tipsy.write("sod1d.tipsy", snap)
    line = one_line_error(capsys, ["run", str(par), "-q", "--restart"])
    assert "the checkpoint's run had initial conditions (SHA-256) = '" in line and "expected the interrupted run's" in line


def test_the_stop_message_gives_the_restart_with_the_overrides(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    par = sod_1d(tmp_path, n_steps=12)
    lines = []
    settings = runner.settings_from(params.load(par, overrides=["-n", "12", "--set", "nSmooth=5"],
                                                require_infile=True), command=["-n", "12", "--set", "nSmooth=5"])

    assert runner.run(settings, progress=lines.append,
                      steps=AtStep(2, lambda: os.kill(os.getpid(), signal.SIGINT))).exit_code == 130
    assert lines[-1] == ("SIGINT: stopped after step 2; checkpoint sod1d.chk.npz; continue with "
                         f"`sphtest run {par} -n 12 --set nSmooth=5 --restart`")


# -- outputs that would overwrite the inputs, and an earlier run's leftovers ----------------------

def test_an_output_name_that_would_overwrite_the_ic_is_refused(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    par = sod_1d(tmp_path, achInFile="sod1d.00000")
    os.replace("sod1d.tipsy", "sod1d.00000")
    before = (tmp_path / "sod1d.00000").read_bytes()
    line = one_line_error(capsys, ["run", str(par), "-q", "-n", "0"])
    assert line.endswith(f"achOutName = 'sod1d' would write sod1d.00000 over the run's own initial conditions "
                         f"{tmp_path / 'sod1d.00000'}; expected an output name that differs from the inputs")
    assert (tmp_path / "sod1d.00000").read_bytes() == before
    assert run_file(par).exit_code == 0  # nSteps = 10 writes 5 and 10, never 0: the IC stays
    assert (tmp_path / "sod1d.00000").read_bytes() == before


def test_a_fresh_run_clears_an_earlier_runs_outputs_and_stale_temporaries(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    par = sod_1d(tmp_path)
    for name in ("sod1d.00095", ".sod1d.00005.a1b2c3d4.tmp", ".sod1d.log.zzzzzzzz.tmp", ".other.00005.a1b2c3d4.tmp",
                 "sod1d.chk.npz"):
        (tmp_path / name).write_bytes(b"old")
    lines = []
    assert runner.run(runner.settings_from(params.load(par, require_infile=True)), progress=lines.append).exit_code == 0
    left = sorted(p.name for p in tmp_path.iterdir())
    assert left == [".other.00005.a1b2c3d4.tmp", "sod1d.00005", "sod1d.00010", "sod1d.log", "sod1d.par", "sod1d.param",
                    "sod1d.steps.jsonl", "sod1d.tipsy"], left
    assert "removed 1 snapshots of an earlier run of sod1d" in lines


def test_a_folder_named_like_a_snapshot_is_refused_before_the_run(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    par = sod_1d(tmp_path)
    (tmp_path / "sod1d.00010").mkdir()
    line = one_line_error(capsys, ["run", str(par), "-q"])
    assert line == ("sphtest: error: sod1d.00010: a folder where the run writes a file; expected no folder of "
                    "that name (or another achOutName)")
    assert not (tmp_path / "sod1d.log").exists()


def test_a_missing_output_folder_is_made(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    par = sod_1d(tmp_path)
    assert run_file(par, "-o", "out/deeper/run").exit_code == 0
    assert (tmp_path / "out" / "deeper" / "run.00010").exists()
