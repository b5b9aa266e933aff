"""The located boundaries over v (vesicle.pipeline.located_boundaries) and their place in the
workflow.

The ring and the rod run the real continuation: on a small sweep, every change of the
lowest-energy shape (the morphology of each state, classified on its own) between
neighbouring grid values lies within one grid step of the located boundary of that v
(for the ring r_c where both shapes exist on both sides, else the end of a branch), and
every located r_c inside the grid has such a change next to it.  The rest runs against a
stand-in branch computation and its special points: dims and attributes, a failing v
recorded while the others succeed, the config checks, the figures drawing the curves, and
the workflow: a new boundary v reruns only its own branch job.
"""

import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml

from conftest import load_workflow_script as _script
from vesicle.filaments.rod import branches as rod_branches
from vesicle.model.datasets import write_netcdf
from vesicle.model.units import UNITS
from vesicle.pipeline import located_boundaries as boundary_curves
from vesicle.pipeline import sweep
from vesicle.pipeline.config import ConfigError, validate_config

ROOT = Path(__file__).resolve().parents[1]

N = 32
TOL = 1e-7
SWEEP_V = [0.7, 0.8]
SWEEP_R = {"start": 0.5, "stop": 1.3, "step": 0.1}
STEP = SWEEP_R["step"]


# --------------------------------------------------------------------------- ring, real


@pytest.fixture(scope="module")
def ring_pair():
    """A small ring grid sweep and the located ring boundaries at the same volumes."""
    files = []
    grid = sweep.sweep(
        "ring", SWEEP_V, SWEEP_R, n=N, tol=TOL, max_wall=120.0, progress=False, branch_files=files
    )
    located = boundary_curves.assemble([boundary_curves.from_branches("ring", f) for f in files])
    located.attrs["N"] = N
    return grid, located


def region_changes(grid):
    """(v, r_a, r_b, by_energy) for every change of the lowest-energy shape between
    neighbouring radii with a shape at both; ``by_energy``: both shapes converged at both."""
    r = grid["r"].values
    out = []
    for v in grid["v"].values:
        row = grid.sel(v=v)
        shape = row["branch_min"].values
        both = np.isfinite(row["energy_prolate"].values) & np.isfinite(row["energy_oblate"].values)
        for i in range(r.size - 1):
            if shape[i] >= 0 and shape[i + 1] >= 0 and shape[i] != shape[i + 1]:
                out.append((float(v), r[i], r[i + 1], bool(both[i] and both[i + 1])))
    return out


def _distance(x, a, b):
    """Distance from x to the interval [a, b]."""
    return max(a - x, x - b, 0.0)


def test_ring_grid_changes_lie_within_one_step_of_the_located_curves(ring_pair):
    grid, located = ring_pair
    assert (located["status"].values == 0).all(), located["message"].values
    changes = region_changes(grid)
    assert any(by_energy for *_, by_energy in changes), changes
    for v, a, b, by_energy in changes:
        loc = located["location"].sel(v=v)
        if by_energy:
            rc = float(loc.sel(boundary="r_c"))
            assert math.isfinite(rc), v
            assert _distance(rc, a, b) <= STEP + 1e-9, (v, a, b, rc)
        else:  # a shape stops existing: the end of a branch
            ends = [float(loc.sel(boundary=k)) for k in ("prolate_fold", "oblate_end")]
            assert min(_distance(x, a, b) for x in ends if math.isfinite(x)) <= STEP + 1e-9


def test_every_located_r_c_inside_the_grid_has_a_grid_change_next_to_it(ring_pair):
    grid, located = ring_pair
    r = grid["r"].values
    changes = region_changes(grid)
    checked = 0
    for v in located["v"].values:
        rc = float(located["location"].sel(v=v, boundary="r_c"))
        if not (math.isfinite(rc) and r[0] < rc < r[-1]):
            continue
        near = [_distance(rc, a, b) for w, a, b, e in changes if math.isclose(w, v) and e]
        assert near and min(near) <= STEP + 1e-9, (v, rc, changes)
        checked += 1
    assert checked == len(SWEEP_V)


