"""Explicit (the paper's scheme) against fast (pseudo-transient Newton): the same start, the
same steady-state tolerance, wall-time ratio.  Prints a Markdown table.

The free prolate at v = 0.7 is relaxed from the prolate spheroid of the same v.  At the
small N both methods run to the tolerance and the ratio is measured.  At the large N the
explicit scheme would need hours: it runs for ``--explicit-budget`` seconds to time its
steps, and its total is estimated as (simulated relaxation time measured at the largest
small N) / (its stable step at this N) × (its time per step at this N).  Such rows are
marked "estimated".  Timings are medians over ``--repeat`` runs of the fast path.

    python bench/integrators.py [--small 32 48] [--large 120] [--tol 1e-8]
"""

from __future__ import annotations

import argparse
import statistics
import time

from vesicle.dynamics import Problem
from vesicle.shapes import spheroid
from vesicle.solvers import explicit, explicit_stable_dt, fast


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--small", type=int, nargs="*", default=[32, 48])
    ap.add_argument("--large", type=int, nargs="*", default=[120])
    ap.add_argument("--tol", type=float, default=1e-8)
    ap.add_argument("--v", type=float, default=0.7)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--explicit-budget", type=float, default=30.0)
    args = ap.parse_args()
    problem = Problem(mode="area_volume", v=args.v)
    print(
        "| N | fast: wall (median) | fast steps | explicit: wall | explicit steps | "
        "explicit sim. time | |E_fast/E_explicit − 1| | ratio | |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    t_relax = None
    for n in args.small + args.large:
        start = spheroid(n, args.v, "prolate")
        walls = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            rf = fast(problem, start, tol=args.tol)
            walls.append(time.perf_counter() - t0)
        wf = statistics.median(walls)
        if n in args.small:
            re = explicit(problem, start, tol=args.tol)
            we, steps, sim = re.wall_time, re.steps, re.sim_time
            de = abs(rf.energy / re.energy - 1)
            t_relax = sim
            note = "measured" if re.converged else f"explicit {re.status}"
        else:
            re = explicit(problem, start, tol=args.tol, max_wall=args.explicit_budget)
            per_step = re.wall_time / re.steps
            dt = explicit_stable_dt(start.geometry(), problem, abs(rf.sigma))
            steps = int(t_relax / dt)
            we, sim = steps * per_step, t_relax
            de = float("nan")
            note = f"estimated ({re.steps} steps run, {per_step * 1e3:.2f} ms/step)"
        print(
            f"| {n} | {wf:.3f} s | {rf.steps} | {we:.1f} s | {steps} | {sim:.3f} | "
            f"{de:.1e} | {we / wf:.0f} | {note} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
