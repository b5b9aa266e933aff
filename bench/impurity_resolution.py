"""Do the late-stage shapes of the impurity runs (Figs. 5-9) depend on the resolution?

Runs the named figures from the same noisy sphere (the Legendre amplitudes of the start do
not depend on N) at each N with the adaptive gauge, and compares, frame by frame on a
common time grid, the domain count, the dominant mode of φ, the energy and the shape, and
at t_end the meridian itself (the largest distance between the N-node and the 2N-node
meridians, both resampled at equal arclength fractions):

    cd /work/main && PYTHONPATH=src .venv/bin/python bench/impurity_resolution.py \
        [--figures fig5 fig6] [--n 64 128] [--t-end 1.0] [--json FILE]

Runs of the different N are independent; each prints its wall time.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from vesicle.impurities import ImpurityParams, run_from_noise
from vesicle.model.geometry import Geometry

#: the parameter sets of Figs. 5-9 (b, a2, a4, lam, d, c0, p)
FIGURES = {
    "fig5": (0.1, -1.0, 1.0, 3.0, 1.0, 0.0, 0.0),
    "fig6": (0.1, 1.0, 1.0, 3.0, 1.0, 0.0, 0.0),
    "fig7": (0.1, 1.0, 1.0, 2.5, 1.0, 0.0, 0.0),
    "fig8": (0.05, 1.0, 1.0, 3.0, 1.0, 0.0, 0.0),
    "fig9": (0.1, 1.0, 1.0, 3.0, 1.0, 0.0, -40.0),
}

#: frames compared (fractions of t_end, on the log-spaced frame grid's common times)
CHECK_TIMES = (0.01, 0.03, 0.1, 0.3, 1.0)


def _resampled(rho: np.ndarray, z: np.ndarray, m: int = 400) -> np.ndarray:
    """(m, 2) points of the meridian at equal fractions of its arclength, from the bottom
    pole (polygon arclength: enough to compare two meridians at the 1e-3 level)."""
    seg = np.hypot(np.diff(rho), np.diff(z))
    s = np.concatenate([[0.0], np.cumsum(seg)])
    t = np.linspace(0.0, s[-1], m)
    return np.column_stack([np.interp(t, s, rho), np.interp(t, s, z - 0.5 * (z[0] + z[-1]))])


def _frame(run, t: float) -> int:
    return int(np.argmin(np.abs(run.times - t)))


def run_one(fig: str, n: int, t_end: float, n_frames: int) -> dict:
    b, a2, a4, lam, d, c0, p = FIGURES[fig]
    params = ImpurityParams(b=b, a2=a2, a4=a4, lam=lam, d=d, c0=c0, p=p)
    t0 = time.perf_counter()
    run = run_from_noise(params, n=n, t_end=t_end, n_frames=n_frames)
    wall = time.perf_counter() - t0
    dg = run.diagnostics
    frames = {}
    for frac in CHECK_TIMES:
        i = _frame(run, frac * t_end)
        geo = Geometry(run.rho[i], run.z[i])
        frames[f"{run.times[i]:.4g}"] = {
            "domains": int(dg["domain_count"][i]),
            "mode": int(dg["dominant_mode"][i]),
            "free_energy": float(dg["free_energy"][i]),
            "pole_distance": float(geo.pole_distance),
            "max_rho": float(np.max(run.rho[i])),
        }
    summary = run.summary()
    return {
        "figure": fig,
        "n": n,
        "status": run.status,
        "wall_s": wall,
        "steps": run.stats.get("steps"),
        "early_domains": summary.get("early_domain_count"),
        "frames": frames,
        "_last": (run.rho[-1].copy(), run.z[-1].copy(), float(run.times[-1])),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--figures", nargs="+", default=["fig5", "fig6"], choices=sorted(FIGURES))
    ap.add_argument("--n", nargs="+", type=int, default=[64, 128])
    ap.add_argument("--t-end", type=float, default=1.0)
    ap.add_argument("--n-frames", type=int, default=121)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)

    out = []
    for fig in args.figures:
        runs = [run_one(fig, n, args.t_end, args.n_frames) for n in args.n]
        print(f"\n{fig}: {FIGURES[fig]}")
        for r in runs:
            print(
                f"  N = {r['n']:4d}  status {r['status']:<10s} wall {r['wall_s']:7.1f} s  "
                f"steps {r['steps']}  early domains {r['early_domains']}"
            )
        print(f"  {'t':>8s} " + " ".join(f"{'N=' + str(r['n']):>40s}" for r in runs))
        for k in runs[0]["frames"]:
            cells = []
            for r in runs:
                f = r["frames"].get(k) or next(iter(r["frames"].values()))
                cells.append(
                    f"dom {f['domains']:2d} l {f['mode']:2d} F {f['free_energy']:+.5f} "
                    f"d {f['pole_distance']:.4f}"
                )
            print(f"  {k:>8s} " + " ".join(f"{c:>40s}" for c in cells))
        ref = runs[-1]["_last"]
        for r in runs[:-1]:
            a = _resampled(*r["_last"][:2])
            b = _resampled(*ref[:2])
            dist = float(np.max(np.hypot(*(a - b).T)))
            r["meridian_distance_to_finest"] = dist
            print(f"  t_end meridian: max distance N = {r['n']} vs N = {runs[-1]['n']}: {dist:.3e}")
        for r in runs:
            r.pop("_last")
        out.extend(runs)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