def test_ring_dataset_dims_and_attributes(ring_pair, tmp_path):
    _, located = ring_pair
    path = write_netcdf(located, tmp_path / "ring_boundaries.nc")
    ds = xr.load_dataset(path)
    assert ds["location"].dims == ("v", "boundary")
    names = [name for name, _ in boundary_curves.BOUNDARIES["ring"]]
    assert list(ds["boundary"].values) == names
    assert ds["location"].attrs["units"] == UNITS["length"]
    assert ds["v"].attrs["units"] == UNITS["reduced_volume"]
    assert ds["wall_time"].attrs["units"] == UNITS["seconds"]
    for name in ds.variables:
        assert "long_name" in ds[name].attrs and "units" in ds[name].attrs, name
    assert len(set(ds["boundary_long_name"].values)) == len(names)
    assert ds.attrs["N"] == N and ds.attrs["family"] == "ring"
    details = json.loads(str(ds["details"].values[0]))
    assert details["v"] == pytest.approx(SWEEP_V[0])
    # the oblate branch at these volumes ends at its fold
    loc = ds["location"]
    np.testing.assert_allclose(loc.sel(boundary="oblate_end"), loc.sel(boundary="oblate_fold"))


# --------------------------------------------------------------------------- rod, real

#: which located boundary each change of the lowest-energy rod morphology is
ROD_CHANGES = {
    ("free", "elongated"): ("ell_free",),
    ("elongated", "symmetric_protrusions"): ("ell_protrusion",),
    ("elongated", "asymmetric_protrusion"): ("ell_protrusion", "ell_energy_crossing"),
    ("symmetric_protrusions", "asymmetric_protrusion"): ("ell_energy_crossing",),
}
ROD_V = [0.7]
ROD_ELL = {"start": 2.75, "stop": 5.75, "step": 0.25}


def test_rod_grid_changes_lie_within_one_step_of_the_located_curves():
    """Every change of the lowest-energy morphology along ell lies within one grid step of
    the located boundary it is."""
    files = []
    grid = sweep.sweep("rod", ROD_V, ROD_ELL, n=N, tol=TOL, max_wall=300.0, branch_files=files)
    located = boundary_curves.assemble([boundary_curves.from_branches("rod", f) for f in files])
    assert (located["status"].values == 0).all(), located["message"].values
    names = str(grid["morphology"].attrs["flag_meanings"]).split()
    ell = grid["ell"].values
    step = ROD_ELL["step"]
    seen = 0
    for v in ROD_V:
        codes = grid["morphology_min"].sel(v=v).values
        for i in range(ell.size - 1):
            a, b = int(codes[i]), int(codes[i + 1])
            if a < 0 or b < 0 or a == b:
                continue
            keys = ROD_CHANGES.get((names[a], names[b]))
            assert keys, (v, names[a], names[b])
            xs = [float(located["location"].sel(v=v, boundary=k)) for k in keys]
            xs = [x for x in xs if math.isfinite(x)]
            assert xs, (v, keys)
            assert min(_distance(x, ell[i], ell[i + 1]) for x in xs) <= step + 1e-9, (v, i, xs)
            seen += 1
    assert seen >= 2  # at least the f = 0 and the protrusion boundaries


# --------------------------------------------------------------------------- rod, stand-in


def fake_rod_points(v):
    """Special points with the keys of vesicle.filaments.special_points.rod_points."""
    return {
        "ell_free": 2.0 + 4.0 * (1.0 - v),
        "ell_protrusion": 4.6 + (v - 0.7),
        "ell_branch_point": 4.8 + (v - 0.7),
        "ell_energy_crossing": None if v > 0.85 else 5.0,
        "ell_metastable_end": math.nan,
    }


def fake_compute(v, targets=(), n=24, **kw):
    """A stand-in branch computation: fails at v = 0.75, else a file of no state."""
    if math.isclose(v, 0.75):
        raise ArithmeticError("stand-in failure at v = 0.75")
    return xr.Dataset(attrs={"family": "rod", "v": v, "N": n, "wall_time_total": 0.1})


@pytest.fixture
def fake_rod(monkeypatch):
    monkeypatch.setattr(rod_branches, "compute", fake_compute)
    monkeypatch.setattr(
        sweep, "special_points_of", lambda family, ds: fake_rod_points(float(ds.attrs["v"]))
    )


