"""A fake pkdgrav3: reads its parameter file (refusing names pkdgrav3 does not know) and Tipsy IC,
runs sphtest's engine, writes Tipsy snapshots, the .timing file and pkdgrav3's stdout lines.

    fake_pkdgrav3.py [-sz N] FILE.par
"""
from __future__ import annotations

import sys
from pathlib import Path

import fake_common
from sphtest.engine import runner
from sphtest.errors import UserError
from sphtest.io import params, tipsy


def main(argv: list) -> int:
    parfile = Path(argv[-1])
    print("pkdgrav3 (fake) using sphtest's engine", flush=True)
    try:
        par = params.load(parfile, require_infile=True)
    except UserError as err:
        print(f"ERROR: {err}", file=sys.stderr)
        return 1
    extras = [n for n in par.explicit() if n in params.SPHTEST_PARAMETERS]
    if extras:  # pkdgrav3's parser stops on a name it does not know
        print(f"ERROR: unknown parameter {extras[0]!r} in {parfile}", file=sys.stderr)
        return 1
    settings = runner.settings_from(par, threads=1)
    template, pos, vel, mass, u = runner.load_initial_conditions(settings.infile, settings)
    n = len(mass)
    print(f"Reading {n} particles from 1 file using 1 processor", flush=True)
    if par.get("bWriteIC"):  # pkdgrav3 writes the start as .00000 with header time 0
        tipsy.write(f"{settings.outname}.00000", template)
    fake_common.hang_or_crash("Calculating Density without FastGas, Step:0.000000 (rung 0)")
    timing = open(f"{settings.outname}.timing", "w")
    timing.write("# Step Gravity IO Tree Others\n")
    out_steps = set(range(settings.out_interval, settings.n_steps + 1, settings.out_interval)) \
        if settings.out_interval > 0 else set()
    out_steps.add(settings.n_steps)
    times = [template.time + s * settings.delta for s in sorted(out_steps)]
    step_of = {round(t, 12): s for t, s in zip(times, sorted(out_steps))}
    print(f"Doing Domain Decomposition (nActive = {n}/{n}, iRung:0 iRungRT:0)")
    print("Calculating SPH forces, Step:0.000000 (rung 0)", flush=True)

    def output(eng, index):
        step = step_of[round(eng.time, 12)]
        tipsy.write(f"{settings.outname}.{step:05d}", runner.snapshot_of(eng, settings, template))
        print(f"Writing output for step {step}", flush=True)

    def step(k, rec, eng):
        # One force pass per substep; pkdgrav3 prints the active count before each.
        print(f"Doing Domain Decomposition (nActive = {rec.particle_updates}/{n}, iRung:0 iRungRT:0)")
        print(f"Calculating SPH forces, Step:{k:.6f} (rung 0)", flush=True)
        timing.write(f"{k} {rec.wall_seconds:.6f} 0.0 0.0 0.0\n")
        timing.flush()

    fake_common.run(pos, vel, mass, u, settings.engine, template.time, template.time + settings.n_steps * settings.delta,
                    settings.delta, times, output, step)
    timing.close()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
