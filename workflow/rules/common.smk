# Shared helpers of the workflow: the checks of the config beyond its schema, the
# parameter spaces of the sweeps, the per-job parameters, and the environment of the jobs.
# No rules here.

import importlib.util
import json
import os
import sys
import time

from snakemake.exceptions import WorkflowError

# The package is imported by the job scripts; use the source tree next to this workflow
# when it is not installed.
_SRC = os.path.join(workflow.basedir, "src")
if importlib.util.find_spec("vesicle") is None and os.path.isdir(_SRC):
    _paths = [_SRC, os.environ.get("PYTHONPATH", "")]
    os.environ.update(PYTHONPATH=os.pathsep.join(p for p in _paths if p))

# What the schema cannot check (empty or reversed grids, repeated values, v outside (0, 1],
# inits of the other family; vesicle.config), refused here at parse time, before any job.
if importlib.util.find_spec("vesicle") is None:
    sys.path.insert(0, _SRC)
from vesicle.config import ConfigError, validate_config

try:
    validate_config(config)
except ConfigError as _exc:
    raise WorkflowError(f"Error validating config: {_exc}") from None

# One BLAS thread per job (unless set by the user), so that `snakemake -j C` uses C cores.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, str(config["dask"]["blas_threads"]))

from vesicle.families import FAMILIES, FILAMENTS

SWEEP_FAMILIES = FILAMENTS
SWEEP_GRID = {family: FAMILIES[family].parameter for family in FILAMENTS}


def canonical_grid(spec):
    """A grid spec in one spelling (floats, fixed key order), so that rewriting the same
    grid differently in the config does not rerun anything."""
    if isinstance(spec, dict):
        return {key: float(spec[key]) for key in ("start", "stop", "step")}
    return [float(x) for x in spec]


def grid_values(spec):
    """The values of a grid spec (as vesicle.sweep.grid_from_spec: stop included when it
    falls on the grid, rounded to 10 decimals)."""
    spec = canonical_grid(spec)
    if isinstance(spec, dict):
        count = int((spec["stop"] - spec["start"]) / spec["step"] + 1e-9) + 1
        return [round(spec["start"] + k * spec["step"], 10) for k in range(count)]
    return [round(x, 10) for x in spec]


def sweep_n(family):
    """Grid intervals of the sweep of ``family``: its own N, or the top-level one if null."""
    n = config[family].get("N")
    return int(config["N"] if n is None else n)


# The located boundaries: their own v grid per family (null: the sweep's), N and tol.
BOUNDARY_DEFAULTS = {"max_wall": 300.0}


def boundary_setting(family, key):
    """A setting of the boundaries of ``family``, the sweep's or the top-level one if null."""
    section = (config.get("boundaries") or {}).get(family) or {}
    value = section.get(key)
    if value is not None:
        return value
    fallback = {"v": config[family]["v"], "N": sweep_n(family), "tol": config["tol"]}
    return fallback[key] if key in fallback else BOUNDARY_DEFAULTS[key]


# The settings of the figures of Secs. 3-4 (Figs. 1, 2a, 2c, 3a, 3b).
_ROD_SECTION = dict(config.get("rod_figures") or {})
_ROD_FIG1 = dict(_ROD_SECTION.get("fig1") or {})
_ROD_FIG2 = dict(_ROD_SECTION.get("fig2") or {})
ROD_FIG = {
    "n": int(_ROD_SECTION.get("N") or max(sweep_n("rod"), 48)),
    "fig1": {
        "pressure": float(_ROD_FIG1.get("pressure", -80.0)),
        "ell": _ROD_FIG1.get("ell", {"start": 2.0, "stop": 5.0, "step": 0.1}),
        "insets": [float(x) for x in _ROD_FIG1.get("insets", [2.4, 3.2, 4.0, 4.8])],
    },
    "fig2": {
        "v": float(_ROD_FIG2.get("v", 0.7)),
        "ell": _ROD_FIG2.get("ell", {"start": 3.6, "stop": 7.0, "step": 0.1}),
        "insets": [float(x) for x in _ROD_FIG2.get("insets", [4.2, 5.0, 6.0, 7.0])],
    },
    "dpi": int(config.get("figures", {}).get("dpi", 150)),
}

RING_FIG = config.get("ring_figures", {}) or {}
RING_FIG_DEFAULTS = {
    "v": 0.7,
    "r": {"start": 0.02, "stop": 1.30, "step": 0.02},
    "extra_r": [1.305, 1.31, 1.315, 1.318],
    "N": None,
    "insets": [
        {"init": "prolate", "r": 0.05},
        {"init": "prolate", "r": 0.42},
        {"init": "prolate", "r": 0.9},
        {"init": "prolate", "r": 1.16},
        {"init": "oblate", "r": 0.7},
        {"init": "oblate", "r": 1.22},
        {"init": "oblate", "r": 1.3},
    ],
    "energy_ylim": [1.5, 4.6],
    "force_ylim": [-10.0, 12.0],
    "dpi": None,
}


def ring_fig_setting(key):
    value = RING_FIG.get(key)
    return RING_FIG_DEFAULTS[key] if value is None else value


def ring_fig_n():
    n = ring_fig_setting("N")
    return int(config["N"] if n is None else n)


def ring_fig_radii():
    return sorted(set(grid_values(ring_fig_setting("r")) + grid_values(ring_fig_setting("extra_r"))))


