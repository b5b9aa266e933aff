"""Figs. 3a and 3b of the paper (Sec. 4): a vesicle holding a ring of radius r at v = 0.7,
read from the ring's branch file of that v (:mod:`vesicle.filaments.ring.branches`).

The figure data ``results/ring/fig3ab.nc`` holds, with dims ``(init, r, s)``, the state of
each branch's first pass at the figure's radii (:func:`vesicle.filaments.ring.branches.grid`; the
init ``asymmetric``: the lowest asymmetric state solved there, if the branch file has
the asymmetric branches), the located r_c and geometric limits, and the whole asymmetric
branches (dim ``asymmetric_point``: ``asymmetric_r``, ``asymmetric_energy``,
``asymmetric_stable``, ``asymmetric_index``; dim ``asymmetric_branch``: the branch point
``asymmetric_branch_point_r`` and ``asymmetric_branch_point_energy`` and the symmetric
branch ``asymmetric_parent`` each leaves).  The figures are drawn from it and from the whole
branches of the branch file:

* Fig. 3a: the bending energy E(r) on the prolate (circles) and oblate (triangles)
  branches at the radii (filled: linearly stable, open: unstable to a
  mirror-antisymmetric mode), the whole branches as lines through their folds (solid
  stable; dashed unstable to an antisymmetric mode; dash-dotted unstable to a symmetric
  mode, past a fold), every located special point (folds X, branch points stars, force
  zeros diamonds, r_c a circle) and the geometric limits; where the branch file holds
  them (ring.inits names ``asymmetric``), the mirror-asymmetric branches switched onto
  at the antisymmetric branch points (green; solid stable, dashed unstable by the second
  variation of the whole space, :func:`vesicle.viewer.stability_segments`), each branch
  point where one leaves a symmetric branch marked (a green-edged star).
* Fig. 3b: the ring force f(r) (the Lagrange multiplier, solid), 2 dE/dr along the
  branch (dashed) and twice Eq. (ring2) as printed (dotted; the printed formula counts one
  side of the ring, so it estimates f/2).

Both with the computed meridian shapes of chosen states drawn above the plot.

The script of the ``ring_fig3`` rule (workflow/rules/ring.smk).
"""

import logging
import string
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr
from matplotlib.gridspec import GridSpec

from vesicle.filaments import ring, special_points
from vesicle.filaments.branch_file import open_branch_file, select
from vesicle.filaments.ring import asymmetric as ring_asymmetric
from vesicle.filaments.ring import branches as ring_branches
from vesicle.model.datasets import logged, provenance, status_code, write_netcdf
from vesicle.model.variables import attrs
from vesicle.viewer import stability_segments

log = logging.getLogger("ring_figures")

_CONVERGED = status_code("converged")
_STYLE = {
    "prolate": {"color": "#1f78b4", "marker": "o"},
    "oblate": {"color": "#e66101", "marker": "^"},
}
_ASYMMETRIC_COLOUR = "#33a02c"

#: the workflow's config schema, the one place of the defaults (under Snakemake the job
#: parameters come complete from the validated config)
SCHEMA = Path(__file__).resolve().parents[1] / "schemas" / "config.schema.yaml"


def default_drawing() -> dict:
    """The drawing settings of a config that names no key: the schema's defaults, nulls
    resolved as workflow/rules/common.smk does (dpi: figures.dpi)."""
    from snakemake.utils import validate

    cfg: dict = {}
    validate(cfg, str(SCHEMA))
    fig = cfg["ring_figures"]
    return {
        "insets": [dict(x) for x in fig["insets"]],
        "energy_ylim": fig["energy_ylim"],
        "force_ylim": fig["force_ylim"],
        "dpi": int(cfg["figures"]["dpi"] if fig["dpi"] is None else fig["dpi"]),
    }


# ----------------------------------------------------------------------------- data