def test_rod_failing_v_is_recorded_and_the_others_go_on(fake_rod):
    ds = boundary_curves.boundary_curves("rod", [0.9, 0.7, 0.75], 24, tol=1e-6, max_wall=5.0)
    assert list(ds["v"].values) == [0.7, 0.75, 0.9]  # sorted
    status = ds["status"].values
    assert list(status) == [0, 1, 0]
    assert ds["status"].attrs["flag_meanings"] == "located failed"
    assert "stand-in failure" in str(ds["message"].sel(v=0.75).values)
    assert np.isnan(ds["location"].sel(v=0.75)).all()
    loc = ds["location"].sel(v=0.7)
    assert float(loc.sel(boundary="ell_free")) == pytest.approx(3.2)
    assert float(loc.sel(boundary="ell_protrusion")) == pytest.approx(4.6)
    assert np.isnan(float(ds["location"].sel(v=0.9, boundary="ell_energy_crossing")))
    assert np.isnan(float(loc.sel(boundary="ell_metastable_end")))  # NaN stays NaN
    assert "ell" in ds["location"].attrs["long_name"]


def test_a_missing_key_of_the_special_points_is_named(fake_rod, monkeypatch):
    monkeypatch.setattr(sweep, "special_points_of", lambda family, ds: {"ell_free": 3.0})
    ds = boundary_curves.boundaries_at("rod", 0.7, 24)
    assert int(ds["status"].values[0]) == 0
    assert "ell_protrusion" in str(ds["message"].values[0])


def test_assembled_pieces_keep_their_whole_strings(fake_rod, monkeypatch, tmp_path):
    """Pieces read back from netCDF carry their string widths; the assembled file keeps
    every piece's details whole (a shorter first piece once cut the others' JSON)."""

    def answer(family, ds):
        v = float(ds.attrs["v"])
        return {**fake_rod_points(v), "note": "x" * int(100 * v)}  # longer at larger v

    monkeypatch.setattr(sweep, "special_points_of", answer)
    pieces = []
    for v in (0.6, 0.9):
        path = tmp_path / f"v{v}.nc"
        write_netcdf(boundary_curves.boundaries_at("rod", v, 24), path)
        with xr.open_dataset(path) as piece:
            pieces.append(piece.load())
    out = tmp_path / "all.nc"
    write_netcdf(boundary_curves.assemble(pieces, "rod"), out)
    with xr.open_dataset(out) as ds:
        for v in (0.6, 0.9):
            details = json.loads(str(ds["details"].sel(v=v).values))
            assert details["note"] == "x" * int(100 * v)


def test_assemble_refuses_repeated_v_and_mixed_families(fake_rod):
    a = boundary_curves.boundaries_at("rod", 0.7, 24)
    with pytest.raises(ValueError, match="repeated v"):
        boundary_curves.assemble([a, a])
    b = a.copy()
    b.attrs["family"] = "ring"
    with pytest.raises(ValueError, match="ring piece"):
        boundary_curves.assemble([a, b], "rod")


def test_phase_figures_draw_the_located_curves(fake_rod, tmp_path):
    figures = _script("phase_figures")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    bds = boundary_curves.boundary_curves("rod", [0.6, 0.65, 0.7, 0.75, 0.8], 24)
    handles = figures.located_curves(ax, bds)
    labels = [h.get_label() for h in handles]
    assert "f = 0 (free prolate length)" in labels
    assert not any("metastable" in label for label in labels)  # NaN everywhere: not drawn
    # the curve of ell_free passes through its located points, and skips the failed v
    curve = max(ax.lines, key=lambda line: len(line.get_xdata()))
    assert len(curve.get_xdata()) > 5
    free = bds["location"].sel(boundary="ell_free")
    ok = bds["status"].values == 0
    x, y = np.asarray(curve.get_xdata()), np.asarray(curve.get_ydata())
    assert y.max() <= 0.7 + 1e-12  # the run before the failed v = 0.75
    for v in bds["v"].values[ok & (bds["v"].values <= 0.7)]:
        assert float(np.interp(v, y, x)) == pytest.approx(float(free.sel(v=v)), abs=1e-9)
    plt.close(fig)


# --------------------------------------------------------------------------- config


