"""Figs. 3a and 3b of the paper (Sec. 4): a vesicle holding a ring of radius r at v = 0.7.

``data`` mode follows the prolate and the oblate branches over the ring radii with
:func:`vesicle.ring.ring_branch` and writes them, with dims ``(init, r, s)``, plus the
summary numbers (the crossing radius, the ends of the branches, the force-free shapes),
to one netCDF file.

``full`` mode follows each branch whole, through its folds, by pseudo-arclength
continuation (:func:`vesicle.ring.ring_branch_full`), with its located special points
(folds, branch points, force zeros) and the located r_c
(:func:`vesicle.boundaries.ring_boundaries`), dims ``(init, point, s)`` and
``(init, special)``, into a second file (``results/ring/fig3a_full.nc``).

``figures`` mode draws from the two files

* Fig. 3a: the bending energy E(r) on the prolate (circles) and oblate (triangles)
  branches at the grid radii (filled: linearly stable, open: unstable to a
  mirror-antisymmetric mode), the whole branches as lines through their folds (solid
  stable; dashed unstable to an antisymmetric mode; dash-dotted unstable to a symmetric
  mode, past a fold), every located special point (folds X, branch points stars, force
  zeros diamonds, r_c a circle) and the geometric limits.
* Fig. 3b: the ring force f(r) (the Lagrange multiplier, solid), 2 dE/dr along the
  branch (dashed) and twice Eq. (ring2) as printed (dotted; the printed formula counts one
  side of the ring, so it estimates f/2).

Both with the computed meridian shapes of chosen states drawn above the plot.

Usable from Snakemake (``script:``, ``snakemake.params.mode``) or as::

    python ring_figures.py data out.nc [--v V] [--n N]
    python ring_figures.py full fig3a_full.nc [--v V] [--n N]
    python ring_figures.py figures in.nc fig3a.png fig3a.pdf fig3b.png fig3b.pdf \
        [--full fig3a_full.nc]

(the other settings, and the defaults of ``--v`` and ``--n``, are those of a config that
names no key: the schema's, :func:`default_jobs`).
"""

import argparse
import json
import logging
import string
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr
from matplotlib.gridspec import GridSpec

from vesicle import boundaries, limits, ring
from vesicle.io import STATUS_FLAGS, logged, provenance, status_code, write_netcdf
from vesicle.sweep import grid_from_spec
from vesicle.viewer import stability_segments

log = logging.getLogger("ring_figures")

_CONVERGED = status_code("converged")
_STYLE = {
    "prolate": {"color": "#1f78b4", "marker": "o"},
    "oblate": {"color": "#e66101", "marker": "^"},
}

#: the workflow's config schema, the one place of the defaults (the command-line modes use
#: them; under Snakemake the job parameters come complete from the validated config)
SCHEMA = Path(__file__).resolve().parents[1] / "schemas" / "config.schema.yaml"


def default_jobs() -> dict:
    """The data, whole-branch and drawing parameters of a config that names no key: the
    schema's defaults, nulls resolved as workflow/rules/ring_common.smk does (N: the
    top-level N, dpi: figures.dpi)."""
    from snakemake.utils import validate

    cfg: dict = {}
    validate(cfg, str(SCHEMA))
    fig = cfg["ring_figures"]
    n = int(cfg["N"] if fig["N"] is None else fig["N"])
    data = {
        "v": float(fig["v"]),
        "r": fig["r"],
        "extra_r": [float(x) for x in fig["extra_r"]],
        "n": n,
        "tol": float(cfg["tol"]),
        "max_wall_per_point": float(cfg["max_wall_per_point"]),
    }
    full = {
        "v": data["v"],
        "n": n,
        "tol": data["tol"],
        "max_wall": float(cfg["boundaries"]["ring"]["max_wall"]),
    }
    draw = {
        "insets": [dict(x) for x in fig["insets"]],
        "energy_ylim": fig["energy_ylim"],
        "force_ylim": fig["force_ylim"],
        "dpi": int(cfg["figures"]["dpi"] if fig["dpi"] is None else fig["dpi"]),
    }
    return {"data": data, "full": full, "figures": draw}


