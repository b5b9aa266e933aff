r"""Look at stored results: draw one shape of a file, or say what a file holds.

The kinds of file (:func:`file_kind`): ``relax``, one shape of ``vesicle relax --out``
(:func:`vesicle.model.datasets.result_to_dataset`); ``rod_phase``, ``ring_phase``, the phase
datasets ``results/<family>_phase.nc`` (dims ``c0, v, ell|r, init, s``; no ``c0`` in a file
written before c0 was an axis); ``impurity``, an impurity run of ``vesicle impurity --out``
(:meth:`vesicle.impurities.ImpurityRun.to_dataset`, dims ``time, s``); ``branches``, a branch
file ``results/branches/<family>/N<N>/v~<v>[_c0~<c0>].nc`` (:mod:`vesicle.filaments.branch_file`,
dims ``point, s``); ``boundaries``, a boundary dataset ``results/<family>_boundaries.nc``
(:mod:`vesicle.pipeline.located_boundaries`, dims ``[c0,] v, boundary``); ``curves``, the
boundaries traced in v or in c0, ``results/<family>_curves.nc`` and ``_c0_curves.nc``
(:mod:`vesicle.pipeline.traced_boundaries`, dims ``boundary, point``).

:func:`select_shape` picks one shape of a relax, phase or impurity file (the nearest grid
value of ``v`` and ``ell`` or ``r``, an init, or the nearest time) and says which point it
took; :func:`plot_shape` draws it, the meridian coloured by the mean curvature
:math:`H = C_1 + C_2` of Eq. 8 (by :math:`\phi` of Eq. 23 for an impurity run) beside the
surface of revolution, with the energy (Eq. 1), the force and the status in the title.
:func:`describe` (``vesicle info``) says what any of these files holds: its kind and dims
with their sizes, the grid ranges, the kind's summary (of a branch file per branch its
states, range and unstable count and the special points; of a boundary dataset each
boundary's located range; of a curves file each curve's points and its check against the
per-v points), the provenance, every global attribute, the counts of every status
variable and every variable with its dims, units and long name.

A bad selection raises :class:`vesicle.errors.ParameterError` named ``v``, ``ell``, ``r``,
``init``, ``time`` or ``out``, with the valid range read from the file; a file of no known
kind one named ``FILE``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr

from vesicle.errors import ParameterError
from vesicle.model.datasets import STATUS_FLAGS

__all__ = [
    "KINDS",
    "Shape",
    "describe",
    "file_kind",
    "open_result",
    "plot_file",
    "plot_shape",
    "select_shape",
    "stability_segments",
]

#: the kinds of file :func:`file_kind` recognises
KINDS = ("relax", "rod_phase", "ring_phase", "impurity", "curves")

#: grid dimension of each phase kind
_GRID = {"rod_phase": "ell", "ring_phase": "r"}

#: global attributes :func:`describe` reports as provenance, in this order
_PROVENANCE = (
    "vesicle_version",
    "git_commit",
    "method",
    "N",
    "tol",
    "max_wall",
    "seed",
    "t_end",
    "history",
)

#: the kinds :func:`select_shape` takes no shape from, and what they are
_NO_SELECTION = {
    "curves": "a boundary-curves file (no shapes)",
    "boundaries": "a boundary dataset (no shapes)",
    "branches": "a branch file (its states are read by the workflow, not selected here)",
}

#: global attributes that are a long record (JSON, lists, prose): shown by their size only
_LONG_ATTR = 100

#: image formats :func:`plot_shape` writes
_FORMATS = (".png", ".pdf")


@dataclass
class Shape:
    """One shape taken from a file, ready to draw.

    Attributes
    ----------
    rho, z : the meridian, from the bottom pole to the top pole
    colour, colour_label : the values the meridian is coloured by, and their name
    kind : the kind of file (:data:`KINDS`)
    point : the coordinates of the shape in the file (``{"v": 0.7, "ell": 3.5, ...}``)
    energy : bending energy (8 pi kappa; for an impurity run the free energy), or NaN
    force : filament force f = F R0/(4 pi kappa), or None if the shape holds no filament
    status : status of the point or of the run
    rod, ring : the rod length or the ring radius of the point, if any
    notes : how the point was chosen (nearest grid values, the init taken)
    """

    rho: np.ndarray
    z: np.ndarray
    colour: np.ndarray
    colour_label: str
    kind: str
    point: dict
    energy: float
    force: float | None
    status: str
    rod: float | None = None
    ring: float | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def label(self) -> str:
        """The point, as ``v = 0.7, ell = 3.5, init = symmetric``."""
        return ", ".join(f"{k} = {_fmt(v)}" for k, v in self.point.items())


def _fmt(x) -> str:
    if isinstance(x, float | np.floating):
        return f"{float(x):.6g}"
    return str(x)


def open_result(path: str | Path) -> xr.Dataset:
    """Load a netCDF file into memory (the file is closed again)."""
    path = Path(path)
    if not path.is_file():
        raise ParameterError("FILE", str(path), "must be an existing netCDF file")
    try:
        with xr.open_dataset(path) as ds:
            return ds.load()
    except (OSError, ValueError) as exc:
        reason = f"could not be read as netCDF ({type(exc).__name__})"
        raise ParameterError("FILE", str(path), reason) from None


def file_kind(ds: xr.Dataset) -> str:
    """The kind of a result file: ``relax``, ``rod_phase``, ``ring_phase``, ``impurity``,
    ``branches`` (a branch file, :mod:`vesicle.filaments.branch_file`), ``boundaries`` (a boundary
    dataset, :mod:`vesicle.pipeline.located_boundaries`) or ``curves`` (boundaries traced in v,
    :mod:`vesicle.pipeline.traced_boundaries`).

    Raises
    ------
    ParameterError
        Named ``FILE`` when the dataset is none of these.
    """
    # a curves file first: it has a boundary dim and location (as a boundary dataset) and a
    # point dim with a failed attribute (as a branch file)
    if {"boundary", "point"} <= set(ds.dims) and "curve_points" in ds and "location" in ds:
        return "curves"
    if ("source" in ds and "kind" in ds) or ("point" in ds.dims and "failed" in ds.attrs):
        return "branches"
    if "location" in ds and "boundary" in ds.dims:
        return "boundaries"
    if "rho" in ds and "z" in ds:
        dims = set(ds["rho"].dims)
        if "time" in dims and "phi" in ds:
            return "impurity"
        if {"v", "init"} <= dims and "ell" in dims:
            return "rod_phase"
        if {"v", "init"} <= dims and "r" in dims:
            return "ring_phase"
        if dims == {"s"}:
            return "relax"
    raise ParameterError(
        "FILE",
        ds.encoding.get("source", "dataset"),
        "must be a vesicle result: a 'vesicle relax --out' file, a phase dataset "
        "(dims v, ell|r, init, s), an impurity run (dims time, s), a branch file "
        "(dims point, s), a boundary dataset (dims v, boundary) or a curves file "
        "(dims boundary, point)",
    )


# --------------------------------------------------------------------------- selection


def _nearest(values: np.ndarray, value: float | None, name: str, what: str):
    """Index of the value of ``values`` nearest ``value`` and a note on the choice."""
    values = np.asarray(values, dtype=float)
    lo, hi = float(values.min()), float(values.max())
    if values.size <= 8:
        listing = ", ".join(f"{x:g}" for x in values)
    else:
        listing = f"{values[0]:g}, {values[1]:g}, ..., {values[-1]:g}"
    if value is None:
        if values.size == 1:
            return 0, None
        raise ParameterError(
            name, None, f"the file holds {values.size} {what} in [{lo:g}, {hi:g}] ({listing})"
        )
    slack = 1e-9 * max(1.0, abs(lo), abs(hi))
    if not lo - slack <= value <= hi + slack:
        raise ParameterError(
            name,
            value,
            f"must lie in [{lo:g}, {hi:g}], the range of the {values.size} {what} in the "
            f"file ({listing})",
        )
    i = int(np.argmin(np.abs(values - value)))
    if math.isclose(values[i], value, rel_tol=1e-9, abs_tol=1e-12):
        return i, None
    return i, f"{name} = {values[i]:g} (the nearest of the file's {what} to {value:g})"


def _refuse(name: str, value, kind: str) -> None:
    if value is not None:
        use = {
            "relax": "it holds one shape, nothing to select",
            "rod_phase": "select a rod point with v, ell and init",
            "ring_phase": "select a ring point with v, r and init",
            "impurity": "select a frame with time",
        }[kind]
        raise ParameterError(name, value, f"does not apply to a {kind} file: {use}")


def _status_name(code) -> str:
    code = int(code)
    return STATUS_FLAGS[code] if 0 <= code < len(STATUS_FLAGS) else f"status {code}"


def _finite_or_nan(ds: xr.Dataset, name: str) -> float:
    if name not in ds:
        return math.nan
    x = float(ds[name].values)
    return x if math.isfinite(x) else math.nan


def _mean_curvature(rho: np.ndarray, z: np.ndarray) -> np.ndarray:
    from vesicle.model.geometry import Geometry

    return np.asarray(Geometry(rho, z).h, dtype=float)


def _problem(ds: xr.Dataset) -> dict:
    try:
        return json.loads(ds.attrs.get("problem", "{}"))
    except (TypeError, ValueError):
        return {}


def _relax_shape(ds: xr.Dataset) -> Shape:
    problem = _problem(ds)
    rho, z = ds["rho"].values, ds["z"].values
    h = ds["H"].values if "H" in ds else _mean_curvature(rho, z)
    force = None
    for name in ("rod_force", "ring_force"):
        if name in ds:
            force = float(ds[name].values)
    if "filament_force" in ds.attrs:  # the family's reported force (the rod's 2 dG/dl)
        force = float(ds.attrs["filament_force"])
    point = {k: problem[k] for k in ("v", "pressure", "rod", "ring") if problem.get(k) is not None}
    if problem.get("mode") != "area_volume":
        point.pop("v", None)
    if problem.get("mode") == "area_volume":
        point.pop("pressure", None)
    return Shape(
        rho=rho,
        z=z,
        colour=h,
        colour_label="mean curvature H (1/R0)",
        kind="relax",
        point=point,
        energy=_finite_or_nan(ds, "energy"),
        force=force,
        status=str(ds.attrs.get("status", "unknown")),
        rod=problem.get("rod"),
        ring=problem.get("ring"),
    )


def _phase_shape(ds: xr.Dataset, kind: str, v, x, init, c0=None) -> Shape:
    grid = _GRID[kind]
    notes = []
    at_c0 = {}
    if "c0" in ds.dims:
        ic, note = _nearest(ds["c0"].values, c0, "c0", "spontaneous curvatures")
        notes += [note] if note else []
        c0_taken = float(ds["c0"].values[ic])
        if ds.sizes["c0"] > 1 or c0_taken != 0.0:
            at_c0 = {"c0": c0_taken}
        ds = ds.isel(c0=ic)
    elif c0 is not None and not math.isclose(float(c0), float(ds.attrs.get("c0", 0.0))):
        raise ParameterError("c0", c0, f"must be {float(ds.attrs.get('c0', 0.0)):g}, the file's")
    iv, note = _nearest(ds["v"].values, v, "v", "reduced volumes")
    notes += [note] if note else []
    ix, note = _nearest(ds[grid].values, x, grid, "rod lengths" if grid == "ell" else "ring radii")
    notes += [note] if note else []
    at = ds.isel(v=iv, **{grid: ix})
    inits = [str(i) for i in at["init"].values]
    has_shape = np.isfinite(at["rho"].values).all(axis=-1)
    codes = at["status"].values.astype(int)
    if init is None:
        energy = np.where(codes == 0, at["energy"].values, np.inf)
        if np.isfinite(energy).any():
            k = int(np.argmin(energy))
            why = "the lowest-energy converged state" if codes.size > 1 else "the only init"
        elif has_shape.any():
            k = int(np.flatnonzero(has_shape)[0])
            why = "no init converged here; the first with a stored shape"
        else:
            k = 0
            why = "no shape stored"
        notes.append(f"init = {inits[k]} ({why})")
    elif init not in inits:
        raise ParameterError("init", init, f"must be one of {', '.join(inits)} (the file's inits)")
    else:
        k = inits.index(init)
    point_ds = at.isel(init=k)
    vv, xx = float(ds["v"].values[iv]), float(ds[grid].values[ix])
    status = _status_name(point_ds["status"].values)
    if not has_shape[k]:
        stored = [
            f"{float(g):g}"
            for g, ok in zip(
                ds[grid].values, np.isfinite(ds["rho"].isel(v=iv, init=k).values).all(-1)
            )
            if ok
        ]
        where = f"{grid} = {', '.join(stored)}" if stored else "none"
        raise ParameterError(
            grid,
            xx,
            f"has no shape stored at v = {vv:g}, init = {inits[k]} (status {status}); the "
            f"points of that branch with a shape: {where}",
        )
    rho, z = point_ds["rho"].values, point_ds["z"].values
    return Shape(
        rho=rho,
        z=z,
        colour=_mean_curvature(rho, z),
        colour_label="mean curvature H (1/R0)",
        kind=kind,
        point={**at_c0, "v": vv, grid: xx, "init": inits[k]},
        energy=_finite_or_nan(point_ds, "energy"),
        force=_finite_or_nan(point_ds, "force"),
        status=status,
        rod=xx if grid == "ell" else None,
        ring=xx if grid == "r" else None,
        notes=notes,
    )


def _impurity_shape(ds: xr.Dataset, time) -> Shape:
    times = ds["time"].values
    notes = []
    if time is None:
        it = times.size - 1
        notes.append(f"time = {float(times[it]):g} (the last frame)")
    else:
        it, note = _nearest(times, time, "time", "frame times")
        notes += [note] if note else []
    frame = ds.isel(time=it)
    return Shape(
        rho=frame["rho"].values,
        z=frame["z"].values,
        colour=frame["phi"].values,
        colour_label="impurity field phi",
        kind="impurity",
        point={"time": float(times[it])},
        energy=_finite_or_nan(frame, "energy"),
        force=None,
        status=str(ds.attrs.get("status", "unknown")),
        notes=notes,
    )


def select_shape(
    ds: xr.Dataset,
    *,
    v: float | None = None,
    ell: float | None = None,
    r: float | None = None,
    init: str | None = None,
    time: float | None = None,
    c0: float | None = None,
) -> Shape:
    """The shape of a file at the requested point.

    Parameters
    ----------
    ds : a result dataset (:func:`open_result`)
    v, ell, r : for a phase dataset: the reduced volume and the rod length (rod) or the ring
        radius (ring); the nearest grid value is taken; required unless the file holds one
        value only
    init : for a phase dataset: the branch; default the lowest-energy converged state
    time : for an impurity run: the nearest frame is taken; default the last
    c0 : for a phase dataset of several spontaneous curvatures: the nearest c0 is taken
        (required unless the file holds one)

    Returns
    -------
    Shape
        With ``notes`` saying which grid values and init were taken.

    Raises
    ------
    ParameterError
        Named after the selector (``v``, ``ell``, ``r``, ``init``, ``time``) when it is out
        of the file's range, does not apply to the kind of file, or is missing (then its
        value is None).
    """
    kind = file_kind(ds)
    if kind in _NO_SELECTION:
        raise ParameterError(
            "FILE",
            ds.encoding.get("source", "dataset"),
            f"is {_NO_SELECTION[kind]}: 'vesicle plot' draws a relax, phase or impurity "
            "file ('vesicle info' describes this one)",
        )
    if kind in ("relax", "impurity"):
        given = {"v": v, "ell": ell, "r": r, "init": init, "time": time, "c0": c0}
        for name, value in given.items():
            if not (kind == "impurity" and name == "time"):
                _refuse(name, value, kind)
        return _relax_shape(ds) if kind == "relax" else _impurity_shape(ds, time)
    _refuse("time", time, kind)
    _refuse("r" if kind == "rod_phase" else "ell", r if kind == "rod_phase" else ell, kind)
    return _phase_shape(ds, kind, v, ell if kind == "rod_phase" else r, init, c0)


# --------------------------------------------------------------------------- drawing


def _norm(values: np.ndarray):
    """Colour scale of ``values``: the 2nd to the 98th percentile (so that a few sharp
    poles do not wash out the rest), centred on 0 where the values change sign; and
    whether the values reach beyond it."""
    from matplotlib.colors import Normalize, TwoSlopeNorm

    finite = values[np.isfinite(values)]
    if not finite.size:
        return Normalize(vmin=0.0, vmax=1.0), False
    lo, hi = (float(x) for x in np.percentile(finite, [2.0, 98.0]))
    clipped = bool(finite.min() < lo or finite.max() > hi)
    if lo < 0.0 < hi:
        return TwoSlopeNorm(vcenter=0.0, vmin=lo, vmax=hi), clipped
    if math.isclose(lo, hi):
        lo, hi = lo - 0.5, hi + 0.5
    return Normalize(vmin=lo, vmax=hi), clipped


def _title(shape: Shape) -> str:
    what = {
        "relax": "relaxed shape",
        "rod_phase": "rod phase dataset",
        "ring_phase": "ring phase dataset",
        "impurity": "impurity run",
    }[shape.kind]
    head = f"{what}: {shape.label}" if shape.point else what
    energy = "free energy" if shape.kind == "impurity" else "E"
    parts = [f"{energy} = {shape.energy:.6g} (8πκ)"]
    if shape.force is not None and math.isfinite(shape.force):
        parts.append(f"f = {shape.force:.4g} (4πκ/R0)")
    elif shape.kind != "impurity":
        parts.append("f: none" if shape.rod is None and shape.ring is None else "f: n/a")
    parts.append(f"status {shape.status}")
    return head + "\n" + ",  ".join(parts)


def plot_shape(shape: Shape, out: str | Path, dpi: int = 150):
    """Draw ``shape`` into ``out`` (.png or .pdf) and return the path.

    Left: the meridian (rho, z) coloured by ``shape.colour`` with its mirror image in grey,
    the symmetry axis, and the rod (a bar of length ell on the axis) or the ring (two dots
    at the equator); right: the surface of revolution in 3-D in the same colours, to the
    same scale in every direction.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    out = Path(out)
    if out.suffix.lower() not in _FORMATS:
        raise ParameterError("out", str(out), "must end in .png or .pdf")
    rho, z, c = np.asarray(shape.rho), np.asarray(shape.z), np.asarray(shape.colour)
    norm, clipped = _norm(c)
    cmap = plt.get_cmap("RdBu_r")
    radius = max(float(np.max(rho)), 1e-3)
    z_lo, z_hi = float(np.min(z)), float(np.max(z))
    mid = 0.5 * (z_lo + z_hi)
    m = len(rho) // 2  # the equator node, where a ring sits

    fig = plt.figure(figsize=(10.0, 5.4))
    grid = fig.add_gridspec(1, 2, width_ratios=(1.15, 1.0), wspace=0.2)
    ax = fig.add_subplot(grid[0])
    points = np.column_stack([rho, z])
    segments = np.stack([points[:-1], points[1:]], axis=1)
    line = LineCollection(
        segments, cmap=cmap, norm=norm, linewidths=2.5, capstyle="round", zorder=3
    )
    line.set_array(0.5 * (c[:-1] + c[1:]))
    ax.add_collection(line)
    ax.plot(-rho, z, color="0.6", lw=1.0)
    ax.axvline(0.0, color="0.4", lw=0.6, ls="-.")
    if shape.rod is not None:
        rod_z = [mid - shape.rod / 2, mid + shape.rod / 2]
        ax.plot([0.0, 0.0], rod_z, color="0.15", lw=1.5, alpha=0.7, zorder=2)
    if shape.ring is not None:
        ax.plot([-rho[m], rho[m]], [z[m], z[m]], "o", color="k", ms=6, zorder=4)
    extent = max(radius, 0.5 * (z_hi - z_lo)) * 1.1
    ax.set_xlim(-extent, extent)
    ax.set_ylim(mid - extent, mid + extent)
    ax.set_aspect("equal")
    ax.set_xlabel("ρ (R0)")
    ax.set_ylabel("z (R0)")
    fig.colorbar(
        line,
        ax=ax,
        shrink=0.8,
        format="%.3g",
        label=shape.colour_label,
        extend="both" if clipped else "neither",
    )

    ax3 = fig.add_subplot(grid[1], projection="3d")
    phi = np.linspace(0.0, 2.0 * np.pi, 73)
    x3 = rho[:, None] * np.cos(phi)[None, :]
    y3 = rho[:, None] * np.sin(phi)[None, :]
    z3 = np.broadcast_to(z[:, None], x3.shape)
    colours = cmap(norm(np.broadcast_to(c[:, None], x3.shape)))
    ax3.plot_surface(
        x3, y3, z3, facecolors=colours, rstride=1, cstride=1, linewidth=0, antialiased=False
    )
    ax3.set_xlim(-radius, radius)
    ax3.set_ylim(-radius, radius)
    ax3.set_zlim(z_lo, z_hi)
    ax3.set_box_aspect((2.0 * radius, 2.0 * radius, max(z_hi - z_lo, 1e-3)), zoom=1.05)
    ax3.set_proj_type("ortho")
    ax3.set_axis_off()
    ax3.view_init(elev=20, azim=-60)

    fig.suptitle(_title(shape), fontsize=11)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out


