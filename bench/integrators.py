"""Explicit (the paper's scheme) against fast (pseudo-transient Newton): the same start, the
same steady-state tolerance, wall-time ratio.  Prints a Markdown table.

``--case free``: the free prolate at v = 0.7 relaxed from the prolate spheroid of the same
v.  ``--case rod``: the rod point v = 0.7, ell = 5 by :func:`vesicle.filaments.rod.relax_rod` from
the
same spheroid (fast: the free shape, then continuation in ell with a Newton solve at every
step; explicit: the free shape, then the poles pushed out in stages, then relaxation at
ell, the paper's protocol).  At the
small N both methods run to the tolerance and the ratio is measured.  At the large N the
explicit scheme would need hours: it runs for ``--explicit-budget`` seconds to time its
steps, and its total is estimated as (simulated relaxation time measured at the largest
small N) / (its stable step at this N) × (its time per step at this N).  Such rows are
marked "estimated".  Timings are medians over ``--repeat`` runs of the fast path.

    python bench/integrators.py [--case free|rod] [--small 32 48] [--large 120] [--tol 1e-8]
        [--gauge equal|default]

The fast path uses equal chords by default, the explicit scheme's node placement, so that
both solve the same discrete problem and their energies agree to the tolerance; with
``--gauge default`` it uses the graded gauge of the sweeps (a different discretisation,
whose energy differs from the explicit one by the discretisation error at that N).
"""

from __future__ import annotations

import argparse
import statistics
import time

from vesicle.filaments import rod
from vesicle.model.dynamics import Problem
from vesicle.model.gauge import EQUAL
from vesicle.model.shapes import spheroid
from vesicle.solvers.integrators import explicit, explicit_stable_dt, fast


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--small", type=int, nargs="*", default=[32, 48])
    ap.add_argument("--large", type=int, nargs="*", default=[120])
    ap.add_argument("--tol", type=float, default=1e-8)
    ap.add_argument("--case", choices=("free", "rod"), default="free")
    ap.add_argument("--v", type=float, default=0.7)
    ap.add_argument("--ell", type=float, default=5.0)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--explicit-budget", type=float, default=30.0)
    ap.add_argument(
        "--gauge",
        choices=("equal", "default"),
        default="equal",
        help="node placement of the fast path: equal chords (the explicit scheme's Eq. 10, "
        "so both reach the same discrete equilibrium) or the problem's default (graded "
        "toward the loaded poles for a rod: another discretisation)",
    )
    args = ap.parse_args()
    gauge = EQUAL if args.gauge == "equal" else None
    if args.case == "rod":
        problem = Problem(mode="area_volume", v=args.v, rod=args.ell, gauge=gauge)
    else:
        problem = Problem(mode="area_volume", v=args.v, gauge=gauge)

    def run(method, n, start, **kw):
        if args.case == "rod":
            kw.setdefault("max_wall", 1e6)
            return rod.relax_rod(problem, "prolate", n, method=method, tol=args.tol, **kw)
        solver = fast if method == "fast" else explicit
        return solver(problem, start, tol=args.tol, **kw)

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
            rf = run("fast", n, start)
            walls.append(time.perf_counter() - t0)
        wf = statistics.median(walls)
        if n in args.small:
            re = run("explicit", n, start)
            we, steps, sim = re.wall_time, re.steps, re.sim_time
            de = abs(rf.energy / re.energy - 1)
            t_relax = sim
            note = "measured" if re.converged else f"explicit {re.status}"
        else:
            if args.case == "rod":
                raise SystemExit("--large (estimated rows) is for --case free only")
            re = run("explicit", n, start, max_wall=args.explicit_budget)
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