# --------------------------------------------------------------------------- branch jobs
# One job per (family, N, ensemble) computes every branch of that ensemble once, by the
# continuation engine (vesicle.rod_branches, vesicle.ring_branches), with a state at every
# parameter value a sweep or a figure asks for there: results/branches/<family>/N<N>/v~<v>.nc
# (or p~<p>.nc for the rod at fixed pressure, Fig. 1).  Everything else reads them.


def ensemble_name(v=None, pressure=None):
    return f"v~{float(v):.10g}" if v is not None else f"p~{float(pressure):.10g}"


def branch_path(family, n, v=None, pressure=None):
    return f"results/branches/{family}/N{int(n)}/{ensemble_name(v, pressure)}.nc"


def _branch_jobs():
    jobs = {}

    def add(family, n, v=None, pressure=None, targets=()):
        path = branch_path(family, n, v, pressure)
        job = jobs.setdefault(
            path,
            {
                "family": family,
                "v": None if v is None else float(v),
                "pressure": None if pressure is None else float(pressure),
                "n": int(n),
                "tol": float(boundary_setting(family, "tol")),
                "max_wall": float(boundary_setting(family, "max_wall")),
                "targets": [],
            },
        )
        job["targets"] = sorted(set(job["targets"]) | {round(float(t), 10) for t in targets})

    for family in FILAMENTS:
        grid = grid_values(config[family][SWEEP_GRID[family]])
        for v in config[family]["v"]:
            add(family, sweep_n(family), v, targets=grid)
        for v in boundary_setting(family, "v"):
            add(family, int(boundary_setting(family, "N")), v)
    add("rod", ROD_FIG["n"], ROD_FIG["fig2"]["v"], targets=grid_values(ROD_FIG["fig2"]["ell"]))
    add("rod", ROD_FIG["n"], pressure=ROD_FIG["fig1"]["pressure"],
        targets=grid_values(ROD_FIG["fig1"]["ell"]))
    add("ring", ring_fig_n(), float(ring_fig_setting("v")), targets=ring_fig_radii())
    return jobs


BRANCH_JOBS = _branch_jobs()


def branch_job_params(wildcards):
    """What one branch job computes, and nothing else (so that another v, family or
    figure does not rerun it)."""
    path = f"results/branches/{wildcards.family}/N{wildcards.n}/{wildcards.ensemble}.nc"
    return BRANCH_JOBS[path]


def sweep_branch_files(family):
    """The branch files of a sweep's v."""
    return [branch_path(family, sweep_n(family), v) for v in config[family]["v"]]


def boundary_branch_files(family):
    """The branch files of the v of the located boundaries."""
    n = int(boundary_setting(family, "N"))
    return [branch_path(family, n, v) for v in boundary_setting(family, "v")]


def phase_params(family):
    """What the grid and boundary datasets of a family depend on (beyond their inputs)."""
    return {
        "family": family,
        "grid": canonical_grid(config[family][SWEEP_GRID[family]]),
        "inits": list(config[family]["inits"]),
        "n": sweep_n(family),
        "tol": float(boundary_setting(family, "tol")),
        "max_wall": float(boundary_setting(family, "max_wall")),
        "boundary_n": int(boundary_setting(family, "N")),
    }


def figure_params(family):
    """What a phase-diagram figure depends on, in one spelling (as for the grids)."""
    x = SWEEP_GRID[family]
    shapes = [
        {"v": float(e["v"]), x: float(e[x]), **({"init": e["init"]} if "init" in e else {})}
        for e in config["typical_shapes"][family]
    ]
    return {
        "typical_shapes": shapes,
        "dpi": int(config["figures"]["dpi"]),
        "shape_size": float(config["figures"]["shape_size"]),
    }


# Local Dask workers run inside the job, so the job reserves them; a distributed cluster
# does the work elsewhere and the job only waits.
SWEEP_THREADS = 1 if config["dask"]["scheduler_address"] else config["dask"]["workers"]

PHASE_TARGETS = [
    "results/rod_phase.nc",
    "results/ring_phase.nc",
    "results/rod_boundaries.nc",
    "results/ring_boundaries.nc",
    "results/figures/fig2b_rod_phase.png",
    "results/figures/fig2b_rod_phase.pdf",
    "results/figures/fig3c_ring_phase.png",
    "results/figures/fig3c_ring_phase.pdf",
]


WORKFLOW_START = time.perf_counter()


def sweep_summaries():
    """One line per assembled phase dataset: point count, count per status, median wall
    time per point (from the ``summary`` attribute that phase_assemble.py stores)."""
    import sys

    import netCDF4

    if importlib.util.find_spec("vesicle") is None:
        sys.path.insert(0, _SRC)
    from vesicle.sweep import format_summary

    lines = []
    for family in SWEEP_FAMILIES:
        path = f"results/{family}_phase.nc"
        if not os.path.exists(path):
            continue
        with netCDF4.Dataset(path) as nc:
            summary = json.loads(nc.getncattr("summary"))
        lines.append(format_summary(summary, f"{family} phase ({path})"))
    return lines


# The order in which ready jobs start on the -j cores: the longest first (the
# longest-processing-time rule), then the drawings of those results, and last the many
# short branch jobs, which keep both cores busy to the end and feed the one chain that
# must run after all of them (the grid and boundary datasets, Figs. 2b and 3c).  Without
# it the longest job (Fig. 4's measured rates) may start last and run alone.  Snakemake
# starts ready jobs of higher priority first.
PRIORITY = {
    "impurity_fig4": 50,
    "impurity_run": 40,
    "figure_branches": 35,  # the branch files the figures of Secs. 3-4 read
    "drawing": 32,  # the figures (ready before the sweeps end)
    "sweep": 30,  # the branch jobs of the sweeps and what joins them into the diagrams
}
