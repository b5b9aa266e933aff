# Shared helpers of the workflow: the checks of the config beyond its schema, the
# parameter spaces of the sweeps, the per-job parameters, and the environment of the jobs.
# No rules here.  Every setting is read from the validated config, whose defaults the
# schema filled in (workflow/schemas/config.schema.yaml, the one place of the defaults):
# a null is resolved here as the schema states (the sweep's N, the top-level tol, ...).

import importlib.util
import json
import os
import sys
import time
from pathlib import Path

import pandas as pd
from snakemake.exceptions import WorkflowError
from snakemake.utils import Paramspace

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

SWEEP_FAMILIES = ("rod", "ring")
SWEEP_GRID = {"rod": "ell", "ring": "r"}


def setting(value, fallback):
    """A setting whose null means another one (the schema states which): ``fallback`` if
    ``value`` is None."""
    return fallback if value is None else value


def sweep_space(family):
    """Paramspace of the reduced volumes of a sweep: one job and one file per v."""
    values = [float(v) for v in config[family]["v"]]
    return Paramspace(pd.DataFrame({"v": values}), filename_params="*")


SWEEP_SPACES = {family: sweep_space(family) for family in SWEEP_FAMILIES}
# the path pattern of one v, "v~{v}" (identical for every family)
SWEEP_PATTERN = SWEEP_SPACES["rod"].wildcard_pattern


def sweep_pieces(family):
    """The per-v files of a sweep."""
    return [
        f"results/sweep/{family}/{instance}.nc"
        for instance in SWEEP_SPACES[family].instance_patterns
    ]


def canonical_grid(spec):
    """A grid spec in one spelling (floats, fixed key order), so that rewriting the same
    grid differently in the config does not rerun anything."""
    if isinstance(spec, dict):
        return {key: float(spec[key]) for key in ("start", "stop", "step")}
    return [float(x) for x in spec]


def sweep_n(family):
    """Grid intervals of the sweep of ``family``: its own N, or the top-level one if null."""
    return int(setting(config[family]["N"], config["N"]))


def sweep_job_params(wildcards):
    """What one job computes: only the keys it depends on, so that a change elsewhere in
    the config (another v, another family) does not rerun it."""
    family = wildcards.family
    section = config[family]
    v = float(SWEEP_SPACES[family].instance(wildcards)["v"])
    params = {
        "family": family,
        "v": v,
        "grid": canonical_grid(section[SWEEP_GRID[family]]),
        "inits": list(section["inits"]),
        "n": sweep_n(family),
        "tol": float(config["tol"]),
        "max_wall_per_point": float(config["max_wall_per_point"]),
    }
    return params


def sweep_assemble_params(wildcards):
    """What the assembly of a sweep depends on (beyond its input files)."""
    return {
        "family": wildcards.family,
        "n": sweep_n(wildcards.family),
        "force_zero_tol": float(config["phase"]["force_zero_tol"]),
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


# The located boundaries (boundaries.smk): their own v grid per family, one job per v.
def boundary_setting(family, key):
    """A setting of the boundaries of ``family``; v, N and tol null: the sweep's v and N,
    the top-level tol."""
    value = config["boundaries"][family][key]
    fallback = {"v": config[family]["v"], "N": sweep_n(family), "tol": config["tol"]}
    return setting(value, fallback.get(key))


def boundary_space(family):
    """Paramspace of the reduced volumes of the located boundaries: one job per v."""
    values = [float(v) for v in boundary_setting(family, "v")]
    return Paramspace(pd.DataFrame({"v": values}), filename_params="*")


BOUNDARY_SPACES = {family: boundary_space(family) for family in SWEEP_FAMILIES}


def boundary_pieces(family):
    """The per-v files of the located boundaries of a family."""
    return [
        f"results/boundaries/{family}/{instance}.nc"
        for instance in BOUNDARY_SPACES[family].instance_patterns
    ]


def boundary_job_params(wildcards):
    """What one job computes, and nothing else (so another v or family does not rerun it)."""
    family = wildcards.family
    return {
        "family": family,
        "v": float(BOUNDARY_SPACES[family].instance(wildcards)["v"]),
        "n": int(boundary_setting(family, "N")),
        "tol": float(boundary_setting(family, "tol")),
        "max_wall": float(boundary_setting(family, "max_wall")),
    }


def run_settings():
    """What this config runs (results/settings.json of the Snakefile): the config files
    read (``config_files``) and, under ``runs``, every family's N, grids, initial shapes and
    tolerances, from the parameters the rules give their jobs (the files as Snakemake
    merged them, the schema's defaults, the nulls resolved).  Called once every rule file
    is included (it reads their settings); each shipped config states ``runs`` in its
    header (tests/test_config.py)."""
    settings = {}
    for family in SWEEP_FAMILIES:
        grid = SWEEP_GRID[family]
        settings[family] = {
            "N": sweep_n(family),
            "tol": float(config["tol"]),
            "v": [float(v) for v in config[family]["v"]],
            grid: canonical_grid(config[family][grid]),
            "inits": list(config[family]["inits"]),
        }
        settings[f"boundaries.{family}"] = {
            "N": int(boundary_setting(family, "N")),
            "tol": float(boundary_setting(family, "tol")),
            "v": [float(v) for v in boundary_setting(family, "v")],
        }
    for fig, job in ROD_JOBS.items():
        settings[f"rod_figures.{fig}"] = {
            "N": job["n"],
            "tol": job["tol"],
            **({"v": job["v"]} if "v" in job else {}),
            "ell": canonical_grid(job["ell"]),
        }
    ring_fig = ring_fig_data_params()
    settings["ring_figures"] = {
        "N": ring_fig["n"],
        "tol": ring_fig["tol"],
        "v": ring_fig["v"],
        "r": canonical_grid(ring_fig["r"]),
        "extra_r": ring_fig["extra_r"],
    }
    settings["impurity"] = {
        key: IMPURITY_SET[key] for key in ("n", "rtol", "t_end", "n_frames", "fig4_n")
    }
    return {"config_files": [str(p) for p in workflow.configfiles], "runs": settings}


def write_settings(settings, path, log_path):
    """The ``settings`` job: :func:`run_settings` as JSON into ``path``, the config files
    into the log."""
    Path(path).write_text(json.dumps(settings, indent=1) + "\n")
    Path(log_path).write_text(f"config files read: {settings['config_files']}\n")


# Local Dask workers run inside the job, so the job reserves them; a distributed cluster
# does the work elsewhere and the job only waits.
SWEEP_THREADS = 1 if config["dask"]["scheduler_address"] else config["dask"]["workers"]

PHASE_TARGETS = [
    "results/rod_phase.nc",
    "results/ring_phase.nc",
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
# longest-processing-time rule), then the drawings of those results, and last the sweep and
# boundary jobs, many short ones that keep both cores busy to the end and feed the one
# chain that must run after all of them (joining the pieces, drawing Figs. 2b and 3c).
# Without it the longest job (Fig. 4's measured rates) may start last and run alone, or
# the drawings wait until the end.  Snakemake starts ready jobs of higher priority first.
PRIORITY = {
    "impurity_fig4": 50,
    "impurity_run": 40,
    "long_data": 35,  # the data of Figs. 1, 2c and 3a-b: one long job each
    "drawing": 32,  # the figures of those (ready before the sweeps end)
    "sweep": 30,  # the sweep and boundary jobs and what joins them into the diagrams
}
