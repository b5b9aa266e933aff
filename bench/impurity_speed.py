"""The impurity integrator against a reference commit, side by side in one process.

Regenerates the cost table of docs/impurities.md:

    cd /work/main && PYTHONPATH=src .venv/bin/python bench/impurity_speed.py \
        [--ref REV] [--repeat 3] [--figures fig5 fig6 fig7 fig8 fig9] [--n 64]
        [--large fig6 --n-large 120] [--no-fig4] [--accuracy] [--json FILE]

The module ``vesicle.impurities`` of commit REV (default b822baa, whose adaptive steps
build two Jacobians and three sparse LUs each) is loaded next to the checked-out one
(``git show``; every other module is shared), and each job is run with both, alternately,
``--repeat`` times: CPU seconds of this process (``time.process_time``) per run, medians
and their ratio.  The jobs are those of workflow/rules/impurity.smk at the default config:

* ``fig4``: the 20 simulated rates of Fig. 4 (:func:`linear_mode_rate` at N = 32,
  l = 2-6, a2 = 1 and −2, λ = 0 and 2), compared rate by rate;
* ``figN``: :func:`run_from_noise` of Figs. 5-9 at N = ``--n`` to t = 1 with 121 frames and
  rtol = 1e-3, and ``--large`` at N = ``--n-large`` with 201 frames (the paper config);
  the summaries (:meth:`ImpurityRun.summary`) are compared key by key, and the energy
  frame by frame (where it falls and where it rises).

``--accuracy`` also runs the checked-out code at rtol = 1e-5 and gives the distance of both
rtol = 1e-3 runs from it (F at t = 1, the largest |Δφ| over the frames).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import vesicle.impurities as new_mod

#: the commit whose integrator is compared
REF = "b822baa"

#: (b, a2, a4, lam, d, c0, p) of Figs. 5-9 (workflow/rules/impurity.smk)
FIGURES = {
    "fig5": (0.1, -1.0, 1.0, 3.0, 1.0, 0.0, 0.0),
    "fig6": (0.1, 1.0, 1.0, 3.0, 1.0, 0.0, 0.0),
    "fig7": (0.1, 1.0, 1.0, 2.5, 1.0, 0.0, 0.0),
    "fig8": (0.05, 1.0, 1.0, 3.0, 1.0, 0.0, 0.0),
    "fig9": (0.1, 1.0, 1.0, 3.0, 1.0, 0.0, -40.0),
}

#: summary keys that must be equal
DISCRETE = (
    "status",
    "l_star_linear",
    "t_early",
    "t_saturated",
    "t_early_domains",
    "early_dominant_mode",
    "early_shape_dominant_mode",
    "early_domain_count",
    "late_dominant_mode",
    "late_shape_dominant_mode",
    "late_domain_count",
    "pattern_formed",
    "coarsened",
    "max_domain_count",
    "frames",
)

#: summary keys compared by their difference
CONTINUOUS = ("late_reduced_volume", "late_phi_max", "max_abs_phi_integral", "max_rel_area_error")


#: modules the reference imports, by their names before the split into layers
_MOVED = {
    "dynamics": "vesicle.model.dynamics",
    "gauge": "vesicle.model.gauge",
    "io": "vesicle.model.datasets",
    "geometry": "vesicle.model.geometry",
    "jacobian": "vesicle.numerics.jacobian",
    "operators": "vesicle.model.operators",
    "shapes": "vesicle.model.shapes",
    "spectra": "vesicle.impurities.spectra",
    "stability": "vesicle.impurities.linear_theory",
    "units": "vesicle.model.units",
}


def load_reference(rev: str):
    """vesicle.impurities as of commit ``rev``, as the module ``vesicle._impurities_ref``."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    src = subprocess.run(
        ["git", "-C", root, "show", f"{rev}:src/vesicle/impurities.py"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    path = os.path.join(tempfile.mkdtemp(), "impurities_ref.py")
    with open(path, "w") as fh:
        fh.write(src)
    # the reference imports its siblings by their names before the package was split into
    # layers (``from .geometry import ...``): the same modules of today, under those names
    for old, new in _MOVED.items():
        if importlib.util.find_spec(f"vesicle.{old}") is None:
            sys.modules[f"vesicle.{old}"] = importlib.import_module(new)
    spec = importlib.util.spec_from_file_location("vesicle._impurities_ref", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def fig4_rates(mod, n: int = 32) -> list[dict]:
    """The simulated rates drawn on Fig. 4 (workflow/scripts/impurity_figures.py)."""
    out = []
    for a2 in (1.0, -2.0):
        for lam in (0.0, 2.0):
            params = mod.ImpurityParams(0.1, a2, 1.0, lam, 1.0)
            for l in range(2, 7):
                out.append({"a2": a2, "lam": lam, **mod.linear_mode_rate(params, l, n)})
    return out


def noise_run(mod, fig: str, n: int, n_frames: int):
    return mod.run_from_noise(
        mod.ImpurityParams(*FIGURES[fig]), n=n, t_end=1.0, n_frames=n_frames, rtol=1e-3
    )


def timed(fn):
    t0 = time.process_time()
    out = fn()
    return time.process_time() - t0, out


def _free_energy(run):
    """F per frame (the code before named it ``energy``)."""
    dg = run.diagnostics
    return dg["free_energy"] if "free_energy" in dg else dg["energy"]


def compare_runs(old, new) -> dict:
    """Agreement of two ImpurityRun: the discrete summary keys, the continuous ones, and the
    energy frame by frame."""
    so, sn = old.summary(), new.summary()
    differ = [k for k in DISCRETE if so.get(k) != sn.get(k)]
    cont = {k: (so[k], sn[k]) for k in CONTINUOUS}
    eo, en = _free_energy(old), _free_energy(new)
    same_frames = len(eo) == len(en)
    falls_o = np.diff(eo) <= 0
    falls_n = np.diff(en) <= 0 if same_frames else falls_o
    dc_o, dc_n = old.diagnostics["domain_count"], new.diagnostics["domain_count"]
    return {
        "discrete_differ": differ,
        "domain_count_frames_differ": int(np.count_nonzero(dc_o != dc_n)) if same_frames else -1,
        "energy_max": (float(np.max(eo)), float(np.max(en))),
        "continuous": cont,
        "energy_max_diff": float(np.max(np.abs(eo - en))) if same_frames else float("nan"),
        "energy_end": (float(eo[-1]), float(en[-1])),
        "energy_rises": (int(np.count_nonzero(~falls_o)), int(np.count_nonzero(~falls_n))),
        "energy_pattern_same": bool(same_frames and np.array_equal(falls_o, falls_n)),
        "steps": (so.get("steps"), sn.get("steps")),
        "rejected": (so.get("rejected"), sn.get("rejected")),
        "jacobians": (2 * (so["steps"] + so["rejected"]), sn.get("jacobians")),
        "summary_old": {k: so.get(k) for k in DISCRETE},
    }


def compare_rates(old: list[dict], new: list[dict]) -> dict:
    scale = [max(abs(r["beta_plus"]), 1.0) for r in old]
    diff = [abs(a["measured"] - b["measured"]) / s for a, b, s in zip(old, new, scale)]
    err_o = [abs(r["rel_error"]) for r in old]
    err_n = [abs(r["rel_error"]) for r in new]
    return {
        "max_rel_diff": float(max(diff)),
        "max_rel_error": (float(max(err_o)), float(max(err_n))),
        "rates": [
            (r["a2"], r["lam"], r["l"], r["beta_plus"], r["measured"], q["measured"])
            for r, q in zip(old, new)
        ],
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ref", default=REF, help="commit of the reference integrator")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--figures", nargs="*", default=sorted(FIGURES), choices=sorted(FIGURES))
    ap.add_argument("--n", type=int, default=64)
    ap.add_argument("--n-frames", type=int, default=121)
    ap.add_argument("--large", nargs="*", default=["fig6"], choices=sorted(FIGURES))
    ap.add_argument("--n-large", type=int, default=120)
    ap.add_argument("--n-frames-large", type=int, default=201)
    ap.add_argument("--no-fig4", action="store_true")
    ap.add_argument("--accuracy", action="store_true", help="distance from an rtol = 1e-5 run")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)

    old_mod = load_reference(args.ref)
    jobs = []
    if not args.no_fig4:
        jobs.append(("fig4", 32, lambda m: fig4_rates(m)))
    for fig in args.figures:
        jobs.append((fig, args.n, lambda m, f=fig: noise_run(m, f, args.n, args.n_frames)))
    for fig in args.large:
        jobs.append(
            (fig, args.n_large, lambda m, f=fig: noise_run(m, f, args.n_large, args.n_frames_large))
        )

    rows = []
    for name, n, job in jobs:
        times = {"old": [], "new": []}
        results = {}
        for _ in range(args.repeat):
            for tag, mod in (("old", old_mod), ("new", new_mod)):
                t, res = timed(lambda mod=mod, job=job: job(mod))
                times[tag].append(t)
                results[tag] = res
        row = {
            "job": name,
            "n": n,
            "old_s": statistics.median(times["old"]),
            "new_s": statistics.median(times["new"]),
            "times": times,
        }
        row["ratio"] = row["old_s"] / row["new_s"]
        if name == "fig4":
            row["agreement"] = compare_rates(results["old"], results["new"])
            a = row["agreement"]
            agree = (
                f"rates within {a['max_rel_diff']:.1e} of max(|β+|, 1); largest error vs Eq. 26 "
                f"{100 * a['max_rel_error'][0]:.2f} % / {100 * a['max_rel_error'][1]:.2f} %"
            )
        else:
            a = compare_runs(results["old"], results["new"])
            row["agreement"] = a
            if args.accuracy:
                ref = new_mod.run_from_noise(
                    new_mod.ImpurityParams(*FIGURES[name]),
                    n=n,
                    t_end=1.0,
                    n_frames=len(results["new"].times),
                    rtol=1e-5,
                )
                e_ref = _free_energy(ref)[-1]
                row["accuracy"] = {
                    tag: {
                        "energy_end_error": float(_free_energy(results[tag])[-1] - e_ref),
                        "max_phi_diff": float(np.max(np.abs(results[tag].phi - ref.phi))),
                    }
                    for tag in ("old", "new")
                }
            same = "summaries agree" if not a["discrete_differ"] else "DIFFER: "
            agree = (
                same
                + ", ".join(a["discrete_differ"])
                + f"; domain counts differ in {a['domain_count_frames_differ']} of "
                f"{len(results['new'].times)} frames; F(t=1) {a['energy_end'][0]:.4f} / "
                f"{a['energy_end'][1]:.4f}, rises in "
                f"{a['energy_rises'][0]} / {a['energy_rises'][1]} frames"
                + (" (same frames)" if a["energy_pattern_same"] else " (OTHER FRAMES)")
                + f"; steps {a['steps'][0]} / {a['steps'][1]}, Jacobians {a['jacobians'][0]}"
                f" / {a['jacobians'][1]}"
            )
        row["text"] = agree
        rows.append(row)
        print(
            f"{name:5s} N = {n:3d}: old {row['old_s']:6.2f} s, new {row['new_s']:6.2f} s, "
            f"ratio {row['ratio']:5.2f}; {agree}",
            flush=True,
        )
        if "accuracy" in row:
            acc = row["accuracy"]
            print(
                f"      vs rtol = 1e-5: F(t=1) off by {acc['old']['energy_end_error']:+.4f} / "
                f"{acc['new']['energy_end_error']:+.4f}, max |Δφ| {acc['old']['max_phi_diff']:.3f}"
                f" / {acc['new']['max_phi_diff']:.3f}",
                flush=True,
            )

    print("\n| job | N | reference s | new s | ratio | agreement |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['job']} | {r['n']} | {r['old_s']:.2f} | {r['new_s']:.2f} | {r['ratio']:.1f} | "
            f"{r['text']} |"
        )
    small = [r for r in rows if r["job"] == "fig4" or r["n"] == args.n]
    if small:
        tot_o = sum(r["old_s"] for r in small)
        tot_n = sum(r["new_s"] for r in small)
        print(
            f"\nFig. 4 and Figs. 5-9 at N = {args.n}: {tot_o:.1f} s against {tot_n:.1f} s "
            f"(ratio {tot_o / tot_n:.1f}), medians of {args.repeat}"
        )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1, default=float)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
