"""Cost of one equilibrium against N, and the cost of a warm start.

For N = 60, 120, 240, 480: the free prolate at v = 0.7 from the prolate spheroid, to
tol = 1e-8 with the fast path; median wall time of ``--repeat`` runs and the exponent of a
power-law fit.  Warm start: the solution at v = 0.7 (and its multipliers) is the start for
v = 0.71 at N = 120, as in a sweep over neighbouring grid points.

    python bench/scaling.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from vesicle.model.dynamics import Problem
from vesicle.model.shapes import spheroid
from vesicle.solvers.integrators import fast


def median_time(fn, repeat):
    walls, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        walls.append(time.perf_counter() - t0)
    return statistics.median(walls), out


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--n", type=int, nargs="+", default=[60, 120, 240, 480])
    args = ap.parse_args()
    problem = Problem(mode="area_volume", v=0.7)
    print("| N | median wall | Newton/pseudo-time steps | E |")
    print("|---|---|---|---|")
    times = []
    for n in args.n:
        start = spheroid(n, 0.7, "prolate")
        wall, res = median_time(lambda: fast(problem, start), args.repeat)  # noqa: B023
        times.append(wall)
        print(f"| {n} | {wall * 1e3:.0f} ms | {res.steps} | {res.energy:.8f} |")
    slope = np.polyfit(np.log(args.n), np.log(times), 1)[0]
    print(f"\nfitted exponent: wall ∝ N^{slope:.2f}")
    base = fast(problem, spheroid(120, 0.7, "prolate"))
    nxt = Problem(mode="area_volume", v=0.71)
    wall, res = median_time(
        lambda: fast(nxt, base.contour, multipliers=base.multipliers, dt0=1e-2), args.repeat
    )
    cold, _ = median_time(lambda: fast(nxt, spheroid(120, 0.71, "prolate")), args.repeat)
    print(
        f"warm start v = 0.70 → 0.71 at N = 120: {wall * 1e3:.0f} ms ({res.steps} steps, "
        f"{res.status}); cold start from the spheroid: {cold * 1e3:.0f} ms"
    )
    # a rod point: v = 0.7, ell = 5 from the free shape (relax_rod continues in ell), and
    # warm-started from the neighbouring grid point ell = 4.9
    from vesicle.filaments import rod

    at5 = Problem(mode="area_volume", v=0.7, rod=5.0)
    wall, res = median_time(lambda: rod.relax_rod(at5, init="prolate", n=120), args.repeat)
    print(
        f"rod v = 0.7, ell = 5 from the free prolate at N = 120: {wall * 1e3:.0f} ms ({res.status})"
    )
    near = rod.relax_rod(Problem(mode="area_volume", v=0.7, rod=4.9), init="prolate", n=120)
    wall, res = median_time(
        lambda: fast(at5, near.contour, multipliers=near.multipliers, dt0=1e12), args.repeat
    )
    print(
        f"rod warm start ell = 4.9 → 5.0 at N = 120: {wall * 1e3:.0f} ms ({res.steps} "
        f"Newton steps, {res.status})"
    )


if __name__ == "__main__":
    main()