# ----------------------------------------------------------------------------- data


def radii(job: dict) -> np.ndarray:
    """The grid of ring radii: ``r`` ({start, stop, step} or a list) and ``extra_r``."""
    base = grid_from_spec(job["r"])
    extra = np.asarray(job["extra_r"], dtype=float)
    return np.unique(np.round(np.concatenate((base, extra)), 10))


def compute(job: dict) -> xr.Dataset:
    """Both branches at ``job["v"]`` and their summary numbers, dims (init, r, s)."""
    v = float(job["v"])
    rs = radii(job)
    pieces = {}
    for init in ring.BRANCHES:
        log.info("following the %s branch at v=%g over %d radii, N=%d", init, v, rs.size, job["n"])
        pieces[init] = ring.ring_branch(
            v,
            rs,
            init=init,
            n=int(job["n"]),
            tol=float(job["tol"]),
            max_wall_per_point=float(job["max_wall_per_point"]),
        )
        codes = pieces[init]["status"].values
        log.info(
            "%s: %s; ends %s",
            init,
            ", ".join(f"{int((codes == i).sum())} {s}" for i, s in enumerate(STATUS_FLAGS)),
            {k: pieces[init].attrs[k] for k in ("lower_end_r", "upper_end_r")},
        )
    per_init = {
        "free_energy": ("energy", "bending energy of the force-free shape of the branch"),
        "free_equator_radius": ("R0", "equator radius of the force-free shape"),
        "upper_end_r": ("R0", "largest r reached by the continuation (fold or failure)"),
        "lower_end_r": ("R0", "smallest r reached by the continuation (fold or failure)"),
    }
    summary = {}
    for key, (units, long_name) in per_init.items():
        summary[key] = xr.DataArray(
            [float(pieces[i].attrs[key]) for i in ring.BRANCHES],
            dims="init",
            attrs={"units": "8 pi kappa" if units == "energy" else units, "long_name": long_name},
        )
    for crit, what in (
        ("stable", "first loss of linear stability (any mode)"),
        ("stable_symmetric", "first loss of stability to mirror-symmetric modes"),
        ("force_zero", "first zero of the ring force past the force-free shape"),
    ):
        for side in ("upper", "lower"):
            summary[f"{side}_{crit}_r"] = xr.DataArray(
                [ring.branch_limit(pieces[i], side, crit) for i in ring.BRANCHES],
                dims="init",
                attrs={"units": "R0", "long_name": f"{what}, {side} side of the branch"},
            )
    ds = xr.concat([pieces[i] for i in ring.BRANCHES], dim="init", combine_attrs="drop_conflicts")
    ds = ds.assign_coords(
        init=("init", list(ring.BRANCHES), {"units": "1", "long_name": "branch followed"})
    )
    for key, da in summary.items():
        ds[key] = da
    ds["r_cross"] = xr.DataArray(
        ring.crossing_radius(pieces["prolate"], pieces["oblate"]),
        attrs={"units": "R0", "long_name": "ring radius where the two energies cross"},
    )
    r_min, r_max = limits.ring_limits(v)
    ds["r_min_geom"] = xr.DataArray(r_min, attrs={"units": "R0", "long_name": "geometric r_min"})
    ds["r_max_geom"] = xr.DataArray(r_max, attrs={"units": "R0", "long_name": "geometric r_max"})
    keep = {k: ds.attrs[k] for k in ("branch_criterion", "jump_criterion", "stability_method")}
    ds.attrs = provenance(
        figure="3a, 3b",
        v=v,
        N=int(job["n"]),
        tol=float(job["tol"]),
        max_wall_per_point=float(job["max_wall_per_point"]),
        method="fast",
        job=job,
        **keep,
    )
    return ds


