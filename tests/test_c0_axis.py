"""Spontaneous curvature c0 as the third axis of the phase diagrams: the config's c0 lists
(validated, default [0]), the datasets' c0 dimension, a failing c0 recorded as a status,
the boundaries traced in c0 against the branch files of each c0, and the workflow: a c0
added to a run plans its own jobs only."""

import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml

from conftest import load_workflow_script as _script
from vesicle import viewer
from vesicle.errors import ParameterError
from vesicle.filaments import special_points
from vesicle.filaments.rod import branches as rod_branches
from vesicle.model.datasets import status_code
from vesicle.model.dynamics import Problem
from vesicle.pipeline import located_boundaries as boundary_curves
from vesicle.pipeline import sweep
from vesicle.pipeline import traced_boundaries as tb
from vesicle.pipeline.config import C0_MAX, ConfigError, validate_config

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"

TEST_CONFIG = ROOT / ".test" / "config" / "config.yaml"
SCHEMA = ROOT / "workflow" / "schemas" / "config.schema.yaml"
SNAKEMAKE = [sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile")]


# --------------------------------------------------------------------------- config


@pytest.mark.parametrize(
    ("config", "path", "words"),
    [
        ({"rod": {"c0": [0.0, 60.0]}}, "rod.c0[1]", "[-50, 50]"),
        ({"ring": {"c0": [-50.5]}}, "ring.c0[0]", "[-50, 50]"),
        ({"rod": {"c0": []}}, "rod.c0", "empty"),
        ({"ring": {"c0": [1.0, 1]}}, "ring.c0[1]", "duplicate"),
        ({"rod": {"c0": [0.0, "one"]}}, "rod.c0[1]", "number"),
        ({"rod": {"c0": [0.0]}, "c0_curves": {"rod": {"enabled": True}}}, "c0_curves.rod", "two"),
        (
            {"ring": {"c0": [0.0, 1.0]}, "c0_curves": {"ring": {"enabled": True, "c0_start": 2}}},
            "c0_curves.ring.c0_start",
            "[0, 1]",
        ),
    ],
)
def test_bad_c0_is_refused_naming_the_key_and_the_range(config, path, words):
    with pytest.raises(ConfigError) as err:
        validate_config(config)
    assert isinstance(err.value, ParameterError)  # the package's error for bad input
    assert err.value.name.startswith(path), err.value
    assert words in str(err.value), err.value


def test_good_c0_lists_pass_and_the_limit_is_the_problems():
    validate_config({"rod": {"c0": [-1, -0.5, 0, 0.5, 1, 1.5, 2]}, "ring": {"c0": [0.0]}})
    Problem(mode="area_volume", v=0.7, c0=C0_MAX)
    with pytest.raises(ParameterError, match="c0"):
        Problem(mode="area_volume", v=0.7, c0=C0_MAX * 1.001)


def test_the_schema_gives_c0_0_and_refuses_a_c0_out_of_range():
    from snakemake.exceptions import WorkflowError
    from snakemake.utils import validate

    cfg: dict = {}
    validate(cfg, str(SCHEMA))
    assert cfg["rod"]["c0"] == [0.0] and cfg["ring"]["c0"] == [0.0]
    assert cfg["c0_curves"]["rod"]["enabled"] is False
    with pytest.raises(WorkflowError, match="60"):
        validate({"rod": {"c0": [60.0]}}, str(SCHEMA))


def test_the_shipped_c0_config_sweeps_seven_c0_on_the_paper_grids():
    paper = yaml.safe_load((ROOT / "config" / "paper.yaml").read_text())
    c0 = yaml.safe_load((ROOT / "config" / "c0.yaml").read_text())
    validate_config(c0)
    for family in ("rod", "ring"):
        assert c0[family]["c0"] == [-1.0, -0.5, 0.0, 0.5, 1.0, 1.5, 2.0]
        assert c0[family]["v"] == paper[family]["v"]
        grid = "ell" if family == "rod" else "r"
        assert c0[family][grid] == paper[family][grid]
        assert c0["c0_curves"][family]["enabled"] is True


# --------------------------------------------------------------------------- datasets


def short_rod(v, targets=(), **kw):
    """The rod's branch computation cut short for the tests: the symmetric branch alone,
    up to ℓ = 4.6."""
    kw.update(one_tube=False, seeded=False, ell_max=4.6)
    return rod_branches.compute(v, targets=targets, **kw)


def failing_at_c0_one(v, targets=(), c0=0.0, **kw):
    """:func:`short_rod`, failing at c0 = 1."""
    if math.isclose(c0, 1.0):
        raise RuntimeError("stand-in failure at c0 = 1")
    return short_rod(v, targets=targets, c0=c0, **kw)


@pytest.fixture(scope="module")
def rod_two_c0():
    """A tiny rod sweep at c0 = 0 and 0.5 (N = 24, two lengths, :func:`short_rod`)."""
    return sweep.sweep(
        "rod",
        [0.7],
        [3.5, 4.5],
        n=24,
        tol=1e-7,
        c0=[0.0, 0.5],
        compute=short_rod,
        progress=False,
    )


def test_a_failing_c0_is_a_status_and_the_others_go_on():
    ds = sweep.sweep(
        "rod",
        [0.7],
        [3.5, 4.5],
        n=24,
        tol=1e-7,
        c0=[0.0, 1.0],
        compute=failing_at_c0_one,
        progress=False,
    )
    assert ds["status"].dims[:2] == ("c0", "v")
    assert (ds["status"].sel(c0=1.0) == status_code("failed")).all()
    assert "stand-in failure" in str(ds["branch_message"].sel(c0=1.0).values.ravel()[0])
    assert (ds["status"].sel(c0=0.0) == status_code("converged")).any()
    assert np.isnan(ds["ell_free"].sel(c0=1.0)).all()
    assert np.isfinite(ds["ell_free"].sel(c0=0.0)).all()


def test_the_phase_dataset_has_a_leading_c0_and_each_c0_is_its_own_sweep(rod_two_c0):
    ds = rod_two_c0
    assert list(ds["c0"].values) == [0.0, 0.5]
    assert ds["rho"].dims == ("c0", "v", "ell", "init", "s")
    assert ds["ell_branch_point"].dims == ("c0", "v")
    assert ds["ell_capped_cylinder"].dims == ("v",)  # v alone decides it
    assert ds["c0"].attrs["units"] and "spontaneous" in ds["c0"].attrs["long_name"]
    one = sweep.sweep(
        "rod", [0.7], [3.5, 4.5], n=24, tol=1e-7, c0=0.5, compute=short_rod, progress=False
    )
    assert "c0" not in one.dims
    # the c0 = 0.5 slice is the sweep at c0 = 0.5 alone (same branch computation)
    xr.testing.assert_allclose(
        sweep.at_c0(ds, 0.5)["energy"], one["energy"], rtol=1e-10, atol=1e-12
    )
    # and c0 acts: the energies differ
    e0, e1 = (sweep.at_c0(ds, c)["energy"].values for c in (0.0, 0.5))
    ok = np.isfinite(e0) & np.isfinite(e1)
    assert ok.any() and np.all(np.abs(e0[ok] - e1[ok]) > 1e-3)


def test_at_c0_refuses_a_c0_the_file_does_not_hold(rod_two_c0):
    with pytest.raises(ParameterError, match="c0"):
        sweep.at_c0(rod_two_c0, 0.25)
    with pytest.raises(ParameterError, match="must be given"):
        sweep.at_c0(rod_two_c0)
    one = sweep.at_c0(rod_two_c0, 0.0)
    assert sweep.at_c0(one) is one  # a dataset without the dimension is its own c0
    with pytest.raises(ParameterError, match="c0"):
        sweep.at_c0(one, 1.0)


def test_the_viewer_reads_and_draws_a_dataset_of_several_c0(rod_two_c0, tmp_path):
    ds = rod_two_c0
    text = viewer.describe(ds, "rod_phase.nc")
    assert "c0: 0 to 0.5" in text and "rod phase dataset" in text
    with pytest.raises(ParameterError, match="c0"):
        viewer.select_shape(ds, v=0.7, ell=3.5)  # two c0: which one
    shape = viewer.select_shape(ds, v=0.7, ell=3.5, c0=0.5, init="symmetric")
    assert shape.point["c0"] == 0.5
    assert shape.energy == pytest.approx(
        float(ds["energy"].sel(c0=0.5, v=0.7, ell=3.5, init="symmetric"))
    )
    viewer.plot_shape(shape, tmp_path / "s.png", dpi=40)
    # one c0 of value 0 (the default run): selected without --c0, not named in the label
    only = ds.isel(c0=[0])
    shape = viewer.select_shape(only, v=0.7, ell=3.5)
    assert "c0" not in shape.point


def test_vesicle_plot_draws_the_c0_asked_for(rod_two_c0, tmp_path, capsys):
    from vesicle import cli
    from vesicle.model.datasets import write_netcdf

    path = write_netcdf(rod_two_c0, tmp_path / "rod_phase.nc")
    energies = {}
    for c0 in (0.0, 0.5):
        out = tmp_path / f"c{c0}.png"
        argv = ["plot", str(path), "--v", "0.7", "--ell", "3.5", "--init", "symmetric"]
        assert cli.main([*argv, "--c0", str(c0), "--out", str(out), "--dpi", "40"]) == 0
        assert out.stat().st_size > 0
        energies[c0] = viewer.select_shape(
            rod_two_c0, v=0.7, ell=3.5, init="symmetric", c0=c0
        ).energy
    assert "c0 = 0.5" in capsys.readouterr().out
    assert abs(energies[0.5] - energies[0.0]) > 1e-3  # c0 acts on what is drawn
    argv = ["plot", str(path), "--v", "0.7", "--ell", "3.5", "--c0", "7", "--out", "x.png"]
    assert cli.main(argv) == 2
    assert "--c0" in capsys.readouterr().err


def test_the_boundaries_of_several_c0_have_a_c0_dimension():
    files = [short_rod(0.7, n=24, tol=1e-7, c0=c0) for c0 in (0.0, 0.5)]
    ds = boundary_curves.from_branch_files("rod", files)
    assert ds["location"].dims == ("c0", "v", "boundary")
    for f in files:
        c0 = float(f.attrs["c0"])
        want = special_points.rod_points(f)["ell_free"]
        assert float(ds["location"].sel(c0=c0, v=0.7, boundary="ell_free")) == want
    text = viewer.describe(ds)
    assert "c0: 0 to 0.5" in text and "(c0, v)" in text


def test_figures_draw_one_panel_per_c0(rod_two_c0):
    import matplotlib.pyplot as plt

    figures = _script("phase_figures")
    opts = {"typical_shapes": [], "dpi": 40, "shape_size": 0.1}
    parts = figures.split_c0(rod_two_c0, None, [])
    assert [c for c, *_ in parts] == [0.0, 0.5]
    fig = figures.figure("rod", parts, opts)
    titles = [ax.get_title() for ax in fig.axes if ax.get_visible() and ax.axison]
    assert titles == ["$c_0 = 0$", "$c_0 = 0.5$"]
    plt.close(fig)
    fig = figures.figure("rod", parts[:1], opts)  # one c0: the single diagram, as before
    assert len(fig.axes) == 1 and fig.axes[0].get_title().startswith("Fig. 2b")
    plt.close(fig)


# --------------------------------------------------------------------------- traced in c0


def test_the_derivatives_in_c0_are_exact():
    """∂F/∂c0 of a rod system (a central difference over ±0.5: exact, the residual being
    quadratic in c0) against the residuals at c0 ± 1e-6, and the c0 derivative of the
    energy condition of a crossing against Eq. 1's energy at c0 ± 1e-5."""
    from vesicle.filaments.rod import continuation as rod
    from vesicle.model.gauge import POINT_LOAD

    ds = short_rod(0.7, n=24, tol=1e-8, c0=0.5, targets=(4.0,))
    problem = rod.rod_problem(0.7, None, c0=0.5, gauge=POINT_LOAD)
    fs = rod._RodSystem(problem, 24, 1e-8, POINT_LOAD, "symmetric")
    i = int(np.flatnonzero(ds["kind"].values.astype(str) == "target")[0])
    x, ell = tb._x_of(fs, ds, i), float(ds["ell"].values[i])
    fam = tb._VolumeFamily(fs, "c0")
    _, _, d_c0 = fam.jacobian(x, ell, 0.5)
    steps = [fam.residual(x, ell, 0.5 + h) for h in (1e-6, -1e-6)]
    fd = (steps[0] - steps[1]) / 2e-6
    assert np.max(np.abs(d_c0 - fd)) <= 1e-5 * np.max(np.abs(d_c0))
    cond = fam.energy_scalar()
    _, _, de = cond.grad(x, ell, 0.5)
    geo = fam.geometry(x)
    want = (geo.energy(0.5 + 1e-5) - geo.energy(0.5 - 1e-5)) / 2e-5
    assert de == pytest.approx(want, rel=1e-7)
    assert cond.value(x, ell, 0.5) == pytest.approx(geo.energy(0.5))


@pytest.mark.slow
def test_rod_boundaries_traced_in_c0_pass_through_the_branch_files_of_each_c0():
    """Two methods: the curves traced in c0 from c0 = 0 by the two-parameter engine, and
    the special points located on the branch file computed at each c0."""
    n, tol, grid = 24, 1e-8, (0.0, 0.5, 1.0)
    files = {c0: tb.branch_file_at("rod", 0.7, n, tol, 300.0, c0=c0) for c0 in grid}
    ds = tb.traced_in_c0("rod", 0.7, (0.0, 1.0), n, tol, grid=grid, branches=files)
    assert ds.attrs["parameter"] == "c0" and ds.attrs["v"] == 0.7
    checked = 0
    for name in ("ell_free", "ell_protrusion", "ell_branch_point"):
        i = list(ds["boundary"].values).index(name)
        k = int(ds["curve_points"].values[i])
        c0 = ds["c0"].values[i, :k]
        assert c0.min() == pytest.approx(0.0, abs=1e-9) and c0.max() == pytest.approx(1.0)
        for g in grid:
            traced = float(ds["location"].values[i, :k][np.isclose(c0, g, atol=1e-12)][0])
            located = special_points.rod_points(files[g])[name]
            assert traced == pytest.approx(located, abs=1e-6), (name, g)
            checked += 1
        # the boundary moves with c0 (at c0 = 1 by more than the tolerance)
        assert abs(float(ds["location"].values[i, :k][-1] - ds["location"].values[i, 0])) > 1e-3
    assert checked == 9
    assert "c0=" in str(ds["upper_end_reason"].values[0])


def test_a_curve_in_v_refuses_branch_files_of_another_c0():
    f0 = short_rod(0.7, n=24, tol=1e-8, c0=0.0)
    f1 = short_rod(0.75, n=24, tol=1e-8, c0=0.5)
    with pytest.raises(ParameterError, match="one c0"):
        tb.traced_boundaries("rod", (0.7, 0.75), 24, 1e-8, branches={0.7: f0, 0.75: f1})
    with pytest.raises(ParameterError, match=r"c0 = 0\.5"):
        tb.traced_boundaries("rod", (0.7, 0.75), 24, 1e-8, branches={0.7: f0}, c0=0.5)


# --------------------------------------------------------------------------- workflow


def _snakemake(workdir, *args, timeout=300):
    cmd = [*SNAKEMAKE, "--directory", str(workdir), *args]
    return subprocess.run(
        cmd, cwd=workdir, capture_output=True, text=True, timeout=timeout, env=os.environ.copy()
    )


def _jobs(text: str) -> list[tuple[str, str]]:
    jobs = []
    for block in re.split(r"\n(?=(?:local)?rule \w+:)", text):
        head = re.match(r"(?:local)?rule (\w+):", block)
        out = re.search(r"^\s+output: (.*)$", block, re.M)
        if head:
            jobs.append((head.group(1), out.group(1) if out else ""))
    return jobs


def _config(path: Path, **families) -> Path:
    config = yaml.safe_load(TEST_CONFIG.read_text())
    for family, c0 in families.items():
        config[family]["c0"] = c0
    path.write_text(yaml.safe_dump(config, sort_keys=False))
    return path


def _branch_files(config: dict, family: str, c0s) -> list[str]:
    n = config[family].get("N") or config["N"]
    tag = {0.0: ""}
    return [
        f"results/branches/{family}/N{n}/v~{float(v):.10g}{tag.get(c0, f'_c0~{c0:g}')}.nc"
        for c0 in c0s
        for v in config[family]["v"]
    ]


def test_c0_zero_keeps_the_jobs_and_a_new_c0_adds_only_its_own(tmp_path):
    """The c0 = 0 branch jobs keep their names and params whatever c0 the config adds:
    after the jobs of the test config are marked done (touched: Snakemake records their
    params), the config with rod.c0 = [0, 0.5] plans the rod's c0 = 0.5 branch files and
    nothing else among the branch files."""
    config = yaml.safe_load(TEST_CONFIG.read_text())
    base = _config(tmp_path / "base.yaml")
    targets = [*_branch_files(config, "rod", [0.0]), *_branch_files(config, "ring", [0.0])]
    for path in targets:
        (tmp_path / path).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / path).write_text("")
    done = _snakemake(tmp_path, "-j", "1", "--touch", "--force", *targets, "--configfile", base)
    assert done.returncode == 0, done.stdout + done.stderr
    more = _config(tmp_path / "more.yaml", rod=[0.0, 0.5])
    new = _branch_files(config, "rod", [0.5])
    dry = _snakemake(tmp_path, "-n", *targets, *new, "--configfile", more)
    assert dry.returncode == 0, dry.stdout + dry.stderr
    planned = sorted(out for rule, out in _jobs(dry.stdout + dry.stderr) if rule == "branches")
    assert planned == sorted(new), dry.stdout
    assert "Params have changed" not in dry.stdout + dry.stderr


