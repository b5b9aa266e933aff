"""Phase-diagram figures from the grid datasets: Fig. 2b (rod), Fig. 3c (ring) and its
companion of the linearly stable states.

Fig. 2b, in the (ell, v) plane: the morphology of the lowest-energy converged state at each
point, the capped cylinder v = 3/ell - 4/ell^3 (dashed), typical shapes drawn at chosen
points, and failed or unconverged points marked.

Fig. 3c, in the (r, v) plane: the shape (prolate/oblate) of the lowest-energy converged
mirror-symmetric state (as the paper drew it: the asymmetric states left out), the
geometric limits r_min(v), r_max(v) (dashed), typical shapes and failed points.  Its
companion (``ring_stable``) fills each cell with the lowest-energy linearly stable state
among the prolate, oblate and asymmetric ones (``state_stable_min`` of the grid dataset,
:func:`vesicle.pipeline.sweep.derive`), in the ring model of the dataset, over the same boundaries.

Both are drawn over the region fill with the boundaries located on the branches at each v
(``results/<family>_boundaries.nc`` of :mod:`vesicle.pipeline.located_boundaries`: the special
points
of :mod:`vesicle.filaments.special_points`), marked at each v, and each boundary's curve traced in v
by two-parameter continuation (``results/<family>_curves.nc`` of
:mod:`vesicle.pipeline.traced_boundaries`, which passes through the located points: the markers
show the agreement), each labelled in the legend (the end of the oblate is drawn as two
curves: its fold, and the pole contact where it ends without one).  Where a boundary has
no traced curve (no curves file: its boundaries have one v; a tracing that failed) a
smooth curve (monotone cubic in v) through its located points stands in, the markers
filled.  A v whose branch computation failed is left out (and logged).

With several spontaneous curvatures (the ``c0`` dimension of the datasets) each figure is
a set of small multiples, one panel per c0 with the located and traced boundaries of that
c0 (``results/<family>_curves_c0~<c0>.nc``) and one legend; with one c0 it is the single
diagram.  The ``c0_figure`` rule draws the (c0, ℓ) and (c0, r) diagrams at one v
(:func:`c0_figure`: the curves traced in c0, the located points of each c0 as markers).

The drawing of the phase-diagram rules of workflow/rules/phase.smk, one script each
(phase_figure_rod.py, phase_figure_ring.py, phase_figure_ring_stable.py, c0_figure.py:
:func:`draw_job`, :func:`draw_c0`); no rule runs this module itself.
"""

import logging
from contextlib import redirect_stderr

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.patches import Patch
from scipy.interpolate import PchipInterpolator

from vesicle.model import limits
from vesicle.model.datasets import STATUS_FLAGS, status_code
from vesicle.pipeline import sweep

log = logging.getLogger("phase_figures")

_FAILED = status_code("failed")
_DIVERGED = status_code("diverged")
_MARK_LABELS = {
    status_code("failed"): "solver failed",
    status_code("diverged"): "diverged (past a branch end)",
    status_code("not_converged"): "not converged",
    status_code("unresolved"): "unresolved by the grid (raise N)",
}
_UNCONVERGED = status_code("not_converged")
_UNRESOLVED = status_code("unresolved")
_CONVERGED = status_code("converged")

_ROD_COLOURS = {
    "free": "#d9d9d9",
    "elongated": "#a6cee3",
    "symmetric_protrusions": "#fdbf6f",
    "asymmetric_protrusion": "#b2df8a",
}
_RING_COLOURS = {"prolate": "#a6cee3", "oblate": "#fdbf6f", "asymmetric": "#b2df8a"}
_RING_STABLE = ("prolate", "oblate", "asymmetric")


def _region_map(ax, x, y, codes, names, colours):
    """Discrete colour map of ``codes`` (dims v, x); -1 (no state) left white."""
    palette = ["#ffffff"] + [colours.get(n, "#eeeeee") for n in names]
    cmap = ListedColormap(palette)
    norm = BoundaryNorm(np.arange(-1.5, len(names)), cmap.N)
    ax.pcolormesh(x, y, codes, cmap=cmap, norm=norm, shading="nearest", rasterized=True)
    return [Patch(facecolor=colours.get(n, "#eeeeee"), label=n.replace("_", " ")) for n in names]


