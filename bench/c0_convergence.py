"""The spontaneous-curvature numbers of docs/rod.md and docs/ring.md: every force estimate
of the rod and of the ring at c0 = 0 and c0 = 1 (v = 0.7), at N = 60, 120, 240.

    PYTHONPATH=src python bench/c0_convergence.py [--n 60 120 240] [--c0 0 1] [--json F]
    PYTHONPATH=src python bench/c0_convergence.py --from-json F      # the tables only

Rod (``vesicle.filaments.rod.relax_rod`` from the prolate start, ℓ = 4.0, 4.6, 5.0): the energy,
2 dG/dℓ along the branch (``force_energy``), the axial first integral on the body
(``force_axial``, with its spread along the meridian), Eq. 15 (``force_eq15``) and the
multiplier.  Ring (``vesicle.filaments.ring.relax_ring``, r = 0.9, 1.0, both branches): the energy,
2 dE/dr along the branch (``vesicle.filaments.ring.branch_force_energy``), the multiplier, the kink
of ∂_sH across the ring and twice Eq. (ring2) as printed.  For every quantity: the observed
order p from the three finest N (doubling) and the Richardson value N → ∞; for every
estimate its distance from 2 dG/dℓ (2 dE/dr) at each N.  Prints Markdown tables.
"""

from __future__ import annotations

import argparse
import json
import math
import time

from vesicle.filaments import ring, rod
from vesicle.model.dynamics import Problem

V = 0.7
ROD_ELLS = (4.0, 4.6, 5.0)
RING_RS = ((0.9, "prolate"), (1.0, "prolate"), (0.9, "oblate"), (1.0, "oblate"))
ROD_Q = ("energy", "force_energy", "force_axial", "force_eq15", "force_multiplier")
RING_Q = ("energy", "force_energy", "force", "force_kink", "force_ring2_x2")


def richardson(values) -> tuple[float, float]:
    """(observed order, extrapolated value) from the last three of values at N doubling:
    p = log2((x1 − x2)/(x2 − x3)), x∞ = x3 + (x3 − x2)/(2^p − 1); NaN when the
    differences do not shrink monotonically."""
    x1, x2, x3 = values[-3:]
    d1, d2 = x1 - x2, x2 - x3
    if not (math.isfinite(d1) and math.isfinite(d2)) or d2 == 0.0 or d1 / d2 <= 1.0:
        return math.nan, math.nan
    order = math.log2(d1 / d2)
    return order, x3 - d2 / (2.0**order - 1.0)


def rod_point(ell: float, c0: float, n: int) -> dict:
    t0 = time.perf_counter()
    res = rod.relax_rod(Problem(mode="area_volume", v=V, rod=ell, c0=c0), init="prolate", n=n)
    out = {"status": res.status, "wall": 0.0}
    if res.converged:
        a = rod.analyse(res)
        out.update({q: float(a[q]) for q in ROD_Q})
        out["force_axial_spread"] = float(a["force_axial_spread"])
        out["morphology"] = a["morphology"]
        out["resolution"] = rod.resolution(
            a["force_multiplier"], a["force_axial"], a["force_axial_spread"], a["force_energy"]
        )
    out["wall"] = time.perf_counter() - t0
    return out


def ring_point(r: float, init: str, c0: float, n: int) -> dict:
    t0 = time.perf_counter()
    res = ring.relax_ring(Problem(mode="area_volume", v=V, ring=r, c0=c0), init=init, n=n)
    out = {"status": res.status}
    if res.converged:
        a = ring.analyse(res, stability=False)
        out.update(
            energy=float(res.energy),
            force_energy=ring.branch_force_energy(res),
            force=float(a["force"]),
            force_kink=float(a["force_kink"]),
            force_ring2_x2=2.0 * float(a["force_ring2"]),
            branch=a["branch"],
        )
    out["wall"] = time.perf_counter() - t0
    return out


