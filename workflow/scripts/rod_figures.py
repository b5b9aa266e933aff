"""Rod filament figures of Sec. 3: Figs. 1, 2a and 2c, read from the rod's branch files.

The data and the drawing of the rules of workflow/rules/rod.smk, one script each
(no rule runs this module itself):

``rod_fig1.py``  (rule ``rod_fig1``, :func:`fig1`) the symmetric branch at fixed area and
                 pressure (p = −80) from its branch file: ``fig1.nc`` (the states at the
                 figure's rod lengths, the located force maximum and the ranges in which
                 the symmetric shape is unstable to an antisymmetric mode, one tether
                 growing at the other's expense) and the figure
``rod_fig2.py``  (rule ``rod_fig2``, :func:`fig2`) the symmetric and asymmetric states at
                 v = 0.7 from its branch file: ``fig2c.nc`` (dim ``init``, with the
                 located critical length ℓ_c), ``fig2a.nc`` (E_asym − E_sym, with the
                 linear stability of both states and the special lengths of
                 :func:`vesicle.filaments.special_points.rod_points`) and both figures
"""

import json
import logging

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr

from vesicle.filaments import rod, special_points
from vesicle.filaments.branch_file import open_branch_file
from vesicle.filaments.rod import branches as rod_branches
from vesicle.model.datasets import jsonable, provenance, status_code, write_netcdf
from vesicle.model.variables import attrs
from vesicle.pipeline.families import FAMILIES
from vesicle.pipeline.sweep import grid_from_spec
from vesicle.viewer import stability_segments

log = logging.getLogger("rod_figures")

CONVERGED = status_code("converged")
COLOURS = {"symmetric": "#1f78b4", "asymmetric": "#e66101"}
FORCE_STYLE = {
    "force_multiplier": ("o", "multiplier"),
    "force_axial": ("-", "axial first integral"),
    "force_eq15": ("^", "Eq. 15 (nodes 1, 2)"),
    "force_energy": ("s", "2 dG/dℓ"),
}
ROD_BOUNDARIES = FAMILIES["rod"].boundaries


def _unstable_ranges(changes: list[dict], sector: str, lo: float, hi: float) -> list[list[float]]:
    """The ℓ intervals on which ``sector`` is unstable, from the located stability changes
    (each with the side on which it is unstable)."""
    cuts = sorted(
        (c["ell"], c["unstable"])
        for c in changes
        if c["sector"] == sector and c["ell"] is not None and c["unstable"]
    )
    out, start = [], None
    for ell, side in cuts:
        if side == "above" and start is None:
            start = ell
        elif side == "below":
            out.append([lo if start is None else start, ell])
            start = None
    if start is not None:
        out.append([start, hi])
    return out


def fig1_data(job: dict, branches: xr.Dataset) -> xr.Dataset:
    ells = grid_from_spec(job["ell"])
    ds = rod_branches.grid(branches, ells, ["symmetric"])["symmetric"]
    pts = special_points.rod_points(branches)
    lo, hi = float(ells[0]), float(ells[-1])
    ranges = _unstable_ranges(pts["stability_changes"]["symmetric"], "antisymmetric", lo, hi)
    ds.attrs.update(
        provenance(
            figure="1",
            job=job,
            pressure=branches.attrs.get("pressure"),
            N=int(branches.attrs["N"]),
            tol=float(branches.attrs["tol"]),
            ell_force_max=pts.get("ell_force_max"),
            force_max=pts.get("force_max"),
            force_multiplier_max=pts.get("force_multiplier_max"),
            antisymmetric_unstable_ranges=ranges,
            stability_changes=pts["stability_changes"]["symmetric"],
        )
    )
    return ds