def compute_full(job: dict) -> xr.Dataset:
    """Both whole branches at ``job["v"]`` (:func:`vesicle.ring.ring_branch_full`: each
    followed through its folds by pseudo-arclength continuation), dims (init, point, s)
    and (init, special), with the located r_c and the boundaries of
    :func:`vesicle.boundaries.ring_boundaries` (JSON in the ``boundaries`` attribute).

    The two branches have different numbers of points: the shorter one is padded with
    NaN (``point_count`` says how many points each holds)."""
    v, n = float(job["v"]), int(job["n"])
    tol, wall = float(job["tol"]), float(job["max_wall"])
    pieces = {}
    for init in ring.BRANCHES:
        pieces[init] = ring.ring_branch_full(v, init, n, tol=tol, max_wall=wall)
        log.info(
            "whole %s branch at v=%g: %d points, r in [%.4f, %.4f], %d special points",
            init,
            v,
            pieces[init].sizes["point"],
            float(pieces[init]["r"].min()),
            float(pieces[init]["r"].max()),
            pieces[init].sizes["special"],
        )
    located = boundaries.ring_boundaries(v, n, tol=tol, max_wall=wall, branches=pieces)
    strings = [k for k, da in pieces["prolate"].data_vars.items() if da.dtype.kind == "U"]
    ds = xr.concat(
        [pieces[i] for i in ring.BRANCHES],
        dim="init",
        join="outer",
        data_vars="all",
        fill_value={**dict.fromkeys(pieces["prolate"], np.nan), **dict.fromkeys(strings, "")},
        combine_attrs="drop_conflicts",
    )
    ds = ds.assign_coords(
        init=("init", list(ring.BRANCHES), {"units": "1", "long_name": "branch followed"})
    )
    ds["point_count"] = xr.DataArray(
        [pieces[i].sizes["point"] for i in ring.BRANCHES],
        dims="init",
        attrs={"units": "1", "long_name": "points of the branch (the rest is NaN padding)"},
    )
    ds["special_count"] = xr.DataArray(
        [pieces[i].sizes["special"] for i in ring.BRANCHES],
        dims="init",
        attrs={"units": "1", "long_name": "special points of the branch (the rest padding)"},
    )
    for side in ("lower", "upper"):
        ds[f"{side}_end_r"] = xr.DataArray(
            [float(pieces[i].attrs[f"{side}_end_r"]) for i in ring.BRANCHES],
            dims="init",
            attrs={"units": "R0", "long_name": f"{side} end of the whole branch in r"},
        )
    ds["r_c"] = xr.DataArray(
        np.nan if located["r_c"] is None else located["r_c"],
        attrs={
            "units": "R0",
            "long_name": "located r_c: prolate and oblate energies equal (Brent on two "
            "Newton solves, first passes)",
        },
    )
    ds["energy_at_r_c"] = xr.DataArray(
        np.nan if located["energy_at_r_c"] is None else located["energy_at_r_c"],
        attrs={"units": "8 pi kappa", "long_name": "bending energy at r_c"},
    )
    r_min, r_max = limits.ring_limits(v)
    ds["r_min_geom"] = xr.DataArray(r_min, attrs={"units": "R0", "long_name": "geometric r_min"})
    ds["r_max_geom"] = xr.DataArray(r_max, attrs={"units": "R0", "long_name": "geometric r_max"})
    keep = {k: ds.attrs[k] for k in ("continuation", "gauge", "folds") if k in ds.attrs}
    ds.attrs = provenance(
        figure="3a (whole branches)",
        v=v,
        N=n,
        tol=tol,
        max_wall=wall,
        method="vesicle.ring.ring_branch_full, vesicle.boundaries.ring_boundaries",
        boundaries=json.dumps(located, sort_keys=True, default=str),
        job=job,
        **keep,
    )
    return ds


# -------------------------------------------------------------------------- figures