def plot_file(path: str | Path, out: str | Path, dpi: int = 150, **select) -> tuple[Path, Shape]:
    """Open ``path``, select a shape (:func:`select_shape` keywords) and draw it to ``out``."""
    shape = select_shape(open_result(path), **select)
    return plot_shape(shape, out, dpi=dpi), shape


# --------------------------------------------------------------------------- summary


def _range(values: np.ndarray) -> str:
    values = np.asarray(values)
    if values.dtype.kind in "OUS":
        return ", ".join(str(x) for x in values)
    values = values.astype(float)
    if values.size == 1:
        return f"{values[0]:g} (1 value)"
    text = f"{values.min():g} to {values.max():g} ({values.size} values"
    steps = np.diff(values)
    if values.size > 2 and np.allclose(steps, steps[0], rtol=1e-6):
        text += f", step {steps[0]:g}"
    return text + ")"


def _status_counts(codes: np.ndarray) -> str:
    codes = np.asarray(codes).astype(int).ravel()
    parts = [
        f"{int((codes == i).sum())} {name}"
        for i, name in enumerate(STATUS_FLAGS)
        if (codes == i).any()
    ]
    return f"status of the {codes.size} points: " + ", ".join(parts)


def _describe_curves(ds: xr.Dataset) -> list[str]:
    """The range and start of a curves file and one line per boundary: its points, its v
    range, the grid points where it was checked against the per-v value and the largest
    difference there, its fallback."""
    a = ds.attrs
    mu = "c0" if str(a.get("parameter", "v")) == "c0" else "v"  # traced in v or in c0
    at = f" at v = {_fmt(a.get('v'))}" if mu == "c0" else ""
    at += f" at c0 = {_fmt(a.get('c0'))}" if mu == "v" and a.get("c0") else ""
    lines = [
        f"{mu}: {_fmt(a.get(f'{mu}_min'))} to {_fmt(a.get(f'{mu}_max'))}{at}, started at "
        f"{mu} = {_fmt(a.get(f'{mu}_start'))}; N = {a.get('N')}, tol = {a.get('tol')}"
        + (f"; failed: {a.get('message')}" if int(a.get("failed", 0)) else "")
    ]
    for i, b in enumerate(ds["boundary"].values):
        k = int(ds["curve_points"].values[i])
        if k == 0:
            lines.append(f"  {b}: not traced ({str(ds['lower_end_reason'].values[i])[:80]})")
            continue
        v = ds[mu].values[i, :k]
        diff = np.abs(ds["location"].values[i, :k] - ds[f"per_{mu}_location"].values[i, :k])
        checked = np.isfinite(diff)
        worst = f", max |traced - per-{mu}| {np.max(diff[checked]):.2g}" if checked.any() else ""
        fallback = str(ds["curve_fallback"].values[i])
        lines.append(
            f"  {b}: {k} points, {mu} {np.nanmin(v):.6g} to {np.nanmax(v):.6g}; "
            f"{int(checked.sum())} checked against per-{mu}{worst}"
            + ("" if fallback == "none" else f"; fallback: {fallback[:60]}")
        )
    return lines