def fig2_data(job: dict, branches: xr.Dataset) -> tuple[xr.Dataset, xr.Dataset]:
    """(Fig. 2a's dataset, Fig. 2c's dataset) at the figure's rod lengths."""
    ells = grid_from_spec(job["ell"])
    pair = rod_branches.grid(branches, ells, rod.BRANCH_INITS)
    both = xr.concat([pair[i] for i in rod.BRANCH_INITS], dim="init", combine_attrs="override")
    both = both.assign_coords(init=("init", list(rod.BRANCH_INITS), attrs("init")))
    pts = special_points.rod_points(branches)
    keep = {
        k: branches.attrs[k] for k in ("free_pole_distance", "free_energy") if k in branches.attrs
    }
    both.attrs = provenance(
        figure="2c",
        job=job,
        v=float(branches.attrs["v"]),
        N=int(branches.attrs["N"]),
        tol=float(branches.attrs["tol"]),
        ell_protrusion=pts["ell_protrusion"],
        ell_protrusion_criterion=pts["ell_protrusion_criterion"],
        **keep,
    )
    sym = both.sel(init="symmetric", drop=True)
    asym = both.sel(init="asymmetric", drop=True)
    good = (sym["status"] == CONVERGED) & (asym["status"] == CONVERGED)
    de = (asym["free_energy"] - sym["free_energy"]).where(good)
    names = [name for name, _ in ROD_BOUNDARIES]
    fig2a = xr.Dataset(
        {
            "energy_difference": de.assign_attrs(attrs("energy_difference")),
            "energy_symmetric": sym["energy"].assign_attrs(long_name="energy, symmetric start"),
            "energy_asymmetric": asym["energy"].assign_attrs(attrs("energy_asymmetric")),
            "one_tube_branch": asym["one_tube_branch"],
            "asymmetry": asym["asymmetry"],
            "morphology_symmetric": sym["morphology"],
            "morphology_asymmetric": asym["morphology"],
            "stable_symmetric_state": sym["stable"].assign_attrs(
                long_name="linear stability of the symmetric state, every mode"
            ),
            "stable_asymmetric_state": asym["stable"].assign_attrs(
                long_name="linear stability of the asymmetric state, every mode"
            ),
            "rho": both["rho"],
            "z": both["z"],
            "status": both["status"],
            "located_ell": xr.DataArray(
                [np.nan if pts.get(k) is None else float(pts[k]) for k in names],
                dims="special_length",
                attrs={
                    "units": "R0",
                    "long_name": "rod length of each special length located by continuation "
                    "(vesicle.filaments.special_points; NaN: none)",
                },
            ),
            "located_ell_long_name": xr.DataArray(
                [text for _, text in ROD_BOUNDARIES],
                dims="special_length",
                attrs={"units": "1", "long_name": "what each special length is"},
            ),
        },
        coords={
            "special_length": (
                "special_length",
                names,
                {"units": "1", "long_name": "special length of the symmetric branch"},
            )
        },
    )
    fig2a.attrs.update(
        provenance(
            figure="2a",
            job=job,
            v=both.attrs["v"],
            N=both.attrs["N"],
            tol=both.attrs["tol"],
            branch_point_type=str(pts.get("branch_point_type")),
            located_details=json.dumps(jsonable(pts), sort_keys=True),
        )
    )
    return fig2a, both


# --------------------------------------------------------------------------- plotting


def _outline(ax, rho, z, colour, lw=1.0):
    """Meridian drawn with the symmetry axis horizontal (z across, ±ρ up)."""
    ok = np.isfinite(rho) & np.isfinite(z)
    if not ok.any():
        return
    zc = 0.5 * (z[ok][0] + z[ok][-1])
    ax.plot(z[ok] - zc, rho[ok], color=colour, lw=lw)
    ax.plot(z[ok] - zc, -rho[ok], color=colour, lw=lw)


def _inset_row(fig, ax, ds, ells, inits, label_fmt="ℓ = {:.1f}"):
    """A row of small shape outlines above the main axes, one per rod length."""
    if not ells:
        return
    box = ax.get_position()
    width = box.width / len(ells)
    extent = 0.5 * max(float(np.nanmax(ds["ell"].values)), 2.0) * 1.05
    for k, ell in enumerate(ells):
        sub = fig.add_axes([box.x0 + k * width, box.y1 + 0.01, width * 0.95, 0.14])
        for init in inits:
            sel = ds.sel(init=init) if "init" in ds.dims else ds
            point = sel.sel(ell=ell, method="nearest")
            if int(point["status"]) != CONVERGED:
                continue
            _outline(sub, point["rho"].values, point["z"].values, COLOURS[init])
        sub.set_xlim(-extent, extent)
        sub.set_ylim(-extent / 3.0, extent / 3.0)
        sub.set_aspect("equal")
        sub.axis("off")
        sub.set_title(label_fmt.format(float(point["ell"])), fontsize=7, pad=1)


def _mark_failed(ax, x, y, status):
    bad = status != CONVERGED
    if bad.any():
        ax.scatter(
            x[bad],
            np.where(np.isfinite(y[bad]), y[bad], 0.0),
            marker="x",
            c="crimson",
            s=20,
            label="not converged / failed",
            zorder=5,
        )