def _mark_points(ax, ds, grid):
    """Mark points where a branch solver failed (×), diverged (+: usually the first point
    past the end of a branch), did not converge (○) or converged on a grid that does not
    resolve the shape (□).  A branch that has ended
    (branch_lost) or a point outside the geometric limits (infeasible) is not marked."""
    status = ds["status"].transpose("v", grid, "init").values
    vv, xx = np.meshgrid(ds["v"].values, ds[grid].values, indexing="ij")
    handles = []
    for code, style in (
        (_FAILED, {"marker": "x", "c": "crimson", "s": 24, "lw": 1.1}),
        (_DIVERGED, {"marker": "+", "c": "0.3", "s": 24, "lw": 0.8}),
        (_UNCONVERGED, {"marker": "o", "facecolors": "none", "edgecolors": "0.25", "s": 16}),
        (_UNRESOLVED, {"marker": "s", "facecolors": "none", "edgecolors": "darkorange", "s": 16}),
    ):
        mask = (status == code).any(-1)
        if mask.any():
            label = _MARK_LABELS[code]
            handles.append(ax.scatter(xx[mask], vv[mask], zorder=5, label=label, **style))
    return handles


def _shape_scale(ax, extent, size):
    """Data units per unit length of a shape, along x and along y, so that a shape of
    ``extent`` spans ``size`` of the axes width with its true aspect ratio."""
    ax.figure.draw_without_rendering()  # the final layout fixes the axes' aspect
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    bbox = ax.get_window_extent()
    sx = size * (x1 - x0) / extent
    sy = sx * (y1 - y0) / (x1 - x0) * bbox.width / bbox.height
    return sx, sy


def _pick_state(ds, grid, entry, x_key):
    """The (v, x, init) of a typical shape: nearest grid point, the given init or the
    lowest-energy converged one; None if nothing converged there."""
    point = ds.sel(v=entry["v"], method="nearest").sel({grid: entry[x_key]}, method="nearest")
    if "init" in entry:
        if entry["init"] not in point["init"].values:
            return None
        state = point.sel(init=entry["init"])
    else:
        idx = int(point["state_init"])
        if idx < 0:
            return None
        state = point.isel(init=idx)
    if int(state["status"]) != _CONVERGED or "rho" not in state:
        return None
    return state


def _draw_shapes(ax, ds, grid, entries, x_key, size, horizontal):
    """Draw the meridian contour (mirrored) of each typical shape centred on its point."""
    states = [(e, _pick_state(ds, grid, e, x_key)) for e in entries]
    states = [(e, s) for e, s in states if s is not None]
    if not states:
        return
    extent = max(
        float(np.nanmax(np.abs(s["z"].values - np.nanmean(s["z"].values)))) * 2 for _, s in states
    )
    extent = max(extent, float(max(np.nanmax(s["rho"].values) for _, s in states)) * 2)
    sx, sy = _shape_scale(ax, extent, size)
    for _, s in states:
        rho = s["rho"].values
        z = s["z"].values - 0.5 * (np.nanmax(s["z"].values) + np.nanmin(s["z"].values))
        a = np.concatenate([z, z[::-1]])
        b = np.concatenate([rho, -rho[::-1]])
        x0, v0 = float(s[grid]), float(s["v"])
        if horizontal:  # rod: the symmetry axis (z) along ell
            px, py = x0 + sx * a, v0 + sy * b
        else:  # ring: the symmetry axis vertical, the equator along r
            px, py = x0 + sx * b, v0 + sy * a
        ax.fill(px, py, facecolor="white", edgecolor="k", lw=0.8, alpha=0.9, zorder=6)
        ax.plot([x0], [v0], ".", color="k", ms=2, zorder=7)


def _footer(ax, ds):
    summary = sweep.summarize(ds)
    counts = ", ".join(f"{n} {k.replace('_', ' ')}" for k, n in summary["status"].items() if n)
    ax.text(
        0.0,
        -0.13,
        f"N = {ds.attrs.get('N', '?')}; {summary['points']} points: {counts}",
        transform=ax.transAxes,
        fontsize=6.5,
        color="0.3",
        va="top",
    )


def _limits(ax, ds, grid):
    def edges(values):
        values = np.asarray(values, float)
        half = 0.5 * (np.diff(values).min() if values.size > 1 else 0.05)
        return values.min() - half, values.max() + half

    ax.set_xlim(*edges(ds[grid].values))
    ax.set_ylim(*edges(ds["v"].values))


