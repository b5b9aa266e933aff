"""Where the time of a fast relaxation goes (cProfile), at one N.

Two cases: the free prolate at v = 0.7 from the spheroid, and a rod warm start
ℓ = 4.9 → 5.0 at v = 0.7.  Prints, for each case, the total and the cumulative share of
the parts of a pseudo-transient step (a part's time includes what it calls, so the
indented parts are contained in the one above them).

    python bench/profile_fast.py [--n 120] [--repeat 5]
"""

from __future__ import annotations

import argparse
import cProfile
import pstats

from vesicle.filaments import rod
from vesicle.model.dynamics import Problem
from vesicle.model.shapes import spheroid
from vesicle.solvers.integrators import fast

# (label, module file suffix, function name, indentation)
PARTS = [
    ("Jacobian, total", "solvers.py", "jacobian", 0),
    ("coloured central differences (banded_fd)", "jacobian.py", "banded_fd", 1),
    ("batched residual of the 36 perturbed states", "solvers.py", "<lambda>", 2),
    ("sparse assembly (COO → CSC)", "_compressed.py", "__init__", 1),
    ("sparse LU solve (SuperLU)", "linsolve.py", "spsolve", 0),
    ("residual of the current state", "solvers.py", "residual", 0),
    ("shape checks (self-intersection, spacing)", "solvers.py", "bad_shape", 0),
    ("bending velocity (Eqs. 4-5), all calls", "dynamics.py", "bending_velocity", 0),
    ("geometry: H, C1, C2 (Eq. 8), all calls", "geometry.py", "h", 1),
    ("Laplace-Beltrami (Eq. 9), all calls", "geometry.py", "laplace_beltrami", 1),
]


def profile(label, call, repeat):
    call()  # warm caches
    prof = cProfile.Profile()
    prof.enable()
    for _ in range(repeat):
        call()
    prof.disable()
    stats = pstats.Stats(prof).stats
    total = sum(tt for (_, _, tt, _, _) in stats.values())
    cum = {}
    for (file, _, name), (_, _, _, ct, _) in stats.items():
        for part, suffix, func, _ in PARTS:
            if name == func and file.endswith(suffix):
                cum[part] = max(cum.get(part, 0.0), ct)
    print(f"\n{label}: {total / repeat * 1e3:.1f} ms per relaxation (profiled)\n")
    print("| part | ms per relaxation | share |")
    print("|---|---|---|")
    for part, _, _, indent in PARTS:
        t = cum.get(part, 0.0)
        name = ("    " * indent + "— " if indent else "") + part
        print(f"| {name} | {t / repeat * 1e3:.1f} | {t / total:.0%} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=120)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    n = args.n
    free = Problem(mode="area_volume", v=0.7)
    start = spheroid(n, 0.7, "prolate")
    profile(
        f"free prolate v = 0.7 from the spheroid, N = {n}",
        lambda: fast(free, start),
        args.repeat,
    )
    near = rod.relax_rod(Problem(mode="area_volume", v=0.7, rod=4.9), init="prolate", n=n)
    at5 = Problem(mode="area_volume", v=0.7, rod=5.0)
    profile(
        f"rod warm start ℓ = 4.9 → 5.0 at v = 0.7, N = {n}",
        lambda: fast(at5, near.contour, multipliers=near.multipliers, dt0=1e12),
        args.repeat,
    )


if __name__ == "__main__":
    main()