def _layout(ds: xr.Dataset, insets: list[dict]):
    """A figure with a row of shape panels above the main axes; returns the figure, the
    main axes and the drawn insets as (letter, init, r)."""
    chosen = []
    for spec in insets:
        init, r = spec["init"], float(spec["r"])
        if init not in ds["init"].values:
            continue
        one = ds.sel(init=init)
        ok = (one["status"].values == _CONVERGED) & (one["branch"].values == ring.branch_code(init))
        if not ok.any():
            continue
        rr = one["r"].values
        j = int(np.argmin(np.where(ok, np.abs(rr - r), np.inf)))
        chosen.append((init, float(rr[j])))
    k = max(len(chosen), 1)
    fig = plt.figure(figsize=(7.2, 5.6))
    gs = GridSpec(2, k, height_ratios=[1.0, 3.0], hspace=0.25, wspace=0.05, figure=fig)
    ax = fig.add_subplot(gs[1, :])
    drawn = []
    for i, (init, r) in enumerate(chosen):
        letter = string.ascii_uppercase[i]
        sub = fig.add_subplot(gs[0, i])
        point = ds.sel(init=init, r=r)
        rho, z = point["rho"].values, point["z"].values
        style = _STYLE[init]
        sub.plot(rho, z, color=style["color"], lw=1.0)
        sub.plot(-rho, z, color=style["color"], lw=1.0)
        sub.plot([-r, r], [0, 0], color="k", lw=0.6, ls=":")
        sub.set_aspect("equal")
        sub.set_xlim(-1.45, 1.45)
        sub.set_ylim(-2.1, 2.1)
        sub.axis("off")
        sub.set_title(f"{letter}: r={r:.2f}", fontsize=7)
        drawn.append((letter, init, r))
    return fig, ax, drawn


def _label_points(ax, ds, drawn, key):
    for letter, init, r in drawn:
        y = float(ds[key].sel(init=init, r=r))
        if np.isfinite(y):
            ax.annotate(
                letter,
                (r, y),
                xytext=(3, 4),
                textcoords="offset points",
                fontsize=7,
                color=_STYLE[init]["color"],
            )


def _branch_points(ds, init):
    one = ds.sel(init=init)
    ok = (one["status"].values == _CONVERGED) & (one["branch"].values == ring.branch_code(init))
    return one, ok


def _limits_and_footer(ax, ds):
    r_min, r_max = float(ds["r_min_geom"]), float(ds["r_max_geom"])
    ax.axvline(r_max, color="0.4", ls="--", lw=0.8)
    ax.text(r_max, 0.02, r" $r_{\max}$", transform=ax.get_xaxis_transform(), fontsize=7)
    if r_min > 0:
        ax.axvline(r_min, color="0.4", ls="--", lw=0.8)
    ax.set_xlim(0.0, max(1.4, r_max + 0.04))
    ax.set_xlabel(r"ring radius $r$ [$R_0$]")
    ax.text(
        1.0,
        -0.16,
        f"N = {ds.attrs.get('N')}, tol = {ds.attrs.get('tol')}, "
        f"commit {str(ds.attrs.get('git_commit', ''))[:10]}",
        transform=ax.transAxes,
        ha="right",
        fontsize=6,
        color="0.4",
    )


#: the special points of a branch drawn on Fig. 3a: variable, marker, legend label
_SPECIAL = (
    ("upper_end_r", "X", "end of a branch (fold)"),
    ("lower_end_r", "X", "end of a branch (fold)"),
    ("upper_stable_r", "*", "first loss of stability (branch point)"),
    ("lower_stable_r", "*", "first loss of stability (branch point)"),
)