def _config(**boundaries_section):
    cfg = yaml.safe_load((ROOT / ".test" / "config" / "config.yaml").read_text())
    cfg["boundaries"] = boundaries_section
    return cfg


def test_config_files_pass():
    for name in ("config/config.yaml", "config/paper.yaml", ".test/config/config.yaml"):
        cfg = yaml.safe_load((ROOT / name).read_text())
        assert "rod" in cfg["boundaries"] and "ring" in cfg["boundaries"], name
        validate_config(cfg)


@pytest.mark.parametrize(
    ("section", "path", "words"),
    [
        ({"ring": {"v": [0.7, 1.2]}}, "boundaries.ring.v[1]", "(0, 1]"),
        ({"rod": {"v": [0.7, 0.7]}}, "boundaries.rod.v[1]", "duplicate"),
        ({"ring": {"v": []}}, "boundaries.ring.v", "empty"),
        ({"ring": {"N": 33}}, "boundaries.ring.N", "odd"),
        ({"rod": {"N": 8}}, "boundaries.rod.N", "too small"),
        ({"rod": {"max_wall": -1.0}}, "boundaries.rod.max_wall", "> 0"),
        ({"ring": {"tol": "small"}}, "boundaries.ring.tol", "number"),
        ({"ring": [0.7]}, "boundaries.ring", "mapping"),
    ],
)
def test_config_errors_name_the_key_path(section, path, words):
    with pytest.raises(ConfigError) as info:
        validate_config(_config(**section))
    assert info.value.path == path
    assert words in info.value.reason


def test_schema_refuses_an_unknown_boundaries_key():
    jsonschema = pytest.importorskip("jsonschema")
    schema = yaml.safe_load((ROOT / "workflow" / "schemas" / "config.schema.yaml").read_text())
    good = _config(ring={"v": [0.7], "N": 32, "tol": 1e-7, "max_wall": 10.0}, rod={"v": None})
    jsonschema.validate(good, schema)
    with pytest.raises(jsonschema.ValidationError, match="vv"):
        jsonschema.validate(_config(ring={"vv": [0.7]}), schema)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(_config(ring={"v": [1.5]}), schema)


# --------------------------------------------------------------------------- workflow