#: how each located boundary is drawn, and its legend label
_LOCATED_STYLE = {
    "ell_free": ("k", "-", "o", "f = 0 (free prolate length)"),
    "ell_protrusion": ("tab:red", "-", "s", r"protrusion $\ell_c$"),
    "ell_branch_point": ("tab:purple", "--", "D", "symmetry-breaking branch point"),
    "ell_energy_crossing": ("tab:green", "-", "^", "asymmetric = symmetric energy"),
    "ell_metastable_end": ("tab:brown", ":", "v", "metastable symmetric shape ends"),
    "r_c": ("k", "-", "o", r"prolate = oblate energy $r_c$"),
    "prolate_fold": ("tab:blue", "-", "^", "prolate fold (ends)"),
    "prolate_force_zero": ("tab:blue", ":", "1", "prolate force zero"),
    "oblate_fold": ("tab:orange", "-", "v", "oblate fold (ends)"),
    "oblate_contact": ("tab:orange", "-.", "x", "oblate ends at pole contact"),
    "oblate_force_zero": ("tab:orange", ":", "2", "oblate force zero"),
}


def _runs(ok):
    """Index arrays of the contiguous runs of True in ``ok``."""
    idx = np.flatnonzero(ok)
    return np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1) if idx.size else []


def _piece_labels(text: str) -> dict[int, str]:
    """{index: label} of a curves file's ``curve_pieces`` ("0: fold; 1: pole contact")."""
    out = {}
    for part in str(text).split("; "):
        k, _, label = part.partition(": ")
        if k.strip().isdigit():
            out[int(k)] = label
    return out


def traced_curves(ax, cds: xr.Dataset | None) -> dict[str, bool]:
    """Draw each boundary's traced curve x(v) (x(c0) for curves traced in c0), piece by
    piece (the pieces the tracing fell back on per-v location are left to the markers);
    returns which styles were drawn."""
    drawn: dict[str, bool] = {}
    if cds is None:
        return drawn
    if int(cds.attrs.get("failed", 0)):
        log.warning("the traced curves failed: %s", cds.attrs.get("message", ""))
        ax.text(
            0.0,
            -0.21,
            f"tracing the boundaries in {_second(cds)} failed (curves through the located "
            "points instead): " + str(cds.attrs.get("message", ""))[:120],
            transform=ax.transAxes,
            ha="left",
            va="top",
            fontsize=6.5,
            color="crimson",
        )
        return drawn
    for i, name in enumerate(str(b) for b in cds["boundary"].values):
        k = int(cds["curve_points"].values[i])
        if k == 0:
            continue
        labels = _piece_labels(cds["curve_pieces"].values[i])
        v = cds[_second(cds)].values[i, :k]
        x = cds["location"].values[i, :k]
        piece = cds["piece"].values[i, :k]
        last = None  # the last point of the piece drawn before, (v, x)
        for j in np.unique(piece):
            label = labels.get(int(j), "")
            style = name
            if name == "oblate_end":
                # the oblate's fold (drawn as oblate_fold) after a jump in r at v_cut
                style = "oblate_contact" if label == "pole contact" else None
            if label.startswith(("per-v", "per-c0")) or style not in _LOCATED_STYLE:
                last = None
                continue
            colour, ls, _, _ = _LOCATED_STYLE[style]
            sel = piece == j
            vv, xx = v[sel], x[sel]
            if last is not None:
                # consecutive traced pieces of one boundary meet (at a kink of the
                # protrusion's node pieces, or at the start, which the piece below
                # holds): drawn joined
                vv, xx = np.r_[last[0], vv], np.r_[last[1], xx]
            ax.plot(xx, vv, color=colour, ls=ls, lw=1.3)
            last = (vv[-1], xx[-1])
            drawn[style] = True
    mu = _second(cds)
    ax.text(
        0.0,
        -0.21,
        f"curves traced in {mu} by two-parameter continuation (N = {cds.attrs.get('N', '?')}, "
        f"from {mu} = {cds.attrs.get(f'{mu}_start', '?')}); markers: located at each {mu}",
        transform=ax.transAxes,
        ha="left",
        va="top",
        fontsize=6.5,
        color="0.3",
    )
    return drawn


