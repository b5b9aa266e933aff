"""The numbers of docs/rod.md: the rod filament of Sec. 3 at N = 60, 120, 240.

    PYTHONPATH=src python bench/rod_convergence.py [--n 60 120 240] [--out DIR]
    PYTHONPATH=src python bench/rod_convergence.py --table --n 60 120 240 480 [--v 0.95]

``--table`` prints only the convergence table of docs/rod.md: energy and forces of a set
of points (v from 0.6 to 0.95, ℓ up to 7, both starts) at each N, with the observed order
and the Richardson extrapolation from the last three N.

For every N it computes

* v = 0.7: the rod's branch file (:func:`vesicle.filaments.rod.branches.compute`, every requested
  ℓ from 3.5 to 7 in steps of 0.05 a target) and its symmetric and asymmetric grids
  (:func:`vesicle.filaments.rod.branches.grid`), with the four force estimates, E_asym − E_sym, the
  special points of :func:`vesicle.filaments.special_points.rod_points` (ℓ_free, ℓ_protrusion, the
  branch point, the energy crossing, the metastable end) and ℓ_c by the grid criteria of
  docs/rod.md (curvature, lines, neck) for every force estimate;
* p = −80 (area and pressure fixed): the branch file of the symmetric branch with
  targets from ℓ = 2 to 5 in steps of 0.05, the maximum of each force estimate on the
  grid (parabola through the largest value and its neighbours) and the located force
  maximum (``ell_force_max``, ``force_max`` of :func:`vesicle.filaments.special_points.rod_points`);
* the bulb and tube radii of the one-tube shape at ℓ = 6, 7, 8, 9 against the Sec. 3
  formulas (:func:`vesicle.filaments.rod.relax_rod`);

writes the branch files and the grids as netCDF and all numbers as JSON into ``--out``
(default ``bench/out``), and prints the tables of docs/rod.md (Markdown).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

from vesicle.filaments import special_points
from vesicle.filaments.rod import BRANCH_INITS, MORPHOLOGIES, analyse, relax_rod
from vesicle.filaments.rod import branches as rod_branches
from vesicle.model.datasets import jsonable, status_code, write_netcdf
from vesicle.model.dynamics import Problem
from vesicle.model.gauge import Gauge
from vesicle.model.limits import capped_cylinder_ell

#: the four force estimates of the tables (multiplier / axial / 2 dG/dℓ / Eq. 15)
FORCES = ("force_multiplier", "force_axial", "force_energy", "force_eq15")
FORCE_LABELS = {
    "force_multiplier": "multiplier",
    "force_axial": "axial",
    "force_energy": "2 dE/dℓ",
    "force_eq15": "Eq. 15",
}
TABLE_ELLS = (3.9, 4.0, 4.2, 4.4, 4.6, 4.8, 5.0, 5.5, 6.0, 6.5, 7.0)
TUBE_ELLS = (6.0, 7.0, 8.0, 9.0)
#: the ℓ_c criteria on a grid of states (docs/rod.md, "Critical protrusion length")
CRITERIA = ("curvature", "lines", "neck")
#: the located special lengths reported (keys of
# :func:`vesicle.filaments.special_points.rod_points`)
LOCATED = (
    "ell_free",
    "ell_protrusion",
    "ell_branch_point",
    "ell_energy_crossing",
    "ell_metastable_end",
)
#: wall-time budget of one branch file, seconds
MAX_WALL = 1800.0
PROTRUDED = (
    MORPHOLOGIES.index("symmetric_protrusions"),
    MORPHOLOGIES.index("asymmetric_protrusion"),
)


def _good(ds):
    return ds["status"].values == status_code("converged")


def _num(x) -> float:
    return math.nan if x is None else float(x)


def _maximum(ell, f):
    """(ℓ, f) at the maximum of f: parabola through the largest sample and its neighbours."""
    ok = np.isfinite(f)
    ell, f = ell[ok], f[ok]
    k = int(np.argmax(f))
    if k == 0 or k == len(f) - 1:
        return float(ell[k]), float(f[k])
    a, b, c = np.polyfit(ell[k - 1 : k + 2] - ell[k], f[k - 1 : k + 2], 2)
    x = -b / (2 * a)
    return float(ell[k] + x), float(c - b * b / (4 * a))


# --------------------------------------------------------------------------- ℓ_c on a grid
# The grid criteria of docs/rod.md ("Critical protrusion length"): read from f(ℓ) at the
# grid's states, not located on the branch.  The located ℓ_c of the package is
# ``ell_protrusion`` (vesicle.filaments.special_points).


def _most_negative_curvature(ell: np.ndarray, f: np.ndarray, after: float) -> float:
    """Vertex of the parabola through the three-point second differences of f around their
    minimum (at interior points beyond ``after``): sub-grid location of the most negative
    f''(ℓ); NaN if there is no interior point beyond ``after``."""
    h1, h2 = np.diff(ell)[:-1], np.diff(ell)[1:]
    d2 = 2.0 * (h1 * f[2:] - (h1 + h2) * f[1:-1] + h2 * f[:-2]) / (h1 * h2 * (h1 + h2))
    x = ell[1:-1]
    ok = x >= after - 1e-12
    if ok.sum() < 1:
        return math.nan
    k = int(np.flatnonzero(ok)[np.argmin(d2[ok])])
    if k == 0 or k == len(x) - 1:
        return float(x[k])
    xs, ys = x[k - 1 : k + 2], d2[k - 1 : k + 2]
    a, b, _ = np.polyfit(xs - xs[1], ys, 2)
    if a <= 0:
        return float(x[k])
    return float(np.clip(xs[1] - b / (2.0 * a), xs[0], xs[2]))


def grid_critical_lengths(ds, force: str) -> dict[str, float]:
    """ℓ_c on the symmetric grid ``ds`` by each criterion of docs/rod.md (NaN where one
    does not apply), from the converged states and the force estimate ``force``:

    ``curvature``: the ℓ of the most negative f''(ℓ) of the pushed states (f > 0), from
    three-point second differences beyond the steepest point of a cubic spline through
    f(ℓ), refined by a parabola through the minimum; ``lines``: the intersection of the
    spline's tangents at the steepest point and at the mildest point beyond it (the last
    grid interval left out); ``neck``: the first ℓ whose state has a protrusion."""
    good = _good(ds) & np.isfinite(ds[force].values)
    ell = np.asarray(ds["ell"].values, float)[good]
    f = np.asarray(ds[force].values, float)[good]
    morph = np.asarray(ds["morphology"].values)[good]
    order = np.argsort(ell)
    ell, f, morph = ell[order], f[order], morph[order]
    out = dict.fromkeys(CRITERIA, math.nan)
    prot = np.isin(morph, PROTRUDED)
    if prot.any():
        out["neck"] = float(ell[int(np.argmax(prot))])
    pushed = f > 0
    ell, f = ell[pushed], f[pushed]
    if len(ell) < 5:
        return out
    spline = CubicSpline(ell, f)
    fine = np.linspace(ell[0], ell[-1], 4001)
    slope = spline(fine, 1)
    i_steep = int(np.argmax(slope))
    hi = len(fine) - max(1, len(fine) // (len(ell) - 1))  # leave the last interval out
    if hi <= i_steep + 1:
        return out
    out["curvature"] = _most_negative_curvature(ell, f, float(fine[i_steep]))
    i_mild = i_steep + int(np.argmin(slope[i_steep:hi]))
    s1, s2 = slope[i_steep], slope[i_mild]
    if s1 > s2:
        x1, y1 = fine[i_steep], float(spline(fine[i_steep]))
        x2, y2 = fine[i_mild], float(spline(fine[i_mild]))
        out["lines"] = float((y2 - y1 + s1 * x1 - s2 * x2) / (s1 - s2))
    return out


# --------------------------------------------------------------------------- the runs


def _located(points: dict) -> dict:
    out = {k: _num(points.get(k)) for k in LOCATED}
    out["branch_point_type"] = points.get("branch_point_type")
    out["energy_crossing_method"] = points.get("energy_crossing_method")
    return out


def v07(n: int, out: Path) -> dict:
    ells = np.round(np.arange(3.5, 7.0 + 1e-9, 0.05), 10)
    t0 = time.perf_counter()
    branches = rod_branches.compute(0.7, n=n, targets=ells, max_wall=MAX_WALL)
    res = {"wall_compute": time.perf_counter() - t0}
    write_netcdf(branches, out / f"rod_v07_branches_N{n}.nc")
    grids = rod_branches.grid(branches, ells, BRANCH_INITS)
    res["wall"] = time.perf_counter() - t0
    for init, ds in grids.items():
        write_netcdf(ds, out / f"rod_v07_{init}_N{n}.nc")
        res[f"{init}_failed"] = int((~_good(ds)).sum())
    sym, asym = grids["symmetric"], grids["asymmetric"]
    points = special_points.rod_points(branches)
    res["located"] = _located(points)
    res["free_length"] = float(branches.attrs["free_pole_distance"])
    res["capped_cylinder_length"] = capped_cylinder_ell(0.7)
    res["table"] = {}
    for ell in TABLE_ELLS:
        row = {}
        for name, ds in (("sym", sym), ("asym", asym)):
            d = ds.sel(ell=ell)
            for f in ("force", *FORCES, "energy"):
                row[f"{name}_{f}"] = float(d[f])
            row[f"{name}_morphology"] = int(d["morphology"])
            row[f"{name}_asymmetry"] = float(d["asymmetry"])
            row[f"{name}_one_tube_branch"] = int(d["one_tube_branch"])
        row["dE"] = row["asym_energy"] - row["sym_energy"]
        res["table"][f"{ell:.2f}"] = row
    res["ell_c"] = {f: grid_critical_lengths(sym, f) for f in FORCES}
    de = (asym["energy"] - sym["energy"]).where(_good(asym) & _good(sym))
    one = asym["one_tube_branch"].values == 1
    res["one_tube_from"] = float(asym["ell"].values[one].min()) if one.any() else math.nan
    k = int(np.nanargmin(de.values))
    res["dE_min"] = {"ell": float(de["ell"].values[k]), "dE": float(de.values[k])}
    # the first + to − sign change of E_asym − E_sym on the grid (linear interpolation);
    # the located crossing is res["located"]["ell_energy_crossing"]
    res["dE_crossing"] = special_points.sign_change(de["ell"].values, de.values, rising=False)
    return res


def p80(n: int, out: Path) -> dict:
    ells = np.round(np.arange(2.0, 5.0 + 1e-9, 0.05), 10)
    t0 = time.perf_counter()
    branches = rod_branches.compute(
        pressure=-80.0,
        n=n,
        targets=ells,
        ell_max=float(ells[-1]),
        one_tube=False,
        seeded=False,
        max_wall=MAX_WALL,
    )
    write_netcdf(branches, out / f"rod_p80_branches_N{n}.nc")
    ds = rod_branches.grid(branches, ells, ["symmetric"])["symmetric"]
    write_netcdf(ds, out / f"rod_p80_N{n}.nc")
    good = _good(ds)
    res = {"wall": time.perf_counter() - t0, "failed": int((~good).sum())}
    ell = ds["ell"].values[good]
    for f in FORCES:
        where, fmax = _maximum(ell, ds[f].values[good])
        res[f] = {"ell_max": where, "f_max": fmax, "f_end": float(ds[f].values[good][-1])}
    points = special_points.rod_points(branches)
    res["located"] = {
        k: _num(points.get(k)) for k in ("ell_force_max", "force_max", "force_multiplier_max")
    }
    prot = np.isin(ds["morphology"].values[good], PROTRUDED)
    res["ell_protrusion"] = float(ell[prot][0]) if prot.any() else math.nan
    res["sigma_end"] = float(ds["sigma"].values[good][-1])
    res["tether_force"] = math.sqrt(2.0 * res["sigma_end"]) / 2.0
    return res


def tubes(n: int) -> dict:
    res = {}
    for ell in TUBE_ELLS:
        r = relax_rod(Problem(mode="area_volume", v=0.7, rod=ell), init="asymmetric", n=n)
        a = analyse(r)
        res[f"{ell:.1f}"] = {
            k: a[k]
            for k in (
                "morphology",
                "bulb_radius",
                "bulb_radius_sec3",
                "tube_radius",
                "tube_radius_sec3",
                "tube_length",
                "force",
                "force_axial",
            )
        }
        res[f"{ell:.1f}"]["tether_radius"] = 1.0 / math.sqrt(2.0 * r.sigma)
        res[f"{ell:.1f}"]["status"] = r.status
    return res


def _fmt(x: float, spec: str) -> str:
    return "–" if not math.isfinite(x) else format(x, spec)


def _header(ns, first: str) -> list[str]:
    return [
        f"| {first} | " + " | ".join(f"N = {n}" for n in ns) + " |",
        "|---|" + "---|" * len(ns),
    ]


def markdown(results: dict) -> str:
    ns = sorted(results, key=int)
    lines = []
    have = {part: all(part in results[n] for n in ns) for part in ("v07", "p80", "tubes")}
    if have["v07"]:
        lines += ["### v = 0.7, symmetric branch: f(ℓ) (multiplier / axial / 2dE/dℓ / Eq. 15)", ""]
        lines += _header(ns, "ℓ")
        for ell in TABLE_ELLS:
            key = f"{ell:.2f}"
            cells = []
            for n in ns:
                row = results[n]["v07"]["table"][key]
                cells.append(" / ".join(_fmt(row["sym_" + f], ".3f") for f in FORCES))
            lines.append(f"| {ell:.2f} | " + " | ".join(cells) + " |")
        lines += ["", "### v = 0.7, asymmetric branch (one tube): f(ℓ), same cells", ""]
        lines += _header(ns, "ℓ")
        for ell in TABLE_ELLS:
            key = f"{ell:.2f}"
            rows = [results[n]["v07"]["table"][key] for n in ns]
            if not all(r["asym_one_tube_branch"] == 1 for r in rows):
                continue
            cells = [" / ".join(_fmt(r["asym_" + f], ".3f") for f in FORCES) for r in rows]
            lines.append(f"| {ell:.2f} | " + " | ".join(cells) + " |")
        lines += ["", "### ℓ_c at v = 0.7 on the 0.05 grid (curvature / lines / neck)", ""]
        lines += _header(ns, "force used")
        for f in FORCES:
            cells = []
            for n in ns:
                c = results[n]["v07"]["ell_c"][f]
                cells.append(
                    " / ".join(_fmt(c[m], ".2f" if m == "neck" else ".3f") for m in CRITERIA)
                )
            lines.append(f"| {FORCE_LABELS[f]} | " + " | ".join(cells) + " |")
        lines += ["", "### v = 0.7, located (vesicle.filaments.special_points.rod_points)", ""]
        lines += _header(ns, "")
        for key in LOCATED:
            cells = [_fmt(results[n]["v07"]["located"][key], ".7f") for n in ns]
            lines.append(f"| `{key}` | " + " | ".join(cells) + " |")
        cells = [str(results[n]["v07"]["located"]["branch_point_type"]) for n in ns]
        lines.append("| `branch_point_type` | " + " | ".join(cells) + " |")
        lines += ["", "### E_asym − E_sym at v = 0.7", ""]
        lines += _header(ns, "ℓ")
        for ell in TABLE_ELLS:
            key = f"{ell:.2f}"
            cells = [_fmt(results[n]["v07"]["table"][key]["dE"], "+.5f") for n in ns]
            lines.append(f"| {ell:.2f} | " + " | ".join(cells) + " |")
        cells = [_fmt(results[n]["v07"]["one_tube_from"], ".2f") for n in ns]
        lines.append("| one tube from ℓ | " + " | ".join(cells) + " |")
        cells = [_fmt(results[n]["v07"]["dE_crossing"], ".3f") for n in ns]
        lines.append("| + to − on the grid | " + " | ".join(cells) + " |")
    if have["p80"]:
        lines += ["", "### p = −80: maximum force (ℓ at max, f_max)", ""]
        lines += _header(ns, "force")
        for f in FORCES:
            cells = []
            for n in ns:
                d = results[n]["p80"][f]
                cells.append(f"{d['ell_max']:.3f}, {d['f_max']:.3f}")
            lines.append(f"| {FORCE_LABELS[f]} | " + " | ".join(cells) + " |")
        cells = []
        for n in ns:
            d = results[n]["p80"]["located"]
            cells.append(f"{_fmt(d['ell_force_max'], '.3f')}, {_fmt(d['force_max'], '.3f')}")
        lines.append("| located (`ell_force_max`, `force_max`) | " + " | ".join(cells) + " |")
    if have["tubes"]:
        lines += ["", "### one tube at v = 0.7: bulb and tube radii", ""]
        lines.append("| ℓ | N | ρ_max | v^(1/3) | r_tube | 2(1−v^(2/3))/ℓ′ | 1/√(2σ) |")
        lines.append("|---|---|---|---|---|---|---|")
        for n in ns:
            for ell in TUBE_ELLS:
                d = results[n]["tubes"][f"{ell:.1f}"]
                lines.append(
                    f"| {ell:.1f} | {n} | {d['bulb_radius']:.4f} | {d['bulb_radius_sec3']:.4f} | "
                    f"{d['tube_radius']:.4f} | {d['tube_radius_sec3']:.4f} | "
                    f"{d['tether_radius']:.4f} |"
                )
    return "\n".join(lines)


#: (v, ℓ, init) of the convergence table (``--table``)
TABLE_POINTS = (
    (0.6, 5.0, "prolate"),
    (0.7, 4.6, "prolate"),
    (0.7, 6.0, "asymmetric"),
    (0.8, 5.5, "prolate"),
    (0.85, 6.0, "prolate"),
    (0.85, 6.0, "asymmetric"),
    (0.9, 6.0, "prolate"),
    (0.9, 6.0, "asymmetric"),
    (0.95, 7.0, "prolate"),
    (0.95, 7.0, "asymmetric"),
)
TABLE_QUANTITIES = ("energy", "force", "force_axial", "force_multiplier", "force_eq15")


def richardson(values) -> tuple[float, float]:
    """(observed order, extrapolated value) from the last three of values at N doubling:
    p = log2((x1 − x2)/(x2 − x3)), x∞ = x3 + (x3 − x2)/(2^p − 1) (NaN when the
    differences do not shrink)."""
    x1, x2, x3 = values[-3:]
    d1, d2 = x1 - x2, x2 - x3
    if not (math.isfinite(d1) and math.isfinite(d2)) or d2 == 0.0 or d1 / d2 <= 1.0:
        return math.nan, math.nan
    order = math.log2(d1 / d2)
    return order, x3 - d2 / (2.0**order - 1.0)


def convergence_table(ns, gauge: Gauge | None = None, only_v=None) -> tuple[list[dict], str]:
    """Every point of TABLE_POINTS (those of the reduced volumes ``only_v`` if given)
    relaxed from its start at each N (rod.relax_rod, with ``gauge`` or the rod's default),
    its energy and forces, the observed order, the Richardson extrapolation and the
    relative distance of N = 120 from it; rows and the Markdown table."""
    rows = []
    for v, ell, init in TABLE_POINTS:
        if only_v and not any(abs(v - w) < 1e-9 for w in only_v):
            continue
        per_n = {}
        for n in ns:
            t0 = time.perf_counter()
            res = relax_rod(Problem(mode="area_volume", v=v, rod=ell, gauge=gauge), init=init, n=n)
            a = analyse(res) if res.converged else {}
            per_n[n] = {q: float(a.get(q, math.nan)) for q in TABLE_QUANTITIES}
            per_n[n]["status"] = res.status
            per_n[n]["morphology"] = a.get("morphology", "")
            per_n[n]["wall"] = time.perf_counter() - t0
            print(
                f"v = {v}, l = {ell}, {init}, N = {n}: {res.status} "
                f"E = {per_n[n]['energy']:.8f} ({per_n[n]['wall']:.1f} s)",
                flush=True,
            )
        for q in TABLE_QUANTITIES:
            vals = [per_n[n][q] for n in ns]
            order, ext = richardson(vals)
            at120 = per_n[120][q] if 120 in per_n else math.nan
            rows.append(
                {
                    "v": v,
                    "ell": ell,
                    "init": init,
                    "quantity": q,
                    "values": vals,
                    "order": order,
                    "extrapolated": ext,
                    "rel_err_120": abs(at120 / ext - 1.0) if ext else math.nan,
                    "morphology": per_n[ns[-1]]["morphology"],
                }
            )
    head = (
        "| v | ℓ | start | quantity | "
        + " | ".join(f"N = {n}" for n in ns)
        + " | order | N → ∞ | rel. err. N = 120 |"
    )
    lines = [head, "|---" * (len(ns) + 7) + "|"]
    for r in rows:
        cells = " | ".join(f"{x:.7g}" for x in r["values"])
        lines.append(
            f"| {r['v']} | {r['ell']} | {r['init']} | {r['quantity']} | {cells} | "
            f"{r['order']:.2f} | {r['extrapolated']:.8g} | {r['rel_err_120']:.1e} |"
        )
    return rows, "\n".join(lines)


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, nargs="+", default=[60, 120, 240])
    p.add_argument("--out", type=Path, default=Path("bench/out"))
    p.add_argument("--skip", nargs="*", default=[], choices=["v07", "p80", "tubes"])
    p.add_argument(
        "--table",
        action="store_true",
        help="only the convergence table of energy and forces at N = 60, 120, 240, 480",
    )
    p.add_argument(
        "--gauge",
        type=float,
        nargs="+",
        metavar="A B W [P [NB]]",
        help="with --table: the adaptive gauge's strength a, axis grading b and width w, "
        "optionally the floor exponent p and N_b, below which b grows as b N_b/N "
        "(default: vesicle.model.gauge.POINT_LOAD)",
    )
    p.add_argument(
        "--v",
        type=float,
        nargs="+",
        help="with --table: only the table points of these reduced volumes",
    )
    args = p.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    if args.table:
        ns = args.n if len(args.n) >= 3 else [60, 120, 240, 480]
        gauge = None
        if args.gauge:
            if not 3 <= len(args.gauge) <= 5:
                p.error("--gauge takes A B W [P [NB]]: 3 to 5 numbers")
            a, b, w, *rest = args.gauge
            extra = dict(zip(("floor", "axis_n"), rest))
            if "axis_n" in extra:
                extra["axis_n"] = int(extra["axis_n"])
            gauge = Gauge(strength=a, axis=b, width=w, **extra)
            print(f"gauge: {gauge.label()}")
        rows, table = convergence_table(ns, gauge, args.v)
        (args.out / "rod_table.json").write_text(json.dumps(rows, indent=1))
        print(table)
        return
    results = {}
    for n in args.n:
        t0 = time.perf_counter()
        results[n] = {}
        if "v07" not in args.skip:
            results[n]["v07"] = v07(n, args.out)
        if "p80" not in args.skip:
            results[n]["p80"] = p80(n, args.out)
        if "tubes" not in args.skip:
            results[n]["tubes"] = tubes(n)
        results[n]["wall"] = time.perf_counter() - t0
        print(f"N = {n}: {results[n]['wall']:.0f} s", flush=True)
    (args.out / "rod_convergence.json").write_text(
        json.dumps(jsonable(results), indent=1, default=str)
    )
    print(markdown(results))


if __name__ == "__main__":
    main()