def _special_points(ax, ds, init, r, e, style, labelled):
    """Mark the ends and the first losses of stability of a branch on its E(r) curve;
    ``labelled``: the legend labels already given (each is given once)."""
    for name, marker, label in _SPECIAL:
        if name not in ds or r.size < 2:
            continue
        x = float(ds[name].sel(init=init))
        if not (np.isfinite(x) and r.min() <= x <= r.max()):
            continue
        ax.plot(
            [x],
            [np.interp(x, r, e)],
            ls="",
            marker=marker,
            ms=8,
            mfc=style["color"],
            mec="k",
            mew=0.6,
            zorder=6,
            label=None if label in labelled else label,
        )
        labelled.add(label)


#: line style of a piece of a whole branch by its stability: legend label, dashes
_KIND_STYLE = {
    "stable": ("stable", "-"),
    "antisymmetric": ("unstable, antisymmetric mode", "--"),
    "symmetric": ("unstable, symmetric mode (past a fold)", (0, (5, 1.5, 1, 1.5))),
}

#: located special points drawn on Fig. 3a: (kind, test name) -> marker, legend label
_LOCATED = {
    ("fold", ""): ("X", "fold (located)"),
    ("zero", "growth_antisymmetric"): ("*", "branch point (antisym. growth rate 0)"),
    ("zero", "force"): ("D", "ring force f = 0"),
}


def stability_kind(stable, stable_symmetric) -> np.ndarray:
    """Per point of a whole branch: ``stable`` (every mode), ``symmetric`` (unstable to a
    mirror-symmetric mode: past a fold), ``antisymmetric`` (stable to symmetric modes,
    unstable to an antisymmetric one) or ``unknown``."""
    stable = np.asarray(stable, dtype=float)
    sym = np.asarray(stable_symmetric, dtype=float)
    return np.where(
        sym == 0,
        "symmetric",
        np.where(stable == 1, "stable", np.where(stable == 0, "antisymmetric", "unknown")),
    )


def whole_branch(full: xr.Dataset, init: str) -> xr.Dataset:
    """One branch of the whole-branch dataset, without its padding."""
    one = full.sel(init=init)
    k = int(one["point_count"])
    m = int(one["special_count"])
    return one.isel(point=slice(0, k), special=slice(0, m))


def draw_whole_branch(ax, one: xr.Dataset, color, kinds_seen: set) -> dict:
    """E(r) along a whole branch in the order of the arclength, each piece between two
    points styled by the worse stability of the two (:data:`_KIND_STYLE`).  Returns the
    number of pieces of each kind."""
    r, e = one["r"].values, one["energy"].values
    kind = stability_kind(one["stable"].values, one["stable_symmetric"].values)
    rank = {"stable": 0, "unknown": 1, "antisymmetric": 2, "symmetric": 3}
    counts: dict[str, int] = {}
    i = 0
    while i < r.size - 1:
        worst = max(kind[i], kind[i + 1], key=rank.get)
        j = i + 1
        while j < r.size - 1 and max(kind[j], kind[j + 1], key=rank.get) == worst:
            j += 1
        style = _KIND_STYLE.get(worst, _KIND_STYLE["stable"])[1]
        ax.plot(r[i : j + 1], e[i : j + 1], color=color, lw=1.0, ls=style)
        counts[worst] = counts.get(worst, 0) + 1
        kinds_seen.add(worst)
        i = j
    return counts


def draw_located(ax, one: xr.Dataset, color, labelled: set) -> list[tuple[str, float]]:
    """Mark the located special points of a whole branch (:data:`_LOCATED`; the zero of
    the symmetric growth rate at a fold is the fold itself).  Returns (kind, r) drawn."""
    drawn = []
    for i in range(one.sizes["special"]):
        kind = str(one["special_kind"].values[i])
        name = str(one["special_name"].values[i]) if kind == "zero" else ""
        if (kind, name) not in _LOCATED:
            continue
        x, y = float(one["special_r"].values[i]), float(one["special_energy"].values[i])
        if not (np.isfinite(x) and np.isfinite(y)):
            continue
        marker, label = _LOCATED[(kind, name)]
        ax.plot(
            [x],
            [y],
            ls="",
            marker=marker,
            ms=8 if marker != "D" else 5,
            mfc=color,
            mec="k",
            mew=0.6,
            zorder=7,
            label=None if label in labelled else label,
        )
        labelled.add(label)
        drawn.append((label, x))
    return drawn