def _second(cds: xr.Dataset) -> str:
    """The parameter a curves file is traced in: ``v`` or ``c0``."""
    return "c0" if str(cds.attrs.get("parameter", "v")) == "c0" else "v"


def c0_figure(family: str, cds: xr.Dataset, bds: xr.Dataset | None, dpi_opts: dict):
    """The (c0, ℓ) diagram of the rod or the (c0, r) one of the ring at one v: the
    boundaries traced in c0 (:func:`vesicle.pipeline.traced_boundaries.traced_in_c0`) and, as
    markers, those located on the branch files of each c0 at that v (the boundary dataset,
    where its volumes hold that v)."""
    fig, ax = plt.subplots(figsize=(8.4, 4.8), constrained_layout=True)
    drawn = traced_curves(ax, cds)
    v = float(cds.attrs.get("v", float("nan")))
    x = "ell" if family == "rod" else "r"
    handles = []
    at_v = None
    if bds is not None and "c0" in bds.dims and np.isclose(bds["v"].values, v).any():
        at_v = bds.sel(v=bds["v"].values[np.isclose(bds["v"].values, v)][0])
    names = [str(b) for b in cds["boundary"].values]
    for name in names:
        style = name if name in _LOCATED_STYLE else None
        if name == "oblate_end":
            continue  # at one v the end is the oblate's fold, drawn as oblate_fold
        if style is None:
            continue
        colour, ls, marker, label = _LOCATED_STYLE[style]
        pts = None
        if at_v is not None:
            ok = at_v["status"].values == 0
            loc = at_v["location"].sel(boundary=name).values
            ok &= np.isfinite(loc)
            pts = (loc[ok], at_v["c0"].values[ok])
            ax.plot(*pts, ls="none", marker=marker, ms=4, color=colour, mfc="none", zorder=4)
        if style in drawn or (pts is not None and pts[0].size):
            handles.append(
                plt.Line2D(
                    [], [], color=colour, ls=ls, marker=marker, ms=4, mfc="none", label=label
                )
            )
    lo, hi = float(cds.attrs.get("c0_min", 0.0)), float(cds.attrs.get("c0_max", 1.0))
    pad = 0.04 * (hi - lo)
    ax.set_ylim(lo - pad, hi + pad)
    ax.set_xlabel(r"rod length $\ell$ [$R_0$]" if x == "ell" else r"ring radius $r$ [$R_0$]")
    ax.set_ylabel(r"spontaneous curvature $c_0 = C_0 R_0$")
    plane = r"(c_0, \ell)" if x == "ell" else "(c_0, r)"
    ax.set_title(f"{family} boundaries in the ${plane}$ plane at $v = {v:g}$")
    ax.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return fig


def draw_c0(family: str, curves: str, boundaries: str | None, png: str, pdf: str, dpi: int):
    """Draw the (c0, ℓ) or (c0, r) diagram (:func:`c0_figure`) into ``png`` and ``pdf``."""
    cds = _load(curves)
    fig = c0_figure(family, cds, _load(boundaries), {"dpi": dpi})
    fig.savefig(png, dpi=dpi)
    fig.savefig(pdf)
    plt.close(fig)
    log.info("%s (c0, parameter) figure drawn from %s", family, curves)


