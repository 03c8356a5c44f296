"""Bit identity of two engine builds: every state array, byte for byte, on fixed runs.

A change to the C++ engine that claims to leave the arithmetic alone (a refactoring,
files moved, a function split) must leave every bit of every run the same. This
records, with one compiled engine, every particle array the engine exposes (internal
order) and the step records (without their timings) at a few steps of fixed runs,
then compares two recordings file by file, byte for byte::

    python benchmarks/bit_identity.py record OUT [--engine PATH/_engine.so] [--threads 1 2]
    python benchmarks/bit_identity.py compare REF NEW
    python benchmarks/bit_identity.py check OLD.so NEW.so [--keep DIR]   # record both, compare

Without ``--engine`` the importable ``sphtest._engine`` is recorded. To compare a
change with main, build both trees portable and native, and check each pair::

    cmake -S TREE -B BUILD -DCMAKE_BUILD_TYPE=Release -DSPHTEST_NATIVE=OFF && make -C BUILD -j2

The runs (``RUNS``): the 1D tube, the 3D tube and a 32^3 Sedov blast from the
benchmark scenes (perturbed lattices, no relaxation; the tube's right-hand
temperature comes from an engine density pass, so the initial state is part of
what is compared), then short runs of each kernel, the flags
that select other template instances (Balsara, conductivity, entropy or energy,
pkdgrav3's time-step criteria) and the other paths (scalar, per-particle forces,
eager drift). Each at 1 and 2 threads: the two must agree too (the engine's sums
are ordered), which ``compare`` also checks. A difference is reported by run, step
and array, with the largest relative difference.
"""
from __future__ import annotations

import argparse
import functools
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

# (name, scene kind, size, base steps, config overrides)
RUNS = [
    ("sod1d", "sod1d", 400, 100, {}),
    ("sod3d", "sod3d", 64, 25, {}),
    ("sedov32", "sedov3d", 32, 15, {}),
    *[(f"sod1d-k{k}", "sod1d", 400, 30, {"kernel": k}) for k in (1, 2, 3)],
    *[(f"sod3d-k{k}", "sod3d", 64, 2, {"kernel": k}) for k in (1, 2, 3)],
    ("sod3d-flags", "sod3d", 64, 2, {"isentropic": False, "balsara": True, "conductivity": 0.1}),
    ("sod3d-cond", "sod3d", 64, 2, {"conductivity": 0.3, "kernel": 2}),
    ("sod3d-pkd", "sod3d", 64, 2, {"pkdgrav_steps": True, "balsara": True}),
    ("sod3d-scalar", "sod3d", 64, 2, {"simd": False}),
    ("sod3d-persym", "sod3d", 64, 2, {"symmetric_forces": False, "isentropic": False}),
    ("sod3d-eager", "sod3d", 64, 2, {"lazy_drift": False, "cell_skin": 0.0}),
    ("sedov16-k3", "sedov3d", 16, 4, {"kernel": 3, "isentropic": False, "conductivity": 0.1}),
    ("sedov16-scalar", "sedov3d", 16, 3, {"simd": False, "balsara": True}),
]
VEC3 = ("pos", "vel", "acc")
SCALARS = ("mass", "u", "rho", "fball", "omega", "pressure", "sound", "divv", "curlv", "dent", "ent",
           "dt_courant", "dt_accel", "balsara", "rung", "iorder")
UNTIMED = ("phase_seconds", "threads", "pinned")  # step-record entries that are not results


def dump_steps(steps: int) -> set:
    return {0, steps} | {k for k in (1, 2, 5, 10, 20, 50) if k < steps}


def write_state(path: Path, raw, records: list) -> None:
    """Every particle array's bytes, the time, the totals and the step records so far."""
    import numpy as np

    with open(path, "wb") as f:
        for name in VEC3 + SCALARS:
            f.write(np.ascontiguousarray(getattr(raw, name)).tobytes())
        f.write(np.float64(raw.time).tobytes())
        f.write(json.dumps({"totals": raw.totals(), "records": records}, sort_keys=True).encode())


@functools.lru_cache(maxsize=None)
def scene_of(kind: str, size: int):
    import scenes

    return scenes.build(kind, size)


def record_run(out: Path, name: str, kind: str, size: int, steps: int, overrides: dict, threads: int) -> None:
    import scenes

    scene = scene_of(kind, size)
    config = scene.config(threads)
    for key, value in overrides.items():
        setattr(config, key, type(getattr(config, key))(value))
    engine = scenes.Engine(scene.pos, None, scene.mass, scene.u, config)
    engine.compute_density()
    records = []
    at = dump_steps(steps)
    write_state(out / f"{name}.t{threads}.{0:05d}.raw", engine.raw, records)
    for step in range(1, steps + 1):
        st = engine.raw.step(float(scene.dDelta))
        records.append({k: v for k, v in st.items() if k not in UNTIMED})
        if step in at:
            write_state(out / f"{name}.t{threads}.{step:05d}.raw", engine.raw, records)
    (out / f"{name}.t{threads}.n").write_text(f"{engine.n}\n")