def compute(branches: xr.Dataset, radii) -> xr.Dataset:
    """The figure data: both branches' first passes at ``radii``, dims (init, r, s) (and
    the init ``asymmetric`` and the whole asymmetric branches, if the branch file has
    them), with the located r_c and the geometric limits."""
    has_asym = _has_asymmetric(branches)
    inits = list(ring_branches.GRID_INITS if has_asym else ring.BRANCHES)
    pieces = ring_branches.grid(branches, radii, inits)
    ds = xr.concat([pieces[i] for i in inits], dim="init", combine_attrs="drop_conflicts")
    ds = ds.assign_coords(init=("init", inits, attrs("init")))
    if has_asym:
        ds = ds.merge(asymmetric_view(branches))
    pts = special_points.ring_points(branches)
    ds["r_cross"] = xr.DataArray(
        np.nan if pts["r_c"] is None else pts["r_c"],
        attrs=attrs("r_cross", comment="first passes of both branches"),
    )
    ds["energy_at_r_c"] = xr.DataArray(
        np.nan if pts["energy_at_r_c"] is None else pts["energy_at_r_c"],
        attrs={"units": "8 pi kappa", "long_name": "bending energy at r_c"},
    )
    for key in ("r_min_geom", "r_max_geom"):
        ds[key] = xr.DataArray(float(branches.attrs[key]), attrs=attrs(key))
    ds.attrs = provenance(
        figure="3a, 3b",
        v=float(branches.attrs["v"]),
        N=int(branches.attrs["N"]),
        tol=float(branches.attrs["tol"]),
        method="vesicle.filaments.ring.branches.grid of the ring's branch file",
        boundaries=pts,
    )
    return ds


def _has_asymmetric(branches: xr.Dataset) -> bool:
    return "asymmetric_branches" in branches.attrs


def asymmetric_view(branches: xr.Dataset) -> xr.Dataset:
    """The whole asymmetric branches of a branch file: their states in the order of the
    arclength, one branch after the other (dim ``asymmetric_point``), and per branch the
    branch point where it leaves its symmetric branch (dim ``asymmetric_branch``)."""
    idx = select(branches, ring_asymmetric.SOURCE, ("branch_point", "step", "target"))
    k = branches["asymmetric_branch"].values[idx].astype(int)
    s = branches["arclength"].values[idx]
    idx = idx[np.lexsort((s, k))]
    bp = select(branches, ring_asymmetric.SOURCE, "branch_point")
    parents = branches["parent_branch"].values[bp].astype(int)
    return xr.Dataset(
        {
            "asymmetric_r": ("asymmetric_point", branches["r"].values[idx], attrs("r")),
            "asymmetric_energy": (
                "asymmetric_point",
                branches["energy"].values[idx],
                attrs("energy"),
            ),
            "asymmetric_stable": (
                "asymmetric_point",
                branches["stable"].values[idx].astype(np.int8),
                attrs("stable"),
            ),
            "asymmetric_index": (
                "asymmetric_point",
                branches["asymmetric_branch"].values[idx].astype(np.int16),
                attrs("asymmetric_branch"),
            ),
            "asymmetric_branch_point_r": (
                "asymmetric_branch",
                branches["r"].values[bp],
                attrs("branch_point_r"),
            ),
            "asymmetric_branch_point_energy": (
                "asymmetric_branch",
                branches["energy"].values[bp],
                attrs("energy"),
            ),
            "asymmetric_parent": (
                "asymmetric_branch",
                np.array([ring.BRANCHES[p] if 0 <= p < 2 else "" for p in parents], dtype=object),
                {"units": "1", "long_name": "symmetric branch the asymmetric branch leaves"},
            ),
        },
        coords={
            "asymmetric_branch": (
                "asymmetric_branch",
                branches["asymmetric_branch"].values[bp].astype(np.int16),
                attrs("asymmetric_branch"),
            )
        },
    )


def draw_asymmetric(ax, ds: xr.Dataset) -> int:
    """E(r) of each asymmetric branch of the figure data (solid stable, dashed unstable),
    and the branch points where they leave the symmetric branches.  Returns the number of
    branches drawn."""
    if "asymmetric_r" not in ds:
        return 0
    index = ds["asymmetric_index"].values
    branches = sorted(set(index.tolist()))
    for k in branches:
        sel = index == k
        stability_segments(
            ax,
            ds["asymmetric_r"].values[sel],
            ds["asymmetric_energy"].values[sel],
            ds["asymmetric_stable"].values[sel],
            _ASYMMETRIC_COLOUR,
            lw=1.1,
        )
    if branches:
        ax.plot([], [], color=_ASYMMETRIC_COLOUR, lw=1.1, label="asymmetric branch, stable")
        ax.plot([], [], color=_ASYMMETRIC_COLOUR, lw=1.1, ls="--", label="asymmetric, unstable")
    r_bp, e_bp = ds["asymmetric_branch_point_r"].values, ds["asymmetric_branch_point_energy"]
    if r_bp.size:
        ax.plot(
            r_bp,
            e_bp.values,
            ls="",
            marker="*",
            ms=10,
            mfc="none",
            mec=_ASYMMETRIC_COLOUR,
            mew=1.0,
            zorder=8,
            label="branch point: an asymmetric branch leaves",
        )
    return len(branches)