def located_curves(ax, bds: xr.Dataset | None, cds: xr.Dataset | None = None):
    """Draw each located boundary's points, and its traced curve from ``cds`` (a
    :func:`vesicle.pipeline.traced_boundaries.traced_boundaries` Dataset) or, without one, a smooth
    curve x(v) through the located points (a monotone cubic over each run of consecutive
    volumes where it exists); returns the legend handles.  ``bds``: a
    :func:`vesicle.pipeline.located_boundaries.boundary_curves` Dataset, or None."""
    drawn = traced_curves(ax, cds)
    if bds is None:
        handles = []
        for style in drawn:
            colour, ls, _, label = _LOCATED_STYLE[style]
            handles.append(plt.Line2D([], [], color=colour, ls=ls, lw=1.3, label=label))
        return handles
    handles = []
    v = bds["v"].values
    located = bds["status"].values == 0
    names = [str(name) for name in bds["boundary"].values]
    series = {name: bds["location"].sel(boundary=name).values for name in names}
    if "oblate_end" in series and "oblate_fold" in series:
        # the oblate's end is its fold or a pole contact: two boundaries, two curves
        series["oblate_contact"] = np.where(
            np.isnan(series["oblate_fold"]), series["oblate_end"], np.nan
        )
    for name, x in series.items():
        if name not in _LOCATED_STYLE:
            continue
        colour, ls, marker, label = _LOCATED_STYLE[name]
        ok = located & np.isfinite(x)
        if not ok.any() and name not in drawn:
            continue
        # a boundary without a traced curve (none in the file, or its tracing failed):
        # a smooth curve through its located points stands in
        for run in _runs(ok) if name not in drawn else []:
            if run.size >= 3:
                vv = np.linspace(v[run[0]], v[run[-1]], 20 * run.size)
                ax.plot(PchipInterpolator(v[run], x[run])(vv), vv, color=colour, ls=ls, lw=1.3)
            elif run.size == 2:
                ax.plot(x[run], v[run], color=colour, ls=ls, lw=1.3)
        # over a traced curve the markers are open: the curve shows through them
        face = {"mfc": "none", "mew": 1.0} if name in drawn else {}
        ax.plot(x[ok], v[ok], ls="none", marker=marker, ms=4, color=colour, zorder=4, **face)
        handles.append(
            plt.Line2D(
                [], [], color=colour, ls=ls, lw=1.3, marker=marker, ms=4, label=label, **face
            )
        )
    failed = np.flatnonzero(~located)
    for i in failed:
        log.warning("boundaries at v=%g not located: %s", v[i], str(bds["message"].values[i]))
    ax.text(  # the line below the sweep's footer (:func:`_footer`), which can be long
        0.0,
        -0.17,
        f"boundaries located by continuation at {int(located.sum())} of {v.size} v"
        f" (N = {bds.attrs.get('N', '?')})",
        transform=ax.transAxes,
        ha="left",
        va="top",
        fontsize=6.5,
        color="0.3",
    )
    return handles


def rod_panel(
    ax, ds: xr.Dataset, opts: dict, bds: xr.Dataset | None = None, cds: xr.Dataset | None = None
):
    """Fig. 2b at one c0 on ``ax``; returns the legend handles."""
    ell, v = ds["ell"].values, ds["v"].values
    names = str(ds["morphology"].attrs.get("flag_meanings", "")).split()
    handles = _region_map(
        ax, ell, v, ds["morphology_min"].transpose("v", "ell").values, names, _ROD_COLOURS
    )
    _limits(ax, ds, "ell")
    handles += located_curves(ax, bds, cds)
    lo, hi = ax.get_xlim()
    grid = np.linspace(max(2.0, lo), hi, 400)
    (cyl,) = ax.plot(
        grid,
        3 / grid - 4 / grid**3,
        "k--",
        lw=1.0,
        label=r"capped cylinder $v = 3/\ell - 4/\ell^3$",
    )
    handles.append(cyl)
    handles += _mark_points(ax, ds, "ell")
    _draw_shapes(ax, ds, "ell", opts["typical_shapes"], "ell", opts["shape_size"], True)
    ax.set_xlabel(r"rod length $\ell$ [$R_0$]")
    ax.set_ylabel(r"reduced volume $v$")
    _footer(ax, ds)
    return handles


def ring_panel(
    ax, ds: xr.Dataset, opts: dict, bds: xr.Dataset | None = None, cds: xr.Dataset | None = None
):
    """Fig. 3c at one c0 on ``ax``; returns the legend handles."""
    r, v = ds["r"].values, ds["v"].values
    handles = _region_map(
        ax, r, v, ds["branch_min"].transpose("v", "r").values, ["prolate", "oblate"], _RING_COLOURS
    )
    _limits(ax, ds, "r")
    handles += located_curves(ax, bds, cds)
    vv = np.linspace(max(1e-3, ax.get_ylim()[0]), min(1.0, ax.get_ylim()[1]), 300)
    lims = np.array([limits.ring_limits(x) for x in vv])
    (h,) = ax.plot(lims[:, 0], vv, "k--", lw=1.0, label=r"geometric limits $r_{min}, r_{max}$")
    ax.plot(lims[:, 1], vv, "k--", lw=1.0)
    handles.append(h)
    symmetric = [i for i in ds["init"].values if i != "asymmetric"]
    handles += _mark_points(ax, ds.sel(init=symmetric), "r")
    _draw_shapes(ax, ds, "r", opts["typical_shapes"], "r", opts["shape_size"], False)
    ax.set_xlabel(r"ring radius $r$ [$R_0$]")
    ax.set_ylabel(r"reduced volume $v$")
    _footer(ax, ds)
    return handles