def plot_fig1(ds, insets, png, pdf, dpi):
    fig, ax = plt.subplots(figsize=(6.0, 5.6))
    fig.subplots_adjust(top=0.76, bottom=0.1, left=0.12, right=0.97)
    ell = ds["ell"].values
    good = ds["status"].values == CONVERGED
    for name, (style, label) in FORCE_STYLE.items():
        f = np.where(good, ds[name].values, np.nan)
        if style == "-":
            ax.plot(f, ell, "-", color="k", lw=1.2, label=label)
        else:
            ax.plot(
                f,
                ell,
                style,
                ms=4 if style == "o" else 3,
                mfc="k" if style == "o" else "none",
                color="k" if style == "o" else "0.45",
                ls="none",
                label=label,
            )
    _mark_failed(ax, ds["force"].values, ell, ds["status"].values)
    ranges = json.loads(ds.attrs.get("antisymmetric_unstable_ranges", "[]"))
    for k, (lo, hi) in enumerate(ranges):
        ax.axhspan(
            lo,
            hi,
            color="C3",
            alpha=0.12,
            lw=0,
            label="unstable to an antisymmetric mode (located)" if k == 0 else None,
        )
    x, f = ds.attrs.get("ell_force_max"), ds.attrs.get("force_max")
    if x is not None and f is not None and np.isfinite(float(x)):
        ax.plot(
            [float(f)],
            [float(x)],
            "*",
            ms=11,
            mfc="C3",
            mec="k",
            mew=0.5,
            label=f"force maximum f = {float(f):.3f} at ℓ = {float(x):.4f}",
        )
    ax.set_xlabel("rod force f = F R0 / (4πκ)")
    ax.set_ylabel("pole separation ℓ / R0")
    p = ds.attrs.get("pressure", "")
    ax.set_title(
        f"Fig. 1: area fixed, p = {p}, symmetric shapes, N = {ds.attrs.get('N')}",
        fontsize=9,
        pad=70,
    )
    ax.legend(fontsize=7, loc="upper left")
    _inset_row(fig, ax, ds, insets, ["symmetric"])
    fig.savefig(png, dpi=dpi)
    fig.savefig(pdf)
    plt.close(fig)


#: the located special lengths (variable ``located_ell``): colour, line style, marker, label
LOCATED_STYLE = {
    "ell_free": ("0.35", "-", "o", "located: free shape f = 0"),
    "ell_protrusion": ("C2", "-", "^", "protrusion ℓ_c"),
    "ell_branch_point": ("C3", "-", "*", "branch point"),
    "ell_energy_crossing": ("C4", "--", "D", "equal energies"),
    "ell_metastable_end": ("C5", "-", "v", "metastable end"),
}


def draw_located(ax, ds) -> list[str]:
    """Vertical lines and markers on E = 0 at the located special lengths (``located_ell``,
    from :func:`located_lengths`); returns the names drawn.  A supercritical branch point
    is labelled as the start of the one-tube branch; an energy crossing at the branch
    point is drawn there with its own label."""
    if "located_ell" not in ds:
        return []
    kind = str(ds.attrs.get("branch_point_type", ""))
    drawn = []
    for name, x in zip(ds["special_length"].values, ds["located_ell"].values):
        name = str(name)
        if not np.isfinite(x) or name not in LOCATED_STYLE:
            continue
        colour, ls, marker, label = LOCATED_STYLE[name]
        if name == "ell_branch_point" and kind in ("supercritical", "subcritical"):
            label = f"{label}, {kind} (one-tube branch starts)"
        ax.axvline(float(x), color=colour, ls=ls, lw=0.9, alpha=0.8)
        ax.plot(
            [float(x)],
            [0.0],
            marker=marker,
            ls="",
            ms=13 if marker == "*" else 6,
            mfc=colour,
            mec="k",
            mew=0.5,
            zorder=7 if marker == "*" else 8,
            label=f"{label} = {float(x):.4f}",
        )
        drawn.append(name)
    return drawn


def _unstable_either(ds):
    """0 where either state is linearly unstable, 1 where both are stable, -1 unknown;
    None if the dataset has no stability information."""
    names = [f"stable_{init}_state" for init in ("symmetric", "asymmetric")]
    if not all(name in ds for name in names):
        return None
    s, a = (ds[name].values for name in names)
    return np.where((s == 0) | (a == 0), 0, np.where((s == 1) & (a == 1), 1, -1))