def energy_figure(ds: xr.Dataset, opts: dict, full: xr.Dataset | None = None):
    """Fig. 3a: E(r) on both branches, dashed where unstable.  With ``full`` (the
    whole-branch dataset of :func:`compute_full`) the lines are the whole branches,
    through their folds, styled by the kind of instability, with every located special
    point and the located r_c; without it the first pass of each branch on the grid, its
    ends and first losses of stability."""
    fig, ax, drawn = _layout(ds, opts["insets"])
    labelled = set()
    kinds_seen: set = set()
    for init in ring.BRANCHES:
        one, ok = _branch_points(ds, init)
        r, e = one["r"].values[ok], one["energy"].values[ok]
        stable = one["stable"].values[ok] == 1
        style = _STYLE[init]
        if full is not None and init in full["init"].values:
            branch = whole_branch(full, init)
            draw_whole_branch(ax, branch, style["color"], kinds_seen)
            draw_located(ax, branch, style["color"], labelled)
        else:
            info = one["stable"].values[ok] if "stable" in one else None
            stability_segments(ax, r, e, info, style["color"])
            _special_points(ax, ds, init, r, e, style, labelled)
        ax.plot(r[stable], e[stable], ls="", ms=3.5, label=f"{init}, stable", **style)
        ax.plot(
            r[~stable],
            e[~stable],
            ls="",
            ms=3.5,
            mfc="white",
            label=f"{init}, unstable (antisymmetric mode)",
            **style,
        )
    for kind in ("stable", "antisymmetric", "symmetric"):
        if kind in kinds_seen:
            label, dashes = _KIND_STYLE[kind]
            ax.plot([], [], color="0.2", lw=1.0, ls=dashes, label=f"line: {label}")
    if full is not None and np.isfinite(float(full["r_c"])):
        rc, ec = float(full["r_c"]), float(full["energy_at_r_c"])
        ax.plot(
            [rc],
            [ec],
            ls="",
            marker="o",
            ms=6,
            mfc="none",
            mec="k",
            mew=1.0,
            zorder=8,
            label="$r_c$: equal energies (located)",
        )
        what = "located"
    else:
        rc, what = float(ds["r_cross"]), "grid"
    if np.isfinite(rc):
        ax.axvline(rc, color="k", lw=0.7, ls=":")
        ax.text(
            rc,
            0.02,
            f" $r_c$ = {rc:.4f} ({what})",
            transform=ax.get_xaxis_transform(),
            fontsize=7,
            va="bottom",
        )
    ax.axhline(2.0, color="0.6", lw=0.6, ls="-.")
    ax.text(0.01, 2.0, "two spheres, E = 2", fontsize=6, color="0.4", va="bottom")
    _label_points(ax, ds, drawn, "energy")
    ax.set_ylim(*opts["energy_ylim"])
    ax.set_ylabel(r"bending energy $E$ [$8\pi\kappa$]")
    ax.legend(fontsize=5.5, loc="upper left", framealpha=0.9)
    fig.suptitle(f"Fig. 3a: energy against ring radius, v = {ds.attrs.get('v')}", fontsize=9)
    _limits_and_footer(ax, ds)
    return fig