def ring_stable_panel(
    ax, ds: xr.Dataset, opts: dict, bds: xr.Dataset | None = None, cds: xr.Dataset | None = None
):
    """Fig. 3c's companion at one c0 on ``ax``: the lowest-energy linearly stable state at
    each (v, r) among the prolate, oblate and asymmetric states, the located and traced
    boundaries; returns the legend handles."""
    if "state_stable_min" not in ds:
        raise ValueError(
            "the ring grid dataset has no state_stable_min (vesicle.pipeline.sweep.derive)"
        )
    r, v = ds["r"].values, ds["v"].values
    codes = ds["state_stable_min"].transpose("v", "r").values
    handles = _region_map(ax, r, v, codes, list(_RING_STABLE), _RING_COLOURS)
    handles.append(Patch(facecolor="#ffffff", edgecolor="0.6", label="no stable state"))
    _limits(ax, ds, "r")
    handles += located_curves(ax, bds, cds)
    vv = np.linspace(max(1e-3, ax.get_ylim()[0]), min(1.0, ax.get_ylim()[1]), 300)
    lims = np.array([limits.ring_limits(x) for x in vv])
    (h,) = ax.plot(lims[:, 0], vv, "k--", lw=1.0, label=r"geometric limits $r_{min}, r_{max}$")
    ax.plot(lims[:, 1], vv, "k--", lw=1.0)
    handles.append(h)
    handles += _mark_points(ax, ds, "r")
    ax.set_xlabel(r"ring radius $r$ [$R_0$]")
    ax.set_ylabel(r"reduced volume $v$")
    inits = [str(i) for i in ds["init"].values]
    _footer(ax, ds)
    if "asymmetric" in inits:
        # where no asymmetric branch reached the grid, a cell shows the symmetric states
        found = (ds["status"].sel(init="asymmetric") == status_code("converged")).any("r")
        missing = [f"{x:g}" for x, ok in zip(v, found.values) if not ok]
        text = (
            "an asymmetric state on the grid at every v"
            if not missing
            else f"no asymmetric state on the grid at v = {', '.join(missing)}"
        )
        ax.text(0.0, -0.3, text, transform=ax.transAxes, fontsize=6.5, color="0.3", va="top")
    return handles


def _title(family: str, ds: xr.Dataset) -> tuple[str, int]:
    """The title of a figure (and its font size)."""
    if family == "rod":
        return "Fig. 2b: rod morphology in the $(v, \\ell)$ plane", 12
    if family == "ring":
        return (
            "Fig. 3c: prolate and oblate regions in the $(v, r)$ plane (mirror-symmetric "
            "shapes only)",
            12,
        )
    model = ds.attrs.get("ring_model", "pinned")
    inits = [str(i) for i in ds["init"].values]
    return (
        f"Fig. 3c (companion): linearly stable states among {', '.join(inits)}, model {model}",
        10,
    )


PANELS = {"rod": rod_panel, "ring": ring_panel, "ring_stable": ring_stable_panel}


def _c0_label(c0: float) -> str:
    return f"$c_0 = {c0:g}$"