def record(out: Path, threads: list, engine_so: str | None, only: list | None = None) -> None:
    """Record every run (or those named in ``only``) with the importable engine, or
    (``engine_so``) with that build of it."""
    out.mkdir(parents=True, exist_ok=True)
    if engine_so:
        if not Path(engine_so).is_file():
            raise SystemExit(f"bit_identity: {engine_so}: no such engine build (expected an _engine*.so)")
        with tempfile.TemporaryDirectory(prefix="sphtest-bits-") as tmp:
            package = Path(tmp) / "sphtest"
            shutil.copytree(ROOT / "python" / "sphtest", package,
                            ignore=shutil.ignore_patterns("_engine*.so", "__pycache__"))
            shutil.copy(engine_so, package / Path(engine_so).name)
            env = dict(os.environ, PYTHONPATH=tmp, OPENBLAS_NUM_THREADS="1")
            cmd = [sys.executable, __file__, "record", str(out), "--threads", *map(str, threads)]
            cmd += ["--only", *only] if only else []
            subprocess.run(cmd, env=env, check=True)
        return
    sys.path.insert(0, str(HERE))
    for name, kind, size, steps, overrides in RUNS:
        if only and name not in only:
            continue
        for t in threads:
            record_run(out, name, kind, size, steps, overrides, t)
        print(f"recorded {name}", flush=True)


def array_differences(a: bytes, b: bytes, n: int) -> str:
    """The largest relative difference of each array of two state files of ``n`` particles."""
    import numpy as np

    layout = [(k, 3, "f8") for k in VEC3] + [(k, 1, "f8") for k in SCALARS[:-2]] + [("rung", 1, "i4"),
                                                                                   ("iorder", 1, "i8")]
    out, offset = [], 0
    for name, width, dtype in layout:
        size = n * width * np.dtype(dtype).itemsize
        x = np.frombuffer(a[offset:offset + size], dtype).astype(float)
        y = np.frombuffer(b[offset:offset + size], dtype).astype(float)
        offset += size
        if len(x) != len(y) or not np.array_equal(x, y, equal_nan=True):
            finite = np.isfinite(x) & np.isfinite(y) if len(x) == len(y) else slice(0)
            scale = np.max(np.abs(x[np.isfinite(x)]), initial=0.0) or 1.0
            diff = np.max(np.abs(x[finite] - y[finite]), initial=0.0) / scale
            out.append(f"{name} {diff:.2e}")
    return " ".join(out) or "arrays identical (time, totals or records differ)"


def compare(ref: Path, new: Path) -> int:
    """cmp every file of two recordings; the 1- and 2-thread runs of each must agree too."""
    names = sorted(p.name for p in ref.iterdir())
    others = sorted(p.name for p in new.iterdir())
    bad = 0
    if names != others:
        print(f"file lists differ: {len(names)} in {ref}, {len(others)} in {new}")
        bad += 1
    for name in names:
        if name.endswith(".n") or not (new / name).exists():
            continue
        a, b = (ref / name).read_bytes(), (new / name).read_bytes()
        if a != b:
            n = int((ref / (name.split(".")[0] + "." + name.split(".")[1] + ".n")).read_text())
            print(f"DIFFERS {name}: {array_differences(a, b, n)}")
            bad += 1
    for rec in (ref, new):
        for name in (p for p in names if ".t1." in p and not p.endswith(".n")):
            two = rec / name.replace(".t1.", ".t2.")
            if two.exists() and two.read_bytes() != (rec / name).read_bytes():
                print(f"THREADS DIFFER {rec.name}/{name} vs t2")
                bad += 1
    print(f"compared {len(names)} files: {bad} differences")
    return 1 if bad else 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    rec = sub.add_parser("record", help="record every run with one engine")
    rec.add_argument("out", type=Path)
    rec.add_argument("--engine", help="an _engine*.so to record instead of the importable one")
    rec.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    rec.add_argument("--only", nargs="+", help="these runs only (names of RUNS)")
    cmp = sub.add_parser("compare", help="compare two recordings byte for byte")
    cmp.add_argument("ref", type=Path)
    cmp.add_argument("new", type=Path)
    chk = sub.add_parser("check", help="record two engines and compare them")
    chk.add_argument("old")
    chk.add_argument("new")
    chk.add_argument("--keep", type=Path, help="keep the recordings in this folder")
    chk.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    chk.add_argument("--only", nargs="+", help="these runs only (names of RUNS)")
    args = ap.parse_args(argv)
    if args.command == "record":
        record(args.out, args.threads, args.engine, args.only)
        return 0
    if args.command == "compare":
        return compare(args.ref, args.new)
    with tempfile.TemporaryDirectory(prefix="sphtest-bits-") as tmp:
        base = args.keep or Path(tmp)
        for label, so in (("old", args.old), ("new", args.new)):
            shutil.rmtree(base / label, ignore_errors=True)
            record(base / label, args.threads, so, args.only)
        return compare(base / "old", base / "new")


if __name__ == "__main__":
    sys.exit(main())