def describe(ds: xr.Dataset, name: str = "") -> str:
    """A few lines on a result file: its kind and dims, the grid ranges, the status counts,
    the problem or parameters, and the provenance attributes."""
    kind = file_kind(ds)
    dims = ", ".join(f"{d}={n}" for d, n in ds.sizes.items())
    label = {
        "relax": "one relaxed shape ('vesicle relax --out')",
        "rod_phase": "rod phase dataset",
        "ring_phase": "ring phase dataset",
        "impurity": "impurity run ('vesicle impurity --out')",
        "branches": f"{ds.attrs.get('family', '')} branch file",
        "boundaries": f"{ds.attrs.get('family', '')} boundary dataset",
        "curves": f"{ds.attrs.get('family', '')} boundary curves traced in "
        + ("c0 (traced_in_c0)" if ds.attrs.get("parameter") == "c0" else "v ('vesicle curves')"),
    }[kind]
    lines = [f"{name + ': ' if name else ''}{label}; dims {dims}"]
    if kind == "curves":
        lines += _describe_curves(ds)
    elif kind == "branches":
        lines += _describe_branches(ds)
    elif kind == "boundaries":
        lines += _describe_boundaries(ds)
    elif kind in _GRID:
        grid = _GRID[kind]
        lines.append(
            (f"c0: {_range(ds['c0'].values)}; " if "c0" in ds.dims else "")
            + f"v: {_range(ds['v'].values)}; {grid}: {_range(ds[grid].values)}; "
            f"init: {_range(ds['init'].values)}"
        )
        lines.append(_status_counts(ds["status"].values))
    elif kind == "relax":
        problem = _problem(ds)
        given = ", ".join(f"{k}={v}" for k, v in problem.items() if v is not None)
        lines.append(
            f"problem: {given}; status {ds.attrs.get('status', 'unknown')}; "
            f"E = {_finite_or_nan(ds, 'energy'):.8g}, N = {int(ds['N'].values)}"
        )
    else:
        times = ds["time"].values
        params = ", ".join(
            f"{k[len('param_') :]}={ds.attrs[k]}" for k in ds.attrs if k.startswith("param_")
        )
        lines.append(
            f"time: {float(times.min()):g} to {float(times.max()):g} ({times.size} frames); "
            f"status {ds.attrs.get('status', 'unknown')}; {params}"
        )
    prov = [f"{k}={ds.attrs[k]}" for k in _PROVENANCE if k in ds.attrs]
    if prov:
        lines.append("made by: " + ", ".join(prov))
    lines += _attribute_lines(ds)
    lines += _status_lines(ds, kind)
    lines += _variable_lines(ds)
    return "\n".join(lines)