def figure(
    family: str,
    parts: list[tuple[float, xr.Dataset, xr.Dataset | None, xr.Dataset | None]],
    opts: dict,
):
    """The figure of ``family`` from one (c0, grid dataset, boundaries, curves) per c0: at
    one c0 the single diagram, at several one panel per c0 (small multiples, each with
    its located and traced boundaries) and one legend."""
    panel = PANELS[family]
    title, size = _title(family, parts[0][1])
    if len(parts) == 1:
        c0, ds, bds, cds = parts[0]
        fig, ax = plt.subplots(figsize=(8.4, 4.8), constrained_layout=True)
        handles = panel(ax, ds, opts, bds, cds)
        if c0 != 0.0:
            title += f", {_c0_label(c0)}"
        ax.set_title(title, fontsize=size)
        ax.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        return fig
    ncols = min(len(parts), 3)
    nrows = -(-len(parts) // ncols)
    fig, axes = plt.subplots(
        nrows,
        ncols,
        figsize=(4.6 * ncols + 2.6, 6.0 * nrows),
        constrained_layout=True,
        squeeze=False,
    )
    # the footers of a panel reach 0.3 of its height below it (inches)
    fig.get_layout_engine().set(h_pad=0.3, hspace=0.25, w_pad=0.1)
    legend: dict[str, object] = {}
    for ax, (c0, ds, bds, cds) in zip(axes.flat, parts):
        for h in panel(ax, ds, opts, bds, cds):
            legend.setdefault(h.get_label(), h)
        ax.set_title(_c0_label(c0), fontsize=10)
    for ax in list(axes.flat)[len(parts) :]:
        ax.set_axis_off()
    fig.suptitle(title, fontsize=size)
    fig.legend(handles=list(legend.values()), fontsize=7, loc="outside right upper")
    return fig


def _load(path: str | None) -> xr.Dataset | None:
    if not path:
        return None
    with xr.open_dataset(path) as ds:
        return ds.load()


def _c0s(ds: xr.Dataset) -> list[float]:
    if "c0" in ds.dims:
        return [float(c) for c in ds["c0"].values]
    return [float(ds.attrs.get("c0", 0.0))]


def split_c0(
    ds: xr.Dataset, bds: xr.Dataset | None, curves: list[xr.Dataset]
) -> list[tuple[float, xr.Dataset, xr.Dataset | None, xr.Dataset | None]]:
    """(c0, grid dataset, boundaries, curves) at each c0 of the grid dataset: its c0 taken
    out (:func:`vesicle.pipeline.sweep.at_c0`), the boundaries of that c0 (None if they have none),
    the curves file whose attribute ``c0`` it is (None if none)."""
    parts = []
    for c0 in _c0s(ds):
        b = None
        if bds is not None and any(abs(c - c0) <= 1e-9 for c in _c0s(bds)):
            b = sweep.at_c0(bds, c0)
        c = next((x for x in curves if abs(float(x.attrs.get("c0", 0.0)) - c0) <= 1e-9), None)
        parts.append((c0, sweep.at_c0(ds, c0), b, c))
    return parts


def _paths(paths) -> list[str]:
    if paths is None:
        return []
    if isinstance(paths, str):
        return [paths] if paths else []
    return [str(p) for p in paths]


def draw(
    family: str,
    path_in: str,
    png: str,
    pdf: str,
    opts: dict,
    boundaries: str | None = None,
    curves=None,
) -> None:
    """Draw the figure of ``family`` from the grid dataset ``path_in``, the located
    ``boundaries`` and the traced ``curves`` (a path or a list of them, one per c0)."""
    ds = _load(path_in)
    bds = _load(boundaries)
    cds = [_load(p) for p in _paths(curves)]
    fig = figure(family, split_c0(ds, bds, cds), opts)
    meta = {
        "Title": f"vesicle {family.replace('_', ' ')} phase diagram",
        "Subject": ds.attrs.get("git_commit", ""),
    }
    fig.savefig(png, dpi=opts["dpi"], metadata={k: v for k, v in meta.items() if k == "Title"})
    fig.savefig(pdf, metadata=meta)
    plt.close(fig)
    counts = {
        STATUS_FLAGS[i]: int((ds["status"].values == i).sum()) for i in range(len(STATUS_FLAGS))
    }
    log.info("%s figure drawn from %s: %s", family, path_in, counts)


def logged_job(log_path: str, job) -> None:
    """Run ``job()`` with ``log_path`` as stderr and as the stream of logging, a failure
    logged with its traceback and raised: the frame of every phase-figure script."""
    with open(log_path, "w") as log_file, redirect_stderr(log_file):
        logging.basicConfig(stream=log_file, level=logging.INFO)
        try:
            job()
        except Exception:
            log.exception("figure failed")
            raise


def draw_job(smk, family: str) -> None:
    """The job of a phase-diagram rule (``phase_figure_rod``, ``phase_figure_ring``,
    ``phase_figure_ring_stable``): :func:`draw` of ``family`` from the rule's grid dataset,
    located boundaries and traced curves, with the figure settings of its params."""
    logged_job(
        smk.log[0],
        lambda: draw(
            family,
            smk.input.phase,
            smk.output.png,
            smk.output.pdf,
            dict(smk.params.figure),
            smk.input.boundaries,
            _paths(smk.input.get("curves")),
        ),
    )
