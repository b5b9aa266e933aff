"""The runs, figures and summary of the impurity rules (Sec. 5; workflow/rules/impurity.smk),
one script each (no rule runs this module itself):

``impurity_run.py``      (rule ``impurity_run``, :func:`do_run`) one run of Figs. 5-9 from a
                         noisy sphere -> results/impurity/figN.nc
``impurity_figure.py``   (rule ``impurity_figure``, :func:`shapes_figure`,
                         :func:`kymograph_figure`) the shape with phi in colour at three
                         times (figN.png/.pdf) and the kymograph of phi(s, t) with the
                         dominant mode and domain count vs time (figN_kymograph.png)
``impurity_fig4.py``     (rule ``impurity_fig4``, :func:`fig4`) Fig. 4: beta+-(l) of Eq. 26
                         for lambda = 0 and 2, a2 = 1 (a) and -2 (b), with the rates
                         measured in the simulation at N = fig4_n
``impurity_summary.py``  (rule ``impurity_summary``, :func:`summary`) the digest of the
                         five runs -> results/impurity/summary.json and summary.md
"""

import json
import logging
import math

import numpy as np
import xarray as xr

from vesicle.impurities import ImpurityParams, linear_mode_rate, run_from_noise
from vesicle.impurities.linear_theory import growth_rates, most_unstable_mode
from vesicle.model.datasets import write_netcdf

log = logging.getLogger("impurity_figures")


