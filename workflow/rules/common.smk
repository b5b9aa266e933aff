# Shared helpers of the workflow: the checks of the config beyond its schema, the branch
# jobs and their parameters, the per-job parameters, and the environment of the jobs.
# No rules here.  Every setting is read from the validated config, whose defaults the
# schema filled in (workflow/schemas/config.schema.yaml, the one place of the defaults):
# a null is resolved here as the schema states (the sweep's N, the top-level tol, ...).

import importlib.util
import json
import math
import os
import time
from pathlib import Path

from snakemake.exceptions import WorkflowError

# The rules and their scripts import the vesicle package: it is installed into the Python
# that runs Snakemake (README) and into the conda env of workflow/envs/vesicle.yaml.
if importlib.util.find_spec("vesicle") is None:
    raise WorkflowError(
        "the vesicle package is not installed in this Python: pip install -e '.[workflow]' "
        "in the repository (README)"
    )

# What the schema cannot check (empty or reversed grids, repeated values, v outside (0, 1],
# inits of the other family; vesicle.pipeline.config), refused here at parse time, before any job.
from vesicle.pipeline.config import CURVES_V_START, ConfigError, validate_config

try:
    validate_config(config)
except ConfigError as _exc:
    raise WorkflowError(f"Error validating config: {_exc}") from None

# One BLAS thread per job (unless set by the user), so that `snakemake -j C` uses C cores;
# VESICLE_THREADS is the limit the package's entry points apply (vesicle.numerics.threads).
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "VESICLE_THREADS"):
    os.environ.setdefault(_var, str(config["dask"]["blas_threads"]))

from vesicle.pipeline.families import FAMILIES, FILAMENTS

SWEEP_FAMILIES = FILAMENTS
SWEEP_GRID = {family: FAMILIES[family].parameter for family in FILAMENTS}


def canonical_grid(spec):
    """A grid spec in one spelling (floats, fixed key order), so that rewriting the same
    grid differently in the config does not rerun anything."""
    if isinstance(spec, dict):
        return {key: float(spec[key]) for key in ("start", "stop", "step")}
    return [float(x) for x in spec]


def grid_values(spec):
    """The values of a grid spec (as vesicle.pipeline.sweep.grid_from_spec: stop included when it
    falls on the grid, rounded to 10 decimals)."""
    spec = canonical_grid(spec)
    if isinstance(spec, dict):
        count = int((spec["stop"] - spec["start"]) / spec["step"] + 1e-9) + 1
        return [round(spec["start"] + k * spec["step"], 10) for k in range(count)]
    return [round(x, 10) for x in spec]


def setting(value, fallback):
    """A setting whose null means another one (the schema states which): ``fallback`` if
    ``value`` is None."""
    return fallback if value is None else value


def sweep_n(family):
    """Grid intervals of the sweep of ``family``: its own N, or the top-level one if null."""
    return int(setting(config[family]["N"], config["N"]))


def boundary_setting(family, key):
    """A setting of the branches of ``family`` (config ``boundaries.<family>``); v, N and
    tol null: the sweep's v and N, the top-level tol."""
    value = config["boundaries"][family][key]
    fallback = {"v": config[family]["v"], "N": sweep_n(family), "tol": config["tol"]}
    return setting(value, fallback.get(key))


def curve_volumes(family):
    """The grid of the traced boundaries of ``family``: the boundaries' volumes, sorted."""
    return sorted(round(float(v), 10) for v in boundary_setting(family, "v"))


def curves_traced(family):
    """Whether the boundaries of ``family`` are traced in v (their volumes span a range)."""
    return len(curve_volumes(family)) > 1


def curve_start(family):
    """The v the curves start from: ``curves.<family>.v_start`` (validate_config holds it
    within the range of the volumes), null: CURVES_V_START moved into that range."""
    vs = curve_volumes(family)
    v_start = setting(config["curves"][family]["v_start"], CURVES_V_START)
    return round(min(max(float(v_start), vs[0]), vs[-1]), 10)


# The settings of the figures of Secs. 3-4 (Figs. 1, 2a, 2c, 3a, 3b).
_ROD_SECTION = config["rod_figures"]
ROD_FIG = {
    "n": int(setting(_ROD_SECTION["N"], sweep_n("rod"))),
    "fig1": {
        "pressure": float(_ROD_SECTION["fig1"]["pressure"]),
        "ell": _ROD_SECTION["fig1"]["ell"],
        "insets": [float(x) for x in _ROD_SECTION["fig1"]["insets"]],
    },
    "fig2": {
        "v": float(_ROD_SECTION["fig2"]["v"]),
        "ell": _ROD_SECTION["fig2"]["ell"],
        "insets": [float(x) for x in _ROD_SECTION["fig2"]["insets"]],
    },
    "dpi": int(config["figures"]["dpi"]),
}