def full_view(branches: xr.Dataset) -> xr.Dataset:
    """The whole branches of a branch file for drawing: per init the steps in the order of
    the arclength (dim ``point``, padded with NaN) and the located special points (dim
    ``special``), with r_c."""
    parts = []
    for init in ring.BRANCHES:
        steps = select(branches, init, ("free", "step", "bound"))
        specials = select(branches, init, ("fold", "zero", "branch_point"))
        one = xr.Dataset(
            {
                k: ("point", branches[k].values[steps])
                for k in ("r", "energy", "stable", "stable_symmetric", "segment")
            }
            | {
                "special_kind": ("special", branches["kind"].values[specials].astype(str)),
                "special_name": ("special", branches["name"].values[specials].astype(str)),
                "special_r": ("special", branches["r"].values[specials]),
                "special_energy": ("special", branches["energy"].values[specials]),
                "point_count": ((), steps.size),
                "special_count": ((), specials.size),
            },
            coords={"point": np.arange(steps.size), "special": np.arange(specials.size)},
        )
        for k in ("stable", "stable_symmetric"):
            one[k] = one[k].astype(float)
        parts.append(one)
    full = xr.concat(parts, dim="init", join="outer")
    full = full.assign_coords(init=list(ring.BRANCHES))
    pts = special_points.ring_points(branches)
    full["r_c"] = np.nan if pts["r_c"] is None else pts["r_c"]
    full["energy_at_r_c"] = np.nan if pts["energy_at_r_c"] is None else pts["energy_at_r_c"]
    return full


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
    """One branch of :func:`full_view`, without its padding."""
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


def energy_figure(ds: xr.Dataset, opts: dict, full: xr.Dataset):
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
        if int(full["point_count"].sel(init=init)) > 1:
            branch = whole_branch(full, init)
            draw_whole_branch(ax, branch, style["color"], kinds_seen)
            draw_located(ax, branch, style["color"], labelled)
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
    draw_asymmetric(ax, ds)
    for kind in ("stable", "antisymmetric", "symmetric"):
        if kind in kinds_seen:
            label, dashes = _KIND_STYLE[kind]
            ax.plot([], [], color="0.2", lw=1.0, ls=dashes, label=f"line: {label}")
    if np.isfinite(float(full["r_c"])):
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


def draw(ds: xr.Dataset, full: xr.Dataset, outputs: dict, opts: dict) -> None:
    """Figs. 3a and 3b from the figure data ``ds`` and the whole branches ``full``."""
    meta = {"Title": "vesicle ring filament", "Subject": ds.attrs.get("git_commit", "")}
    for key, fn in (("a", energy_figure), ("b", force_figure)):
        fig = fn(ds, opts, full) if key == "a" else fn(ds, opts)
        fig.savefig(outputs[f"{key}_png"], dpi=opts["dpi"], metadata={"Title": meta["Title"]})
        fig.savefig(outputs[f"{key}_pdf"], metadata=meta)
        plt.close(fig)
    log.info("Figs. 3a, 3b drawn: r_c = %.6f", float(ds["r_cross"].values))


def run(branches_path: str, radii, out: str, outputs: dict, opts: dict) -> None:
    branches = open_branch_file(branches_path)
    ds = compute(branches, radii)
    write_netcdf(ds, out)
    draw(ds, full_view(branches), outputs, opts)


# --------------------------------------------------------------------------- entry


def _run_snakemake(smk) -> None:
    outputs = {k: getattr(smk.output, k) for k in ("a_png", "a_pdf", "b_png", "b_pdf")}
    run(smk.input[0], smk.params.radii, smk.output.data, outputs, dict(smk.params.figure))


if __name__ == "__main__":
    smk = snakemake  # noqa: F821 (provided by Snakemake's script directive)
    with logged(smk.log[0], "ring figure job"):
        _run_snakemake(smk)