@pytest.mark.slow
def test_adding_a_c0_reruns_only_its_jobs_after_a_real_run(tmp_path):
    """A real run of the test config's rod phase dataset, then a dry run with one more
    c0: its two branch jobs and the phase dataset, nothing else."""
    config = yaml.safe_load(TEST_CONFIG.read_text())
    base = shutil.copy(TEST_CONFIG, tmp_path / "test.yaml")
    target = "results/rod_phase.nc"
    proc = _snakemake(tmp_path, "-j", "2", target, "--configfile", str(base), timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    with xr.open_dataset(tmp_path / target) as ds:
        assert list(ds["c0"].values) == [0.0]
    more = _config(tmp_path / "more.yaml", rod=[0.0, 1.0])
    dry = _snakemake(tmp_path, "-n", target, "--configfile", str(more))
    assert dry.returncode == 0, dry.stdout + dry.stderr
    jobs = _jobs(dry.stdout + dry.stderr)
    assert sorted(out for rule, out in jobs if rule == "branches") == sorted(
        _branch_files(config, "rod", [1.0])
    )
    assert {rule for rule, _ in jobs} == {"branches", "phase_data"}


def test_the_c0_config_runs_what_it_states(tmp_path):
    """config/c0.yaml's header states what its jobs get (as tests/test_config.py checks the
    other shipped configs): the paper's settings, the c0 of each sweep and the curves in
    c0."""
    from test_config import assert_runs, run_settings, stated_runs

    shutil.copytree(ROOT / "config", tmp_path / "config")
    path = tmp_path / "config" / "c0.yaml"
    got = run_settings(tmp_path, path)
    assert_runs(got["runs"], stated_runs(path.read_text()), "config/c0.yaml")