RING_FIG = config["ring_figures"]


def ring_fig_n():
    return int(setting(RING_FIG["N"], config["N"]))


def ring_fig_radii():
    return sorted(set(grid_values(RING_FIG["r"]) + grid_values(RING_FIG["extra_r"])))


def ring_fig_draw_params():
    return {
        "insets": [dict(x) for x in RING_FIG["insets"]],
        "energy_ylim": RING_FIG["energy_ylim"],
        "force_ylim": RING_FIG["force_ylim"],
        "dpi": int(setting(RING_FIG["dpi"], config["figures"]["dpi"])),
    }


# --------------------------------------------------------------------------- branch jobs
# One job per (family, N, ensemble) computes every branch of that ensemble once, by the
# continuation engine (vesicle.filaments.rod.branches, vesicle.filaments.ring.branches), with a state at every
# parameter value a sweep or a figure asks for there: results/branches/<family>/N<N>/v~<v>.nc
# (or p~<p>.nc for the rod at fixed pressure, Fig. 1).  Everything else reads them.  A ring
# job computes with the ring's model of the config (ring.model), one of its params: a
# change of model reruns the ring jobs, and only them.  When ring.inits names
# ``asymmetric``, the ring jobs of the sweep and of Fig. 3 also follow the mirror-asymmetric
# branches switched onto at the antisymmetric branch points (param ``asymmetric``: a
# change of ring.inits that adds or drops it reruns those jobs).


def ring_asymmetric():
    """Whether the ring's sweep asks for the asymmetric states (ring.inits)."""
    return "asymmetric" in config["ring"]["inits"]


def family_c0(family):
    """The spontaneous curvatures of a family's sweep (``<family>.c0``), sorted: each gives
    its own branch jobs, located and traced boundaries (c0 = 0 those of the paper)."""
    return sorted(round(float(c), 10) + 0.0 for c in config[family]["c0"])


def c0_tag(c0):
    """The part of a file name that says its c0: empty at c0 = 0 (the paper's files keep
    their names), ``_c0~<c0>`` otherwise."""
    return "" if float(c0) == 0.0 else f"_c0~{float(c0):.10g}"


def ensemble_name(v=None, pressure=None, c0=0.0):
    base = f"v~{float(v):.10g}" if v is not None else f"p~{float(pressure):.10g}"
    return base + c0_tag(c0)


def branch_path(family, n, v=None, pressure=None, c0=0.0):
    return f"results/branches/{family}/N{int(n)}/{ensemble_name(v, pressure, c0)}.nc"


def _branch_jobs():
    jobs = {}

    def add(family, n, v=None, pressure=None, targets=(), asymmetric=False, c0=0.0):
        path = branch_path(family, n, v, pressure, c0)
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
                # a param only where it is not the paper's 0, so that the c0 = 0 jobs keep
                # their params (and are not rerun) whatever c0 the config adds
                **({"c0": float(c0)} if float(c0) != 0.0 else {}),
            },
        )
        if family == "ring":
            job["ring_model"] = str(config["ring"]["model"])
            job["asymmetric"] = bool(job.get("asymmetric", False) or asymmetric)
        job["targets"] = sorted(set(job["targets"]) | {round(float(t), 10) for t in targets})

    for family in FILAMENTS:
        grid = grid_values(config[family][SWEEP_GRID[family]])
        for c0 in family_c0(family):
            for v in config[family]["v"]:
                add(family, sweep_n(family), v, targets=grid,
                    asymmetric=family == "ring" and ring_asymmetric(), c0=c0)
            for v in boundary_setting(family, "v"):
                add(family, int(boundary_setting(family, "N")), v, c0=c0)
            if curves_traced(family):  # the start of the traced boundaries
                add(family, int(boundary_setting(family, "N")), curve_start(family), c0=c0)
        if c0_curves_traced(family):  # the (c0, parameter) diagram: every c0 at its v
            for c0 in family_c0(family):
                add(family, int(boundary_setting(family, "N")), c0_curve_v(family), c0=c0)
    add("rod", ROD_FIG["n"], ROD_FIG["fig2"]["v"], targets=grid_values(ROD_FIG["fig2"]["ell"]))
    add("rod", ROD_FIG["n"], pressure=ROD_FIG["fig1"]["pressure"],
        targets=grid_values(ROD_FIG["fig1"]["ell"]))
    add("ring", ring_fig_n(), float(RING_FIG["v"]), targets=ring_fig_radii(),
        asymmetric=ring_asymmetric())
    return jobs


