"""Growth rates of single modes near the sphere, simulated vs Eq. 26, at two resolutions.

Regenerates the growth-rate table of docs/impurities.md:

    cd /work/main && PYTHONPATH=src /work/venv/bin/python bench/impurity_rates.py [--n 32 64]
        [--json FILE] [--speed]

Each entry starts on the β+ eigenvector of Eq. 26 at amplitude 1e-4, takes 150 linearly
implicit Euler steps of Δt = 0.005/|β+|, subtracts an unperturbed run and fits the growth
of the projection on the left eigenvector (:func:`vesicle.impurities.linear_mode_rate`).
"measured" is the raw fitted rate; "corrected" undoes the known per-step amplification
1/(1 − βΔt) of the integrator, leaving the spatial discretisation error.  ``--speed`` also
times the paper's explicit scheme against the linearly implicit one on the same short run
at N = 64 and 120, and extrapolates the explicit cost to t = 1.
"""

from __future__ import annotations

import argparse
import json
import time

from vesicle.impurities import (
    ImpurityParams,
    legendre_field,
    linear_mode_rate,
    simulate,
    unit_sphere,
)

#: (label, b, a2, a4, lam, d, c0, p) and the modes measured
CASES = [
    (("Fig. 4a, λ = 0", 0.1, 1.0, 1.0, 0.0, 1.0, 0.0, 0.0), (2, 3, 4, 6)),
    (("Fig. 4a, λ = 2", 0.1, 1.0, 1.0, 2.0, 1.0, 0.0, 0.0), (2, 3, 4, 6)),
    (("Fig. 4b, λ = 0", 0.1, -2.0, 1.0, 0.0, 1.0, 0.0, 0.0), (2, 3, 5, 7)),
    (("Fig. 4b, λ = 2", 0.1, -2.0, 1.0, 2.0, 1.0, 0.0, 0.0), (2, 3, 5, 7)),
    (("Fig. 5 (a2 = −1, λ = 3)", 0.1, -1.0, 1.0, 3.0, 1.0, 0.0, 0.0), (3, 6, 7, 9)),
    (("Fig. 9 (p = −40)", 0.1, 1.0, 1.0, 3.0, 1.0, 0.0, -40.0), (3, 5, 6)),
]


def rate_table(ns: list[int]) -> list[dict]:
    rows = []
    for (label, *prm), ls in CASES:
        params = ImpurityParams(*prm)
        for l in ls:
            row = {"case": label, "l": l}
            for n in ns:
                r = linear_mode_rate(params, l, n)
                row["beta_plus"] = r["beta_plus"]
                row[f"measured_{n}"] = r["measured"]
                row[f"err_{n}"] = r["rel_error"]
                row[f"corrected_{n}"] = r["measured_corrected"]
                row[f"err_corrected_{n}"] = r["rel_error_corrected"]
            rows.append(row)
            print("  done", label, "l =", l, flush=True)
    return rows


def markdown(rows: list[dict], ns: list[int]) -> str:
    head = "| case | l | β+ (Eq. 26) |"
    sep = "|---|---|---|"
    for n in ns:
        head += f" measured N={n} | error | corrected N={n} | error |"
        sep += "---|---|---|---|"
    lines = [head, sep]
    for r in rows:
        line = f"| {r['case']} | {r['l']} | {r['beta_plus']:.2f} |"
        for n in ns:
            line += (
                f" {r[f'measured_{n}']:.2f} | {100 * r[f'err_{n}']:+.2f} % |"
                f" {r[f'corrected_{n}']:.2f} | {100 * r[f'err_corrected_{n}']:+.2f} % |"
            )
        lines.append(line)
    return "\n".join(lines)


def speed(ns: list[int], t_end: float = 2e-4) -> list[dict]:
    """Wall time of the explicit and the adaptive implicit schemes on the same short run
    (Fig. 5 parameters, three modes of amplitude 0.05-0.1), and the explicit cost
    extrapolated to t = 1 (its step is fixed, 0.03 Δs⁴)."""
    params = ImpurityParams(0.1, -1.0, 1.0, 3.0, 1.0)
    out = []
    for n in ns:
        c = unit_sphere(n)
        phi = legendre_field(c, {2: 0.05, 4: 0.1, 7: -0.05})
        row = {"n": n, "t_end": t_end}
        for method in ("explicit", "implicit"):
            t0 = time.perf_counter()
            run = simulate(params, c, phi, [0.0, t_end], method=method)
            row[f"{method}_s"] = time.perf_counter() - t0
            row[f"{method}_steps"] = run.stats["steps"]
        row["ratio"] = row["explicit_s"] / row["implicit_s"]
        row["explicit_s_to_t1"] = row["explicit_s"] / t_end
        out.append(row)
        print(
            f"N={n}, t={t_end:g}: "
            f"explicit {row['explicit_steps']} steps {row['explicit_s']:.2f} s, "
            f"implicit {row['implicit_steps']} steps {row['implicit_s']:.2f} s, "
            f"ratio {row['ratio']:.1f}; explicit to t = 1: {row['explicit_s_to_t1'] / 3600:.1f} h",
            flush=True,
        )
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, nargs="+", default=[32, 64], help="resolutions")
    ap.add_argument("--json", default=None, help="also write the rows as JSON")
    ap.add_argument("--speed", action="store_true", help="time explicit vs implicit")
    args = ap.parse_args()
    t0 = time.perf_counter()
    rows = rate_table(args.n)
    print(markdown(rows, args.n))
    err = {n: max(abs(r[f"err_{n}"]) for r in rows) for n in args.n}
    errc = {n: max(abs(r[f"err_corrected_{n}"]) for r in rows) for n in args.n}
    print("largest |error|:", {n: f"{100 * e:.2f} %" for n, e in err.items()})
    print("largest |error| corrected:", {n: f"{100 * e:.2f} %" for n, e in errc.items()})
    out = {"rows": rows}
    if args.speed:
        out["speed"] = speed([64, 120])
    print(f"wall time {time.perf_counter() - t0:.1f} s")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1, default=float)


if __name__ == "__main__":
    main()
