"""Rod filament figures of Sec. 3: data and plots of Figs. 1, 2a and 2c.

Tasks (``snakemake.params.task`` from ``workflow/rules/rod.smk``, or the first command-line
argument)

``fig1_data``   the symmetric branch at fixed area and pressure (p = −80), ``fig1.nc``
``fig2c_data``  the symmetric and asymmetric branches at v = 0.7 (dim ``init``) with the
                critical length ℓ_c by every criterion, ``fig2c.nc``
``fig2a_data``  E_asym − E_sym from ``fig2c.nc``, ``fig2a.nc`` (with the linear stability
                of both states when the branches carry ``stable``; the curve is drawn
                dashed where either is unstable, and the special lengths marked)
``plot``        the figure of an input file (fig1, fig2a or fig2c), PNG and PDF

Command line: ``python workflow/scripts/rod_figures.py fig1_data OUT.nc '<job json>'``,
``... fig2a_data IN.nc OUT.nc``, ``... plot IN.nc OUT.png OUT.pdf [insets json]``.
"""

import json
import logging
import math
import sys

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr

from vesicle import boundaries, rod
from vesicle.boundary_curves import BOUNDARIES
from vesicle.io import logged, provenance, status_code, write_netcdf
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


def grid(spec) -> np.ndarray:
    """Rod lengths from ``{start, stop, step}`` (stop included on the grid) or a list."""
    if isinstance(spec, dict):
        start, stop, step = (float(spec[k]) for k in ("start", "stop", "step"))
        count = math.floor((stop - start) / step + 1e-9) + 1
        return np.round(start + step * np.arange(count), 10)
    return np.round(np.asarray(list(spec), dtype=float), 10)


def _numerics(job: dict) -> dict:
    return {k: job[k] for k in ("n", "tol", "max_wall_per_point")}


def fig1_data(job: dict, out: str) -> None:
    ells = grid(job["ell"])
    ds = rod.rod_branch(None, ells, init="symmetric", pressure=job["pressure"], **_numerics(job))
    ds.attrs.update(provenance(figure="1", job=job))
    good = ds["status"].values == CONVERGED
    if good.any():
        k = int(np.nanargmax(np.where(good, ds["force_axial"].values, np.nan)))
        ds.attrs["ell_at_max_force_axial"] = float(ds["ell"].values[k])
        ds.attrs["max_force_axial"] = float(ds["force_axial"].values[k])
    write_netcdf(ds, out)
    log.info("fig1: %d points, %d converged", ds.sizes["ell"], int(good.sum()))


def fig2c_data(job: dict, out: str) -> None:
    ells = grid(job["ell"])
    pair = rod.rod_branches(job["v"], ells, inits=rod.BRANCH_INITS, **_numerics(job))
    ds = xr.concat([pair[i] for i in rod.BRANCH_INITS], dim="init", combine_attrs="override")
    ds.attrs = {}
    ds = ds.assign_coords(
        init=("init", list(rod.BRANCH_INITS), {"units": "1", "long_name": "initial shape"})
    )
    ds.attrs.update(provenance(figure="2c", job=job, v=job["v"], N=job["n"], tol=job["tol"]))
    for key in ("free_pole_distance", "free_energy"):
        if key in pair["symmetric"].attrs:
            ds.attrs[key] = pair["symmetric"].attrs[key]
    sym = pair["symmetric"]
    for force in ("force_multiplier", "force_axial"):
        for method, value in rod.critical_lengths(sym, force=force).items():
            ds.attrs[f"ell_c_{method}_{force}"] = value
    write_netcdf(ds, out)
    log.info("fig2c: ell_c (curvature, axial) = %s", ds.attrs.get("ell_c_curvature_force_axial"))


def located_lengths(v: float, spec: dict, path: str | None = None) -> dict:
    """The special lengths of :func:`vesicle.boundaries.rod_boundaries` at ``v``: the v row
    of the located-boundaries file ``path`` (``results/rod_boundaries.nc``) if given, else
    located here at ``spec["n"]``, ``spec["tol"]``, ``spec["max_wall"]``.  Returns
    ``{"values": {name: ell or None}, "details": the JSON-ready answer, "source": ...}``."""
    names = [name for name, _ in BOUNDARIES["rod"]]
    if path is not None:
        with xr.open_dataset(path) as ds:
            ds = ds.load()
        near = np.flatnonzero(np.abs(ds["v"].values - v) < 1e-9)
        if near.size == 0:
            raise ValueError(f"v = {v} is not among the v of {path}: {ds['v'].values}")
        row = ds.isel(v=int(near[0]))
        if int(row["status"]) != 0:
            raise ArithmeticError(f"the boundaries at v = {v} failed: {row['message'].values}")
        details = json.loads(str(row["details"].values))
        source = f"{path} (v = {v}, N = {ds.attrs.get('N')})"
    else:
        details = boundaries.rod_boundaries(
            float(v), int(spec["n"]), tol=float(spec["tol"]), max_wall=float(spec["max_wall"])
        )
        source = f"vesicle.boundaries.rod_boundaries (v = {v}, N = {spec['n']})"
    values = {}
    for name in names:
        x = details.get(name)
        values[name] = None if x is None or not np.isfinite(float(x)) else float(x)
    return {"values": values, "details": details, "source": source}


