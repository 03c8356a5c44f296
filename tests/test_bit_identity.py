"""benchmarks/bit_identity.py: one engine recorded twice is the same to the bit, and
a single changed bit in a recording is found and named by its array."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"
sys.path.insert(0, str(BENCH))

import bit_identity  # noqa: E402


def test_one_engine_twice_is_identical_and_a_flipped_bit_is_named(tmp_path, capsys):
    for label in ("a", "b"):
        bit_identity.record(tmp_path / label, [1, 2], None, only=["sod1d-k1"])
    files = sorted(p.name for p in (tmp_path / "a").iterdir())
    assert "sod1d-k1.t2.00030.raw" in files and len(files) == 2 * (len(bit_identity.dump_steps(30)) + 1)
    assert bit_identity.compare(tmp_path / "a", tmp_path / "b") == 0
    assert "0 differences" in capsys.readouterr().out

    # The last bit of the first particle's density at step 5, in the second recording.
    target = tmp_path / "b" / "sod1d-k1.t1.00005.raw"
    n = int((tmp_path / "b" / "sod1d-k1.t1.n").read_text())
    data = bytearray(target.read_bytes())
    offset = (3 * 3 * n + 2 * n) * 8  # past pos, vel, acc, mass, u: rho[0]
    rho0 = np.frombuffer(bytes(data[offset:offset + 8]), "f8")[0]
    assert rho0 > 0
    data[offset] ^= 1
    target.write_bytes(bytes(data))
    assert bit_identity.compare(tmp_path / "a", tmp_path / "b") == 1
    out = capsys.readouterr().out
    assert "DIFFERS sod1d-k1.t1.00005.raw: rho" in out
    assert "THREADS DIFFER b/sod1d-k1.t1.00005.raw" in out
    assert "2 differences" in out