def _pyplot():
    """matplotlib.pyplot on the Agg backend, imported by the drawing jobs only (a run job
    does not draw: the import costs about 1 s of CPU)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


#: l* and what the text of Sec. 5 says about each figure
PAPER = {
    "fig5": (6, "6 domains early, coarsening to 4; impurities on the convex parts"),
    "fig6": (6, "6 domains early, then coarsening"),
    "fig7": (5, "5 domains early"),
    "fig8": (9, "8 domains early"),
    "fig9": (5, "fair agreement with l* = 5; no coarsening under pressure"),
}


# ----------------------------------------------------------------------------- run


def do_run(job: dict, out: str) -> None:
    params = ImpurityParams(**job["params"])
    log.info("run %s: %s", job["figure"], json.dumps(job))
    run = run_from_noise(
        params,
        n=int(job["n"]),
        t_end=float(job["t_end"]),
        seed=int(job["seed"]),
        l_noise=int(job["l_noise"]),
        amplitude=float(job["amplitude"]),
        n_frames=int(job["n_frames"]),
        rtol=float(job["rtol"]),
        max_wall=float(job["max_wall"]),
    )
    ds = run.to_dataset()
    ds.attrs["figure"] = job["figure"]
    if job["figure"] in PAPER:
        ds.attrs["l_star_stated"] = PAPER[job["figure"]][0]
        ds.attrs["paper_observation"] = PAPER[job["figure"]][1]
    write_netcdf(ds, out)
    log.info("summary %s", json.dumps(run.summary(), default=float))


# ----------------------------------------------------------------------------- figures


def _params(ds: xr.Dataset) -> dict:
    return json.loads(ds.attrs["params"])


def _snapshot_indices(ds: xr.Dataset, snapshots) -> list[int]:
    t = ds["time"].values
    if snapshots:
        return [int(np.argmin(np.abs(t - float(s)))) for s in snapshots]
    summary = json.loads(ds.attrs["summary"])
    early = int(np.argmin(np.abs(t - summary["t_early_domains"])))
    late = len(t) - 1
    mid_t = math.sqrt(max(t[early], 1e-300) * t[late])
    mid = int(np.argmin(np.abs(t - mid_t)))
    return [early, max(mid, early), late]


def shapes_figure(ds: xr.Dataset, snapshots, png: str, pdf: str, dpi: int, name: str) -> None:
    """The meridian cross-section (both halves) coloured by phi at three times."""
    from matplotlib.collections import LineCollection
    from matplotlib.colors import Normalize

    plt = _pyplot()
    idx = _snapshot_indices(ds, snapshots)
    phi_all = np.concatenate([ds["phi"].values[i] for i in idx])
    vmax = float(np.max(np.abs(phi_all))) or 1.0
    norm = Normalize(-vmax, vmax)
    fig, axes = plt.subplots(1, 3, figsize=(10.5, 4.0), constrained_layout=True)
    extent = max(
        float(np.max(np.abs(np.concatenate([ds["rho"].values[i], ds["z"].values[i]])))) for i in idx
    )
    prm = _params(ds)
    for ax, i, letter in zip(axes, idx, "abc"):
        rho = ds["rho"].values[i]
        z = ds["z"].values[i]
        phi = ds["phi"].values[i]
        for sign in (1, -1):
            pts = np.column_stack((sign * rho, z))
            seg = np.stack((pts[:-1], pts[1:]), axis=1)
            lc = LineCollection(seg, cmap="RdBu_r", norm=norm, linewidths=3.0)
            lc.set_array(0.5 * (phi[:-1] + phi[1:]))
            ax.add_collection(lc)
        ax.plot([0, 0], [z[0], z[-1]], color="0.8", lw=0.5, ls=":")
        ax.set_xlim(-1.08 * extent, 1.08 * extent)
        ax.set_ylim(-1.08 * extent, 1.08 * extent)
        ax.set_aspect("equal")
        ax.set_xlabel(r"$\rho / R_0$")
        ax.set_title(
            f"({letter}) t = {ds['time'].values[i]:.3g}\n"
            f"domains {int(ds['domain_count'].values[i])}, "
            f"dominant l = {int(ds['dominant_mode'].values[i])}",
            fontsize=10,
        )
    axes[0].set_ylabel(r"$z / R_0$")
    fig.colorbar(
        plt.cm.ScalarMappable(norm=norm, cmap="RdBu_r"),
        ax=axes,
        shrink=0.8,
        label=r"$\phi = \Phi R_0^2$",
    )
    fig.suptitle(
        f"{name}: b = {prm['b']:g}, a2 = {prm['a2']:g}, a4 = {prm['a4']:g}, "
        f"λ = {prm['lam']:g}, d = {prm['d']:g}, c0 = {prm['c0']:g}, p = {prm['p']:g}, "
        f"N = {ds.attrs['N']}",
        fontsize=10,
    )
    fig.savefig(png, dpi=dpi)
    fig.savefig(pdf)
    plt.close(fig)


def kymograph_figure(ds: xr.Dataset, png: str, dpi: int, name: str) -> None:
    """phi(s/L, t) and the dominant mode and domain count against time (log time)."""
    plt = _pyplot()
    t = ds["time"].values
    keep = t > 0
    prm = _params(ds)
    lstar = most_unstable_mode(
        prm["b"], prm["a2"], prm["lam"], prm["d"], prm["c0"], prm["p"], l_min=2
    ).l
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    phi = ds["phi"].values[keep]
    # each time normalised by its own max |phi|, so that the selection of the pattern out of
    # the noise is visible as well as the coarsening (max |phi| is the grey curve, right)
    scaled = phi / np.maximum(np.max(np.abs(phi), axis=1, keepdims=True), 1e-300)
    s_over_l = ds["arclength_fraction"].values[keep]
    mesh = ax0.pcolormesh(
        s_over_l,
        np.broadcast_to(t[keep][:, None], s_over_l.shape),
        scaled,
        cmap="RdBu_r",
        vmin=-1.0,
        vmax=1.0,
        shading="nearest",
        rasterized=True,
    )
    ax0.set_yscale("log")
    ax0.set_xlabel("s / L (bottom pole to top pole)")
    ax0.set_ylabel("t")
    ax0.set_title(r"$\phi(s, t) / \max_s |\phi|$", fontsize=10)
    fig.colorbar(mesh, ax=ax0, label=r"$\phi / \max|\phi|$")
    shape_mode = ds["shape_dominant_mode"].values[keep].astype(float)
    amp = ds["shape_amplitude"].values[keep]
    shape_mode[amp < 1e-3 * np.max(amp)] = np.nan  # the discrete sphere's round-off
    ax1.step(
        t[keep],
        ds["dominant_mode"].values[keep],
        where="post",
        label="dominant mode of φ (arclength spectrum)",
    )
    ax1.step(
        t[keep],
        ds["domain_count"].values[keep],
        where="post",
        label="domain count (φ > 0 arcs in the cross-section)",
    )
    ax1.step(
        t[keep],
        shape_mode,
        where="post",
        lw=0.8,
        alpha=0.6,
        label="dominant shape mode (l ≥ 2)",
    )
    ax1.axhline(lstar, color="k", ls="--", lw=0.8, label=f"l* of Eq. 25 = {lstar}")
    if name in PAPER:
        ax1.axhline(
            PAPER[name][0],
            color="C3",
            ls=":",
            lw=1.0,
            label=f"l* stated in the text = {PAPER[name][0]}",
        )
    ax1.set_xscale("log")
    ax1.set_ylim(0, max(12, lstar + 3))
    ax1.set_xlabel("t")
    ax1.set_ylabel("l, domains")
    ax1.legend(fontsize=7, loc="upper left")
    ax1b = ax1.twinx()
    ax1b.semilogy(t[keep], ds["phi_max"].values[keep], color="0.5", lw=0.8)
    ax1b.set_ylabel("max |φ| (grey)")
    fig.suptitle(f"{name}: N = {ds.attrs['N']}, seed {ds.attrs['seed']}", fontsize=10)
    fig.savefig(png, dpi=dpi)
    plt.close(fig)


def fig4(job: dict, png: str, pdf: str, rates_out: str) -> None:
    """beta+-(l) of Eq. 26: (a) a2 = 1, (b) a2 = -2; lambda = 0 solid, lambda = 2 dashed;
    open stars: beta+ measured in the simulation at N = job['n']."""
    plt = _pyplot()
    base = {"b": 0.1, "a4": 1.0, "d": 1.0, "c0": 0.0, "p": 0.0}
    l_max = int(job["l_max"])
    ls = np.arange(1, l_max + 1)
    n_meas = int(job["n"])
    measured = []
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), constrained_layout=True)
    for ax, a2, letter in zip(axes, (1.0, -2.0), "ab"):
        top = 0.0
        for lam, ls_style, mk in ((0.0, "-", ("o", "^")), (2.0, "--", ("s", "D"))):
            bp, bm = growth_rates(ls, base["b"], a2, lam, base["d"], base["c0"], base["p"])
            top = max(top, float(np.max(bp)))
            ax.plot(ls, bp, ls_style, marker=mk[0], color="C0", ms=5, label=f"β+ λ = {lam:g}")
            ax.plot(ls, bm, ls_style, marker=mk[1], color="C1", ms=5, label=f"β− λ = {lam:g}")
            if n_meas:
                params = ImpurityParams(base["b"], a2, base["a4"], lam, base["d"])
                lm = list(range(2, min(l_max, 6) + 1))
                rates = [linear_mode_rate(params, l, n_meas) for l in lm]
                for r in rates:
                    measured.append({"a2": a2, "lam": lam, **r})
                ax.plot(
                    lm,
                    [r["measured"] for r in rates],
                    "*",
                    mfc="none",
                    mec="k",
                    ms=11,
                    label=f"β+ simulated, N = {n_meas}" if lam == 0.0 else None,
                )
        ax.axhline(0, color="0.6", lw=0.6)
        ax.set_ylim(-max(3.0 * top, 100.0), 1.35 * top)
        ax.set_xlabel("l")
        ax.set_ylabel("β")
        ax.set_title(f"({letter}) a2 = {a2:g}", fontsize=10)
        ax.legend(fontsize=7)
    fig.suptitle("Growth rates of Eq. 26: b = 0.1, a4 = 1, d = 1, c0 = 0, p = 0", fontsize=10)
    fig.savefig(png, dpi=int(job["dpi"]))
    fig.savefig(pdf)
    plt.close(fig)
    with open(rates_out, "w") as fh:
        json.dump({"n": n_meas, "rates": measured}, fh, indent=1)
    for r in measured:
        log.info(
            "a2=%g lam=%g l=%d beta+=%.3f measured=%.3f (%+.2f %%)",
            r["a2"],
            r["lam"],
            r["l"],
            r["beta_plus"],
            r["measured"],
            100 * r["rel_error"],
        )


# ----------------------------------------------------------------------------- summary


def summary(inputs: list[str], names: list[str], json_out: str, md_out: str) -> None:
    rows = []
    for path, name in zip(inputs, names):
        with xr.open_dataset(path) as ds:
            s = json.loads(ds.attrs["summary"])
            dc = ds["domain_count"].values
            t = ds["time"].values
        s["figure"] = name
        s["l_star_stated"] = PAPER.get(name, (None, ""))[0]
        s["paper_observation"] = PAPER.get(name, (None, ""))[1]
        ie = int(np.argmin(np.abs(t - s["t_early"])))
        s["domain_count_history"] = {
            f"{t[i]:.4g}": int(dc[i]) for i in np.unique(np.linspace(ie, len(t) - 1, 6).astype(int))
        }
        rows.append(s)
    with open(json_out, "w") as fh:
        json.dump(rows, fh, indent=1, default=float)
    head = (
        "| figure | b | a2 | λ | p | l* Eq. 25 | l* text | early t | early mode φ | "
        "early shape mode | early domains | late mode φ | late domains | coarsened | "
        "max abs ∫φ dA | max rel. area error | status | wall s |"
    )
    lines = [head, "|" + "---|" * 18]
    for s in rows:
        p = s["params"]
        lines.append(
            f"| {s['figure']} | {p['b']:g} | {p['a2']:g} | {p['lam']:g} | {p['p']:g} | "
            f"{s['l_star_linear']} | {s['l_star_stated']} | {s['t_early']:.3g} | "
            f"{s['early_dominant_mode']} | {s['early_shape_dominant_mode']} | "
            f"{s['early_domain_count']} | {s['late_dominant_mode']} | {s['late_domain_count']} | "
            f"{'yes' if s['coarsened'] else 'no'} | {s['max_abs_phi_integral']:.1e} | "
            f"{s['max_rel_area_error']:.1e} | {s['status']} | {s['wall_time']:.0f} |"
        )
    n = rows[0]["n"] if rows else "?"
    t_end = rows[0]["t_end"] if rows else "?"
    text = (
        f"Runs of Figs. 5-9 at N = {n} to t = {t_end} (seed {rows[0]['seed'] if rows else '?'})"
        "\n\n" + "\n".join(lines) + "\n"
    )
    with open(md_out, "w") as fh:
        fh.write(text)
    log.info("\n%s", text)