def c0_curves_traced(family):
    """Whether the config asks for the boundaries of ``family`` traced in c0
    (``c0_curves.<family>.enabled``; validate_config holds that the sweep has two c0)."""
    return bool(config["c0_curves"][family]["enabled"]) and len(family_c0(family)) > 1


def c0_curve_v(family):
    """The reduced volume of the (c0, parameter) diagram of ``family``."""
    return round(float(config["c0_curves"][family]["v"]), 10)


def c0_curve_start(family):
    """The c0 the curves in c0 start from: ``c0_curves.<family>.c0_start``, null: 0 moved
    into the range of the family's c0."""
    cs = family_c0(family)
    start = setting(config["c0_curves"][family]["c0_start"], 0.0)
    return round(min(max(float(start), cs[0]), cs[-1]), 10) + 0.0


BRANCH_JOBS = _branch_jobs()


def branch_job_params(wildcards):
    """What one branch job computes, and nothing else (so that another v, c0, family or
    figure does not rerun it)."""
    path = f"results/branches/{wildcards.family}/N{wildcards.n}/{wildcards.ensemble}.nc"
    return BRANCH_JOBS[path]


def sweep_branch_files(family):
    """The branch files of a sweep's (v, c0)."""
    n = sweep_n(family)
    return [
        branch_path(family, n, v, c0=c0) for c0 in family_c0(family) for v in config[family]["v"]
    ]


def boundary_branch_files(family, c0=None):
    """The branch files of the v of the located boundaries (at ``c0``, or at every c0 of the
    family)."""
    n = int(boundary_setting(family, "N"))
    c0s = family_c0(family) if c0 is None else [c0]
    return [branch_path(family, n, v, c0=c) for c in c0s for v in boundary_setting(family, "v")]


def curve_branch_files(family, c0=0.0):
    """The branch files the traced boundaries at ``c0`` read: the start's and those of the
    boundaries' volumes (their grid, checked against them and fallen back on)."""
    n = int(boundary_setting(family, "N"))
    files = boundary_branch_files(family, c0) + [branch_path(family, n, curve_start(family), c0=c0)]
    return sorted(set(files))


def curves_path(family, c0=0.0):
    """The traced boundaries of ``family`` at ``c0``."""
    return f"results/{family}_curves{c0_tag(c0)}.nc"


def c0_of_tag(tag):
    """The c0 of a file name's tag (:func:`c0_tag`)."""
    return float(tag.removeprefix("_c0~")) if tag else 0.0


def traced_curves(family):
    """The traced boundaries the family's figure draws, one file per c0 ([] if it has
    none)."""
    return [curves_path(family, c0) for c0 in family_c0(family)] if curves_traced(family) else []


def c0_curve_branch_files(family):
    """The branch files the boundaries traced in c0 read: one per c0 of the family, at the
    diagram's v (the start's among them)."""
    n = int(boundary_setting(family, "N"))
    return [branch_path(family, n, c0_curve_v(family), c0=c0) for c0 in family_c0(family)]


def c0_curve_params(family):
    """What the boundaries of a family traced in c0 depend on (beyond their input files)."""
    cs = family_c0(family)
    return {
        "family": family,
        "n": int(boundary_setting(family, "N")),
        "tol": float(boundary_setting(family, "tol")),
        "v": c0_curve_v(family),
        "c0_min": cs[0],
        "c0_max": cs[-1],
        "grid": cs,
        "c0_start": c0_curve_start(family),
        "max_wall": float(config["c0_curves"][family]["max_wall"]),
    }


def curve_params(family, c0=0.0):
    """What the traced boundaries of a family at ``c0`` depend on (beyond their input
    files; c0 a param where it is not 0, as for the branch jobs)."""
    vs = curve_volumes(family)
    return {
        **({"c0": float(c0)} if float(c0) != 0.0 else {}),
        "family": family,
        "n": int(boundary_setting(family, "N")),
        "tol": float(boundary_setting(family, "tol")),
        "v_min": vs[0],
        "v_max": vs[-1],
        "grid": vs,
        "v_start": curve_start(family),
        "max_wall": float(config["curves"][family]["max_wall"]),
    }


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
        **({"ring_model": str(config["ring"]["model"])} if family == "ring" else {}),
        # the c0 axis as a param only where it is not the paper's [0]
        **({"c0": family_c0(family)} if family_c0(family) != [0.0] else {}),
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