SNAKEMAKE = [sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile")]


def _snakemake(workdir, *args, timeout=600):
    return subprocess.run(
        [*SNAKEMAKE, "--directory", str(workdir), *args],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def test_the_figures_depend_on_the_boundaries(tmp_path, job_counts):
    config = tmp_path / "test.yaml"
    shutil.copy(ROOT / ".test" / "config" / "config.yaml", config)
    proc = _snakemake(
        tmp_path,
        "-n",
        "results/figures/fig3c_ring_phase.png",
        "results/figures/fig2b_rod_phase.png",
        "--configfile",
        str(config),
    )
    assert proc.returncode == 0, proc.stderr
    jobs = job_counts(proc.stdout)
    assert jobs["branches"] == 4, jobs  # two v per family
    assert jobs["phase_data"] == 2, jobs


def test_new_boundary_v_reruns_only_its_own_job(tmp_path, job_counts):
    """Real ring branch jobs at two boundary volumes, then a third v: one new branch job,
    the other branch files untouched."""
    cfg = yaml.safe_load((ROOT / ".test" / "config" / "config.yaml").read_text())
    cfg["boundaries"]["ring"] = {"v": [0.7, 0.85], "N": 32, "tol": 1e-7, "max_wall": 900.0}
    config = tmp_path / "one.yaml"
    config.write_text(yaml.safe_dump(cfg))
    target = "results/ring_boundaries.nc"
    proc = _snakemake(tmp_path, "-j", "2", target, "--configfile", str(config))
    assert proc.returncode == 0, proc.stderr[-3000:]
    pieces = tmp_path / "results" / "branches" / "ring" / "N32"
    before = {p.name: p.stat().st_mtime_ns for p in pieces.glob("*.nc")}
    assert sorted(before) == ["v~0.7.nc", "v~0.85.nc"]
    ds = xr.load_dataset(tmp_path / target)
    assert list(ds["v"].values) == [0.7, 0.85]
    assert (ds["status"].values == 0).all(), ds["message"].values

    same = _snakemake(tmp_path, "-n", target, "--configfile", str(config))
    assert "Nothing to be done" in same.stdout + same.stderr

    cfg["boundaries"]["ring"]["v"] = [0.7, 0.775, 0.85]
    config.write_text(yaml.safe_dump(cfg))
    dry = _snakemake(tmp_path, "-n", target, "--configfile", str(config))
    jobs = job_counts(dry.stdout)
    assert jobs.get("branches") == 1, dry.stdout
    proc = _snakemake(tmp_path, "-j", "2", target, "--configfile", str(config))
    assert proc.returncode == 0, proc.stderr[-3000:]
    for name, mtime in before.items():
        assert (pieces / name).stat().st_mtime_ns == mtime, name
    ds = xr.load_dataset(tmp_path / target)
    assert list(ds["v"].values) == [0.7, 0.775, 0.85]


# --------------------------------------------------------------------------- Figs. 2a, 3a


def test_unstable_parts_are_dashed_and_stable_ones_solid():
    import matplotlib.pyplot as plt

    figures = _script("rod_figures")
    fig, ax = plt.subplots()
    x = np.linspace(0.0, 1.0, 6)
    dashed = figures.stability_segments(ax, x, x**2, np.array([1, 1, 1, 0, 0, 1]), "k")
    styles = [line.get_linestyle() for line in ax.lines]
    assert dashed == 3 and styles == ["-", "-", "--", "--", "--"]
    ax.clear()
    assert figures.stability_segments(ax, x, x**2, None, "k") == 0  # no information
    assert [line.get_linestyle() for line in ax.lines] == ["-"]
    plt.close(fig)


def test_fig2a_is_dashed_only_where_the_dataset_has_stability(tmp_path):
    figures = _script("rod_figures")
    ell = np.array([4.0, 4.5, 5.0, 5.5])
    ds = xr.Dataset(
        {
            "energy_difference": ("ell", np.array([0.01, 0.0, -0.01, -0.02])),
            "one_tube_branch": ("ell", np.array([0, 1, 1, 1])),
            "status": (("init", "ell"), np.zeros((2, 4), np.int8)),
            "rho": (("init", "ell", "s"), np.ones((2, 4, 3))),
            "z": (("init", "ell", "s"), np.ones((2, 4, 3))),
        },
        coords={"ell": ell, "init": ["symmetric", "asymmetric"]},
        attrs={"figure": "2a", "v": 0.7, "ell_branch_point": 4.7},
    )
    assert figures._unstable_either(ds) is None
    ds["stable_symmetric_state"] = ("ell", np.array([1, 1, 0, 0]))
    ds["stable_asymmetric_state"] = ("ell", np.array([-1, 1, 1, 1]))
    np.testing.assert_array_equal(figures._unstable_either(ds), [-1, 1, 0, 0])
    figures.plot_fig2a(ds, [], str(tmp_path / "a.png"), str(tmp_path / "a.pdf"), 50)
    assert (tmp_path / "a.png").stat().st_size > 0


def test_the_oblate_end_is_drawn_as_its_fold_and_its_pole_contact():
    import matplotlib.pyplot as plt

    figures = _script("phase_figures")
    names = [name for name, _ in boundary_curves.BOUNDARIES["ring"]]
    vs = [0.6, 0.65, 0.7, 0.75]
    rows = []
    for fold in [math.nan, math.nan, 0.57, 0.62]:
        end = 1.15 if math.isnan(fold) else fold
        values = {"r_c": 0.96, "oblate_end": end, "oblate_fold": fold}
        rows.append([values.get(name, math.nan) for name in names])
    bds = boundary_curves._dataset("ring", vs, rows, [0] * 4, [""] * 4, ["{}"] * 4, [0.0] * 4)
    fig, ax = plt.subplots()
    labels = [h.get_label() for h in figures.located_curves(ax, bds)]
    assert labels == [
        r"prolate = oblate energy $r_c$",
        "oblate fold (ends)",
        "oblate ends at pole contact",
    ]
    # no curve joins a fold to a pole contact
    for line in ax.lines:
        x = np.asarray(line.get_xdata())
        assert not ((x < 0.7).any() and (x > 1.0).any())
    plt.close(fig)
