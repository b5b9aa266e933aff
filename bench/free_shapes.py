"""Free prolate and oblate vesicles at v = 0.6-0.9: energy, pole distance and equator radius
at N = 60, 120, 240, the observed order of convergence and the Richardson-extrapolated
N → ∞ values.  Prints a Markdown table (the one in docs/benchmarks.md).

    python bench/free_shapes.py [--v 0.6 0.7 0.8 0.9] [--n 60 120 240]
"""

from __future__ import annotations

import argparse
import math

from vesicle.model.dynamics import Problem
from vesicle.model.shapes import spheroid
from vesicle.solvers.integrators import fast


def solve(v, kind, n):
    res = fast(Problem(mode="area_volume", v=v), spheroid(n, v, kind))
    g = res.geometry
    return res, (res.energy, g.pole_distance, g.equator_radius)


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--v", type=float, nargs="+", default=[0.6, 0.7, 0.8, 0.9])
    ap.add_argument("--n", type=int, nargs=3, default=[60, 120, 240])
    args = ap.parse_args()
    n1, n2, n3 = args.n
    print(f"| shape | v | quantity | N={n1} | N={n2} | N={n3} | order | N→∞ | rel. err. N={n2} |")
    print("|---|---|---|---|---|---|---|---|---|")
    for kind in ("prolate", "oblate"):
        for v in args.v:
            rows = []
            status = []
            for n in args.n:
                res, q = solve(v, kind, n)
                rows.append(q)
                status.append(res.status)
            for k, name in enumerate(("E", "pole distance", "equator radius")):
                a, b, c = (r[k] for r in rows)
                ratio = abs(a - b) / max(abs(b - c), 1e-300)
                order = math.log(ratio) / math.log(n2 / n1) if ratio > 0 else float("nan")
                p = max(order, 1.0) if math.isfinite(order) else 4.0
                extrap = c + (c - b) / ((n3 / n2) ** p - 1)
                rel = abs(b - extrap) / abs(extrap)
                flag = "" if all(s == "converged" for s in status) else " (not all converged)"
                print(
                    f"| {kind}{flag} | {v} | {name} | {a:.7f} | {b:.7f} | {c:.7f} | "
                    f"{order:.2f} | {extrap:.7f} | {rel:.1e} |"
                )


if __name__ == "__main__":
    main()