def run_settings():
    """What this config runs (results/settings.json of the Snakefile): the config files
    read (``config_files``) and, under ``runs``, every family's N, grids, initial shapes and
    tolerances, from the parameters the rules give their jobs (the files as Snakemake
    merged them, the schema's defaults, the nulls resolved).  Each shipped config states
    ``runs`` in its header (tests/test_config.py)."""
    settings = {}
    for family in SWEEP_FAMILIES:
        grid = SWEEP_GRID[family]
        settings[family] = {
            "N": sweep_n(family),
            "tol": float(boundary_setting(family, "tol")),
            "v": [float(v) for v in config[family]["v"]],
            grid: canonical_grid(config[family][grid]),
            "inits": list(config[family]["inits"]),
            **({"c0": family_c0(family)} if family_c0(family) != [0.0] else {}),
        }
        settings[f"boundaries.{family}"] = {
            "N": int(boundary_setting(family, "N")),
            "tol": float(boundary_setting(family, "tol")),
            "v": [float(v) for v in boundary_setting(family, "v")],
        }
    for family in SWEEP_FAMILIES:
        if curves_traced(family):
            job = curve_params(family)
            settings[f"curves.{family}"] = {
                key: job[key] for key in ("n", "tol", "grid", "v_start", "max_wall")
            }
            settings[f"curves.{family}"]["N"] = settings[f"curves.{family}"].pop("n")
            settings[f"curves.{family}"]["v"] = settings[f"curves.{family}"].pop("grid")
    for family in SWEEP_FAMILIES:
        if c0_curves_traced(family):
            job = c0_curve_params(family)
            settings[f"c0_curves.{family}"] = {
                "N": job["n"],
                "tol": job["tol"],
                "v": job["v"],
                "c0": job["grid"],
                "c0_start": job["c0_start"],
                "max_wall": job["max_wall"],
            }
    for fig in ("fig1", "fig2"):
        settings[f"rod_figures.{fig}"] = {
            "N": ROD_FIG["n"],
            "tol": float(boundary_setting("rod", "tol")),
            **({"v": ROD_FIG[fig]["v"]} if "v" in ROD_FIG[fig] else {}),
            "ell": canonical_grid(ROD_FIG[fig]["ell"]),
        }
    settings["ring_figures"] = {
        "N": ring_fig_n(),
        "tol": float(boundary_setting("ring", "tol")),
        "v": float(RING_FIG["v"]),
        "r": canonical_grid(RING_FIG["r"]),
        "extra_r": [float(x) for x in RING_FIG["extra_r"]],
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

# Memory (mem_mb, MB) and time limit (runtime, minutes) of the jobs, declared by every rule
# (docs/cluster.md): the largest peak resident memory and wall time of the rule's jobs in a
# run of config/paper.yaml (docs/benchmarks/paper_resources.tsv, bench/resources.py) times
# RESOURCE_MARGIN, rounded up to 100 MB and to the minute, at least the floors.
# tests/test_resources.py holds every declaration to that table.
RESOURCE_MARGIN = 1.5
MEM_FLOOR_MB = 1000
RUNTIME_FLOOR_MIN = 5


def budget_runtime(minutes, budget_s):
    """A job's runtime (minutes): the rule's measured one, or RESOURCE_MARGIN times the
    wall-clock budget ``budget_s`` (seconds) the config gives the job, if that is longer
    (so that SLURM does not stop a job the config lets run that long)."""
    return max(int(minutes), math.ceil(RESOURCE_MARGIN * float(budget_s) / 60.0))


PHASE_TARGETS = [
    "results/rod_phase.nc",
    "results/ring_phase.nc",
    "results/rod_boundaries.nc",
    "results/ring_boundaries.nc",
    *(path for family in FILAMENTS for path in traced_curves(family)),
    *(
        path
        for family, figure in (("rod", "rod_c0_ell"), ("ring", "ring_c0_r"))
        if c0_curves_traced(family)
        for path in (
            f"results/{family}_c0_curves.nc",
            f"results/figures/{figure}.png",
            f"results/figures/{figure}.pdf",
        )
    ),
    "results/figures/fig2b_rod_phase.png",
    "results/figures/fig2b_rod_phase.pdf",
    "results/figures/fig3c_ring_phase.png",
    "results/figures/fig3c_ring_phase.pdf",
    "results/figures/fig3c_ring_phase_stable.png",
    "results/figures/fig3c_ring_phase_stable.pdf",
]


WORKFLOW_START = time.perf_counter()


def sweep_summaries():
    """One line per assembled phase dataset: point count, count per status, median wall
    time per point (from the ``summary`` attribute that workflow/scripts/phase_data.py
    stores)."""

    import netCDF4

    from vesicle.pipeline.sweep import format_summary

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
    "drawing": 32,  # the figures (ready before the sweeps end)
    "sweep": 30,  # the branch jobs of the sweeps and what joins them into the diagrams
}