def measure(ns, c0s) -> dict:
    out = {"N": list(ns), "c0": list(c0s), "rod": {}, "ring": {}}
    for c0 in c0s:
        for ell in ROD_ELLS:
            key = f"{c0:g}|{ell:g}"
            out["rod"][key] = {}
            for n in ns:
                d = rod_point(ell, c0, n)
                out["rod"][key][str(n)] = d
                print(
                    f"rod c0={c0:g} l={ell:g} N={n}: {d['status']} ({d['wall']:.1f} s)", flush=True
                )
        for r, init in RING_RS:
            key = f"{c0:g}|{r:g}|{init}"
            out["ring"][key] = {}
            for n in ns:
                d = ring_point(r, init, c0, n)
                out["ring"][key][str(n)] = d
                print(
                    f"ring c0={c0:g} r={r:g} {init} N={n}: {d['status']} ({d['wall']:.1f} s)",
                    flush=True,
                )
    return out


def _cell(x, fmt=".7g") -> str:
    return "–" if not (isinstance(x, float) and math.isfinite(x)) else format(x, fmt)


def _table(family: str, data: dict, quantities, ns, label) -> list[str]:
    head = (
        f"| c0 | {label} | quantity | " + " | ".join(f"N = {n}" for n in ns) + " | order | N → ∞ |"
    )
    lines = [head, "|---" * (len(ns) + 5) + "|"]
    for key, per_n in data.items():
        parts = key.split("|")
        for q in quantities:
            vals = [float(per_n[str(n)].get(q, math.nan)) for n in ns]
            order, ext = richardson(vals)
            cells = " | ".join(_cell(x) for x in vals)
            where = " ".join(parts[1:])
            lines.append(
                f"| {parts[0]} | {where} | {q} | {cells} | {_cell(order, '.2f')} | "
                f"{_cell(ext, '.8g')} |"
            )
    return lines


def _gaps(data: dict, estimates, ns, label) -> list[str]:
    """Relative distance of each estimate from the energy derivative, per N."""
    head = f"| c0 | {label} | estimate | " + " | ".join(f"N = {n}" for n in ns) + " |"
    lines = [head, "|---" * (len(ns) + 3) + "|"]
    for key, per_n in data.items():
        parts = key.split("|")
        for q in estimates:
            cells = []
            for n in ns:
                d = per_n[str(n)]
                fe, x = d.get("force_energy", math.nan), d.get(q, math.nan)
                cells.append(_cell(x / fe - 1.0, "+.1e") if fe else "–")
            lines.append(
                f"| {parts[0]} | {' '.join(parts[1:])} | {q} | " + " | ".join(cells) + " |"
            )
    return lines


def report(out: dict) -> str:
    ns = out["N"]
    lines = ["### Rod, v = 0.7 (prolate start): values, order, extrapolation", ""]
    lines += _table("rod", out["rod"], ROD_Q, ns, "ℓ")
    lines += ["", "### Rod: (estimate / 2 dG/dℓ − 1)", ""]
    lines += _gaps(out["rod"], ("force_axial", "force_eq15", "force_multiplier"), ns, "ℓ")
    lines += ["", "### Rod: axial force spread along the meridian, resolution check", ""]
    lines.append("| c0 | ℓ | " + " | ".join(f"N = {n}" for n in ns) + " |")
    lines.append("|---" * (len(ns) + 2) + "|")
    for key, per_n in out["rod"].items():
        c0, ell = key.split("|")
        cells = []
        for n in ns:
            d = per_n[str(n)]
            flag = "unresolved" if d.get("resolution") else d["status"]
            cells.append(f"{_cell(d.get('force_axial_spread', math.nan), '.1e')} ({flag})")
        lines.append(f"| {c0} | {ell} | " + " | ".join(cells) + " |")
    lines += ["", "### Ring, v = 0.7: values, order, extrapolation", ""]
    lines += _table("ring", out["ring"], RING_Q, ns, "r, branch")
    lines += ["", "### Ring: (estimate / 2 dE/dr − 1)", ""]
    lines += _gaps(out["ring"], ("force", "force_kink", "force_ring2_x2"), ns, "r, branch")
    return "\n".join(lines)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, nargs="+", default=[60, 120, 240])
    ap.add_argument("--c0", type=float, nargs="+", default=[0.0, 1.0])
    ap.add_argument("--json", default=None, help="also write every number to this file")
    ap.add_argument("--from-json", default=None, help="print the tables of a --json file")
    args = ap.parse_args(argv)
    if args.from_json:
        with open(args.from_json) as fh:
            print(report(json.load(fh)))
        return
    out = measure(args.n, args.c0)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1, default=float)
    print(report(out))


if __name__ == "__main__":
    main()
