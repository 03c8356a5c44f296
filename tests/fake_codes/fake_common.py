"""What the fake codes share: sphtest's engine stepped to the output times, and the hang/crash switches."""
from __future__ import annotations

import os
import sys
import time

import numpy as np

from sphtest.engine import Engine, EngineConfig


def hang_or_crash(stage: str) -> None:
    """FAKE_HANG=1: print a line, then sleep without output (as pkdgrav3 in its density pass); FAKE_CRASH=N: exit N."""
    if os.environ.get("FAKE_HANG"):
        print(f"fake: {stage}, then nothing", flush=True)
        while True:
            time.sleep(60)
    code = os.environ.get("FAKE_CRASH")
    if code:
        print(f"fake: crashing at {stage} with exit code {code}", file=sys.stderr, flush=True)
        sys.exit(int(code))


def close(a: float, b: float, scale: float) -> bool:
    return abs(a - b) <= 1e-9 * max(1.0, abs(scale))


def run(pos, vel, mass, u, cfg: EngineConfig, t0: float, t_end: float, dt: float, output_times,
        on_output, on_step=None) -> Engine:
    """Base steps of ``dt`` from t0 to t_end; ``on_output(engine, index)`` at every output time reached."""
    eng = Engine(np.asarray(pos)[:, :cfg.dim], np.asarray(vel)[:, :cfg.dim], mass, u, cfg, time=t0)
    eng.compute_density()
    index = 0
    pending = sorted(float(t) for t in output_times)
    while pending and close(pending[0], eng.time, t_end):
        on_output(eng, index)
        index += 1
        pending.pop(0)
    step = 0
    while eng.time < t_end - 1e-9 * max(1.0, abs(t_end)):
        rec = eng.step(dt)
        step += 1
        if on_step is not None:
            on_step(step, rec, eng)
        while pending and (close(pending[0], eng.time, t_end) or pending[0] < eng.time):
            on_output(eng, index)
            index += 1
            pending.pop(0)
    return eng