def _attribute_lines(ds: xr.Dataset) -> list[str]:
    """The global attributes not on the ``made by`` line, one a line; a long one (a JSON
    record, a list of files) by its first characters and its length."""
    lines = []
    for key, value in ds.attrs.items():
        if key in _PROVENANCE:
            continue
        text = " ".join(str(value).split())
        if len(text) > _LONG_ATTR:
            text = f"{text[:60]} ... ({len(text)} characters)"
        lines.append(f"  {key} = {text}")
    return ["parameters (global attributes):", *lines] if lines else []


def _status_lines(ds: xr.Dataset, kind: str) -> list[str]:
    """Counts of every status variable (``status``, ``*_status``) that the kind's own lines
    do not count already: per flag meaning (numeric flags) or per value (text)."""
    counted = {"status"} if kind in (*_GRID, "boundaries") else set()
    lines = []
    for name, var in ds.data_vars.items():
        if name in counted or not (name == "status" or name.endswith("_status")):
            continue
        values = np.asarray(var.values).ravel()
        if values.dtype.kind in "iuf":
            meanings = str(var.attrs.get("flag_meanings", "")).split() or list(STATUS_FLAGS)
            flags = np.atleast_1d(var.attrs.get("flag_values", np.arange(len(meanings))))
            codes = values.astype(int)
            parts = [
                f"{int((codes == f).sum())} {m}"
                for f, m in zip(flags, meanings)
                if (codes == f).any()
            ]
            other = int((~np.isin(codes, flags[: len(meanings)])).sum())
            parts += [f"{other} with other codes"] if other else []
        else:
            names, counts = np.unique(values.astype(str), return_counts=True)
            parts = [f"{c} {n if n else '(empty)'}" for n, c in zip(names, counts)]
        where = ", ".join(var.dims)
        lines.append(f"{name} of the {values.size} ({where}): " + ", ".join(parts))
    return lines