def plot_fig2a(ds, insets, png, pdf, dpi):
    fig, ax = plt.subplots(figsize=(6.0, 5.0))
    fig.subplots_adjust(top=0.74, bottom=0.11, left=0.15, right=0.97)
    ell = ds["ell"].values
    de = ds["energy_difference"].values
    one = ds["one_tube_branch"].values == 1
    ax.axhline(0.0, color="0.6", lw=0.8)
    stability = _unstable_either(ds)
    if stability_segments(ax, ell, de, stability, "k"):
        ax.plot([], [], "k--", lw=0.8, label="dashed: a state linearly unstable")
    draw_located(ax, ds)
    ax.plot(ell[one], de[one], "o", color=COLOURS["asymmetric"], ms=4, label="one tube found")
    ax.plot(
        ell[~one],
        de[~one],
        "o",
        mfc="none",
        color="0.4",
        ms=4,
        label="asymmetric start relaxed to the symmetric shape",
    )
    status = ds["status"].values
    bad = (status != CONVERGED).any(axis=0) if status.ndim == 2 else status != CONVERGED
    if bad.any():
        ax.scatter(
            ell[bad],
            np.zeros(bad.sum()),
            marker="x",
            c="crimson",
            s=20,
            label="not converged / failed",
        )
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo, max(hi, 0.0) + 0.06 * (hi - lo))  # the marks on E = 0 in full
    ax.set_xlabel("rod length ℓ / R0")
    ax.set_ylabel("E_asym − E_sym  [8πκ]")
    ax.set_title(
        f"Fig. 2a: v = {ds.attrs.get('v', '')}, N = {ds.attrs.get('N', '')}", fontsize=9, pad=62
    )
    ax.legend(fontsize=6, loc="upper right", framealpha=0.9)
    _inset_row(fig, ax, ds, insets, ["symmetric", "asymmetric"])
    fig.savefig(png, dpi=dpi)
    fig.savefig(pdf)
    plt.close(fig)


def plot_fig2c(ds, insets, png, pdf, dpi):
    fig, ax = plt.subplots(figsize=(6.0, 5.0))
    fig.subplots_adjust(top=0.74, bottom=0.11, left=0.12, right=0.97)
    ell = ds["ell"].values
    for init in ("symmetric", "asymmetric"):
        sel = ds.sel(init=init)
        good = sel["status"].values == CONVERGED
        f = np.where(good, sel["force_multiplier"].values, np.nan)
        fa = np.where(good, sel["force_axial"].values, np.nan)
        marker = "o" if init == "symmetric" else "D"
        ax.plot(
            ell,
            f,
            marker,
            ms=3.5,
            color=COLOURS[init],
            mfc="none" if init != "symmetric" else COLOURS[init],
            ls="none",
            label=f"{init} start, multiplier",
        )
        ax.plot(ell, fa, "-", color=COLOURS[init], lw=1.0, label=f"{init} start, axial")
        _mark_failed(ax, ell, sel["force"].values, sel["status"].values)
    lc = ds.attrs.get("ell_protrusion")
    if lc is not None and np.isfinite(float(lc)):
        lc = float(lc)
        ax.axvline(lc, color="0.3", ls=":", lw=1.0)
        ax.text(lc, ax.get_ylim()[1] * 0.97, f" ℓ_c = {lc:.4f} (located)", fontsize=8, va="top")
    ax.set_xlabel("rod length ℓ / R0")
    ax.set_ylabel("rod force f = F R0 / (4πκ)")
    ax.set_title(
        f"Fig. 2c: v = {ds.attrs.get('v', '')}, N = {ds.attrs.get('N', '')}", fontsize=9, pad=62
    )
    ax.legend(fontsize=7, loc="lower right")
    _inset_row(fig, ax, ds, insets, ["symmetric", "asymmetric"])
    fig.savefig(png, dpi=dpi)
    fig.savefig(pdf)
    plt.close(fig)


def plot(ds: xr.Dataset, png: str, pdf: str, insets, dpi: int = 150) -> None:
    figure = str(ds.attrs.get("figure", ""))
    drawer = {"1": plot_fig1, "2a": plot_fig2a, "2c": plot_fig2c}[figure]
    drawer(ds, [float(x) for x in insets], png, pdf, dpi)
    log.info("figure %s written to %s and %s", figure, png, pdf)


def fig1(job, branches_path, out, png, pdf, insets, dpi) -> None:
    ds = fig1_data(job, open_branch_file(branches_path))
    write_netcdf(ds, out)
    plot(ds, png, pdf, insets, dpi)


def fig2(job, branches_path, out_a, out_c, png_a, pdf_a, png_c, pdf_c, insets, dpi) -> None:
    a, c = fig2_data(job, open_branch_file(branches_path))
    write_netcdf(a, out_a)
    write_netcdf(c, out_c)
    plot(a, png_a, pdf_a, insets, dpi)
    plot(c, png_c, pdf_c, insets, dpi)