def fig2a_data(job: dict, src: str, out: str, boundaries_path: str | None = None) -> None:
    with xr.open_dataset(src) as both:
        both = both.load()
    sym = both.sel(init="symmetric", drop=True)
    asym = both.sel(init="asymmetric", drop=True)
    good = (sym["status"] == CONVERGED) & (asym["status"] == CONVERGED)
    de = (asym["free_energy"] - sym["free_energy"]).where(good)
    ds = xr.Dataset(
        {
            "energy_difference": de.assign_attrs(
                units="8 pi kappa",
                long_name="energy of the asymmetric minus the symmetric state (Fig. 2a)",
            ),
            "energy_symmetric": sym["energy"].assign_attrs(long_name="energy, symmetric start"),
            "energy_asymmetric": asym["energy"].assign_attrs(long_name="energy, asymmetric start"),
            "one_tube_branch": asym["one_tube_branch"],
            "asymmetry": asym["asymmetry"],
            "morphology_symmetric": sym["morphology"],
            "morphology_asymmetric": asym["morphology"],
            "rho": both["rho"],
            "z": both["z"],
            "status": both["status"],
        }
    )
    if "stable" in both:  # linear stability of each state, where the branches carry it
        for init in ("symmetric", "asymmetric"):
            ds[f"stable_{init}"] = both["stable"].sel(init=init, drop=True)
    spec = job.get("boundaries")
    if spec is not None:
        got = located_lengths(float(both.attrs["v"]), spec, boundaries_path)
        names = [name for name, _ in BOUNDARIES["rod"]]
        ds["located_ell"] = xr.DataArray(
            [np.nan if got["values"][k] is None else got["values"][k] for k in names],
            dims="special_length",
            attrs={
                "units": "R0",
                "long_name": "rod length of each special length located by continuation "
                "(vesicle.boundaries.rod_boundaries; NaN: none)",
            },
        )
        ds = ds.assign_coords(
            special_length=(
                "special_length",
                names,
                {"units": "1", "long_name": "special length of the symmetric branch"},
            )
        )
        ds["located_ell_long_name"] = xr.DataArray(
            [text for _, text in BOUNDARIES["rod"]],
            dims="special_length",
            attrs={"units": "1", "long_name": "what each special length is"},
        )
        ds.attrs["branch_point_type"] = str(got["details"].get("branch_point_type"))
        ds.attrs["located_source"] = got["source"]
        ds.attrs["located_details"] = json.dumps(got["details"], sort_keys=True, default=str)
    ds.attrs.update(provenance(figure="2a", job=job, source=src))
    for key in ("v", "N", "tol", *(k for k in both.attrs if k in SPECIAL_ELL)):
        if key in both.attrs:
            ds.attrs[key] = both.attrs[key]
    write_netcdf(ds, out)
    log.info("fig2a: min dE = %s", float(de.min()) if good.any() else math.nan)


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


#: special rod lengths marked on Fig. 2a when the dataset carries them (attributes): label
SPECIAL_ELL = {
    "ell_c_curvature_force_axial": "protrusion ℓ_c (grid)",
    "ell_branch_point": "branch point",
    "ell_energy_crossing": "equal energies",
    "ell_metastable_end": "metastable end",
}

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
    names = [f"stable_{init}" for init in ("symmetric", "asymmetric")]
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
    located = draw_located(ax, ds)
    for k, (key, label) in enumerate(SPECIAL_ELL.items()):
        x = ds.attrs.get(key)
        if key in located:  # located: drawn above
            continue
        if x is not None and np.isfinite(float(x)):
            ax.axvline(float(x), color=f"C{k + 2}", ls=":", lw=1.0, label=f"{label} = {x:.3g}")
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
    lc = ds.attrs.get("ell_c_curvature_force_axial")
    if lc is not None and np.isfinite(lc):
        ax.axvline(lc, color="0.3", ls=":", lw=1.0)
        ax.text(lc, ax.get_ylim()[1] * 0.97, f" ℓ_c = {lc:.2f}", fontsize=8, va="top")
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


def plot(src: str, png: str, pdf: str, insets, dpi: int = 150) -> None:
    with xr.open_dataset(src) as ds:
        ds = ds.load()
    figure = str(ds.attrs.get("figure", ""))
    drawer = {"1": plot_fig1, "2a": plot_fig2a, "2c": plot_fig2c}[figure]
    drawer(ds, [float(x) for x in insets], png, pdf, dpi)
    log.info("figure %s written to %s and %s", figure, png, pdf)


def run(task: str, inputs, outputs, job=None, insets=(), dpi=150) -> None:
    if task == "fig1_data":
        fig1_data(job, outputs[0])
    elif task == "fig2c_data":
        fig2c_data(job, outputs[0])
    elif task == "fig2a_data":
        fig2a_data(job or {}, inputs[0], outputs[0], inputs[1] if len(inputs) > 1 else None)
    elif task == "plot":
        plot(inputs[0], outputs[0], outputs[1], insets, dpi)
    else:
        raise ValueError(f"unknown task {task!r}")


def _snakemake_main(smk) -> None:
    params = smk.params
    job = dict(params.job) if hasattr(params, "job") else None
    run(
        params.task,
        list(smk.input),
        [smk.output[0], *list(smk.output)[1:]],
        job=job,
        insets=list(getattr(params, "insets", [])),
        dpi=int(getattr(params, "dpi", 150)),
    )


def _cli(argv) -> None:
    task = argv[0]
    if task in ("fig1_data", "fig2c_data"):
        run(task, [], [argv[1]], job=json.loads(argv[2]))
    elif task == "fig2a_data":
        run(task, [argv[1]], [argv[2]])
    else:
        insets = json.loads(argv[4]) if len(argv) > 4 else []
        run(task, [argv[1]], [argv[2], argv[3]], insets=insets)


if __name__ == "__main__":
    if "snakemake" in globals():
        smk = snakemake  # noqa: F821 (provided by Snakemake's script directive)
        with logged(smk.log[0], "rod figure job"):
            _snakemake_main(smk)
    else:
        logging.basicConfig(level=logging.INFO)
        _cli(sys.argv[1:])