def _variable_lines(ds: xr.Dataset) -> list[str]:
    """One line per coordinate and data variable: its dims, units and long name."""
    lines = ["variables (dims) [units]: long name"]
    for name, var in [*ds.coords.items(), *ds.data_vars.items()]:
        dims = f"({', '.join(var.dims)})" if var.dims else "(scalar)"
        text = f"  {name} {dims} [{var.attrs.get('units', 'no units')}]"
        text += f": {var.attrs['long_name']}" if var.attrs.get("long_name") else ""
        lines.append(text + (" (coordinate)" if name in ds.coords else ""))
    return lines


def _describe_branches(ds: xr.Dataset) -> list[str]:
    """Per source: the states and the parameter range; the located special points; the
    states that are linearly unstable."""
    at = ", ".join(
        f"{k}={ds.attrs[k]}" for k in ("v", "pressure", "N", "tol", "c0") if k in ds.attrs
    )
    lines = [f"at {at}; wall time {float(ds.attrs.get('wall_time_total', math.nan)):.3g} s"]
    if int(ds.attrs.get("failed", 0)):
        lines.append(f"failed: {ds.attrs.get('message', '')}")
        return lines
    par = str(ds.attrs.get("parameter", "ell"))
    source = ds["source"].values.astype(str)
    kind = ds["kind"].values.astype(str)
    names = ds["name"].values.astype(str)
    lam = ds[par].values
    stable = ds["stable"].values if "stable" in ds else None
    for src in dict.fromkeys(source):
        on = source == src
        text = f"{src}: {int(on.sum())} states, {par} {np.nanmin(lam[on]):.6g} to "
        text += f"{np.nanmax(lam[on]):.6g}"
        if stable is not None:
            text += f", {int((stable[on] == 0).sum())} linearly unstable"
        lines.append(text)
    special = [
        f"{src} {k}{' ' + nm if nm else ''} at {par}={x:.8g}"
        for src, k, nm, x in zip(source, kind, names, lam)
        if k not in ("step", "target", "free")
    ]
    if special:
        lines.append("special points: " + "; ".join(special))
    return lines