def force_figure(ds: xr.Dataset, opts: dict):
    """Fig. 3b: f(r) from the multiplier, from 2 dE/dr (dashed) and from Eq. (ring2)."""
    fig, ax, drawn = _layout(ds, opts["insets"])
    for init in ring.BRANCHES:
        one, ok = _branch_points(ds, init)
        r = one["r"].values[ok]
        style = _STYLE[init]
        ax.plot(r, one["force"].values[ok], lw=0.8, ms=3, label=f"{init}: f (multiplier)", **style)
        ax.plot(
            r,
            one["force_energy"].values[ok],
            color=style["color"],
            ls="--",
            lw=1.2,
            label=f"{init}: 2 dE/dr",
        )
        ax.plot(
            r,
            2.0 * one["force_ring2"].values[ok],
            color=style["color"],
            ls=":",
            lw=1.0,
            label=f"{init}: 2 x Eq. (ring2)",
        )
    ax.axhline(0.0, color="0.5", lw=0.6)
    _label_points(ax, ds, drawn, "force")
    ax.set_ylim(*opts["force_ylim"])
    ax.set_ylabel(r"ring force $f = F R_0/(4\pi\kappa)$")
    ax.legend(fontsize=6, loc="lower left", ncol=2)
    fig.suptitle(f"Fig. 3b: ring force against ring radius, v = {ds.attrs.get('v')}", fontsize=9)
    _limits_and_footer(ax, ds)
    return fig


def draw(path_in: str, outputs: dict, opts: dict, path_full: str | None = None) -> None:
    """Figs. 3a and 3b from the grid dataset ``path_in`` and, for Fig. 3a, the
    whole-branch dataset ``path_full`` (None: the first passes only)."""
    with xr.open_dataset(path_in) as ds:
        ds = ds.load()
    full = None
    if path_full is not None:
        with xr.open_dataset(path_full) as f:
            full = f.load()
    meta = {"Title": "vesicle ring filament", "Subject": ds.attrs.get("git_commit", "")}
    for key, fn in (("a", energy_figure), ("b", force_figure)):
        fig = fn(ds, opts, full) if key == "a" else fn(ds, opts)
        fig.savefig(outputs[f"{key}_png"], dpi=opts["dpi"], metadata={"Title": meta["Title"]})
        fig.savefig(outputs[f"{key}_pdf"], metadata=meta)
        plt.close(fig)
    log.info("Figs. 3a, 3b drawn from %s: r_c = %.4f", path_in, float(ds["r_cross"].values))


# --------------------------------------------------------------------------- entry


def _run_snakemake(smk) -> None:
    if smk.params.mode == "data":
        write_netcdf(compute(dict(smk.params.job)), smk.output[0])
    elif smk.params.mode == "full":
        write_netcdf(compute_full(dict(smk.params.job)), smk.output[0])
    else:
        opts = dict(smk.params.figure)
        outputs = {k: getattr(smk.output, k) for k in ("a_png", "a_pdf", "b_png", "b_pdf")}
        draw(smk.input.grid, outputs, opts, smk.input.get("full"))


def main(argv=None) -> int:
    defaults = default_jobs()
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="mode", required=True)
    for mode in ("data", "full"):
        m = sub.add_parser(mode)
        m.add_argument("out")
        m.add_argument("--v", type=float, default=defaults[mode]["v"])
        m.add_argument("--n", type=int, default=defaults[mode]["n"])
    f = sub.add_parser("figures")
    f.add_argument("inp")
    f.add_argument("outputs", nargs=4, metavar="OUT")
    f.add_argument("--full", help="the whole-branch dataset (mode full) for Fig. 3a")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO)
    if args.mode == "data":
        write_netcdf(compute({**defaults["data"], "v": args.v, "n": args.n}), args.out)
    elif args.mode == "full":
        write_netcdf(compute_full({**defaults["full"], "v": args.v, "n": args.n}), args.out)
    else:
        outputs = dict(zip(("a_png", "a_pdf", "b_png", "b_pdf"), args.outputs))
        draw(args.inp, outputs, defaults["figures"], args.full)
    return 0


if __name__ == "__main__":
    if "snakemake" in globals():
        smk = snakemake  # noqa: F821 (provided by Snakemake's script directive)
        with logged(smk.log[0], "ring figure job"):
            _run_snakemake(smk)
    else:
        sys.exit(main())