def _describe_boundaries(ds: xr.Dataset) -> list[str]:
    """The v range, the status counts, and each boundary's located range."""
    status = ds["status"]
    meanings = str(status.attrs.get("flag_meanings", "")).split()
    codes = status.values.astype(int)
    counts = ", ".join(
        f"{int((codes == i).sum())} {m}" for i, m in enumerate(meanings) if (codes == i).any()
    )
    with_c0 = "c0" in ds.dims
    where = "(c0, v)" if with_c0 else "v"
    lines = [
        (f"c0: {_range(ds['c0'].values)}; " if with_c0 else "")
        + f"v: {_range(ds['v'].values)}; status of the {where}: {counts}"
    ]
    grid = str(ds.attrs.get("grid", ""))
    for b in ds["boundary"].values:
        loc = ds["location"].sel(boundary=b).values.astype(float)
        ok = np.isfinite(loc)
        if ok.any():
            lines.append(
                f"  {b}: located at {int(ok.sum())} of {loc.size} {where}, {grid} "
                f"{loc[ok].min():.6g} to {loc[ok].max():.6g}"
            )
        else:
            lines.append(f"  {b}: none located")
    return lines


def stability_segments(ax, x, y, stable, color, lw=0.8):
    """Draw y(x) solid between neighbouring points that are both stable and dashed where
    a point is unstable (``stable``: 1 stable, 0 unstable, -1 unknown; None: no stability
    information, all solid).  Returns the number of dashed segments."""
    if stable is None or len(x) < 2:
        ax.plot(x, y, color=color, lw=lw)
        return 0
    stable = np.asarray(stable)
    dashed = 0
    for i in range(len(x) - 1):
        unstable = stable[i] == 0 or stable[i + 1] == 0
        dashed += bool(unstable)
        ax.plot(x[i : i + 2], y[i : i + 2], color=color, lw=lw, ls="--" if unstable else "-")
    return dashed
