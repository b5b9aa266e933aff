"""The sweep layer (vesicle.sweep) and the Snakemake workflow.

The sweep layer is tested with stand-in branch solvers (the physics is tested elsewhere):
failures are recorded and the sweep goes on, infeasible ring radii are not computed, the
pieces assemble into a self-describing file, the phase boundaries are read correctly.

The workflow: ``snakemake --lint``, a dry run, a real run of the test config
(.test/config/config.yaml) in a temporary directory (the repository's results/ is never
touched), the report of that run (and that the ``workflow`` extra installs what the report
needs), the schema refusing a typo or a wrong type before any job runs, and a new v that
reruns only its own job.
"""

import importlib.util
import json
import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import netCDF4
import numpy as np
import pytest
import xarray as xr
import yaml

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
if importlib.util.find_spec("vesicle") is None:
    sys.path.insert(0, str(SRC))

from vesicle import limits, sweep  # noqa: E402
from vesicle.io import STATUS_FLAGS, status_attrs, status_code, write_netcdf  # noqa: E402

TEST_CONFIG = ROOT / ".test" / "config" / "config.yaml"
#: the configs the repository ships: the default run, the paper's, the test config
SHIPPED_CONFIGS = ("config/config.yaml", "config/paper.yaml", ".test/config/config.yaml")
SCHEMA = ROOT / "workflow" / "schemas" / "config.schema.yaml"
SNAKEMAKE = [sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile")]
MORPHOLOGY = "free elongated symmetric_protrusions asymmetric_protrusion"


# --------------------------------------------------------------------------- stand-ins


def fake_rod_branch(v, ells, init="symmetric", n=120, tol=1e-8, pressure=None, **kw):
    """Free below ell0 = 2 + 4 (1 - v), pushed (f = ell - ell0) above; fails at v = 0.5."""
    if math.isclose(v, 0.5):
        raise RuntimeError("stand-in failure")
    ells = np.asarray(ells, float)
    ell0 = 2.0 + 4.0 * (1.0 - v)
    force = np.where(ells > ell0, ells - ell0, 0.0)
    morph = np.where(ells > ell0, 1, 0).astype(np.int8)
    s = np.linspace(0.0, 1.0, n + 1)
    shape = np.sin(np.pi * s)[None, :] * np.ones((ells.size, 1))
    status = np.full(ells.size, status_code("converged"), np.int8)
    status[-1] = status_code("not_converged")
    return xr.Dataset(
        {
            "energy": ("ell", 1.0 + force**2 + (0.01 if init == "asymmetric" else 0.0)),
            "force": ("ell", force),
            "pole_distance": ("ell", np.maximum(ells, ell0)),
            "morphology": (
                "ell",
                morph,
                {"flag_values": np.arange(4, dtype=np.int8), "flag_meanings": MORPHOLOGY},
            ),
            "status": ("ell", status, status_attrs()),
            "wall_time": ("ell", np.full(ells.size, 0.01)),
            "rho": (("ell", "s"), shape),
            "z": (("ell", "s"), shape),
        },
        coords={"ell": ells, "s": s},
    )


CALLED_RS = []


def fake_ring_branch(v, rs, init="prolate", n=120, tol=1e-8, **kw):
    """Prolate energy rises with r, oblate falls: they cross at r = 0.9."""
    rs = np.asarray(rs, float)
    CALLED_RS.append((v, rs.copy()))
    prolate = init == "prolate"
    return xr.Dataset(
        {
            "energy": ("r", 1.0 + (rs - 0.9) if prolate else 1.0 - (rs - 0.9)),
            "force": ("r", rs - 0.4 if prolate else rs - 1.2),
            "branch": ("r", np.full(rs.size, 0 if prolate else 1, np.int8)),
            "stable": ("r", np.ones(rs.size, np.int8)),
            "status": ("r", np.zeros(rs.size, np.int8), status_attrs()),
            "wall_time": ("r", np.full(rs.size, 0.01)),
        },
        coords={"r": rs},
    )


# --------------------------------------------------------------------------- sweep layer


def test_grid_from_spec():
    np.testing.assert_allclose(
        sweep.grid_from_spec({"start": 2.0, "stop": 3.0, "step": 0.1}), np.arange(20, 31) / 10
    )
    assert sweep.grid_from_spec({"start": 0.1, "stop": 0.3, "step": 0.1}).tolist() == [
        0.1,
        0.2,
        0.3,
    ]
    assert sweep.grid_from_spec([1, 2.5]).tolist() == [1.0, 2.5]
    with pytest.raises(ValueError):
        sweep.grid_from_spec([2.0, 1.0])


def test_failure_is_recorded_and_the_sweep_continues(tmp_path):
    ds = sweep.sweep(
        "rod",
        [0.5, 0.75, 0.9],
        {"start": 2.0, "stop": 4.0, "step": 0.5},
        n=8,
        solver=fake_rod_branch,
        progress=False,
    )
    assert dict(ds.sizes) == {"v": 3, "ell": 5, "init": 2, "s": 9}
    failed = ds["status"].sel(v=0.5)
    assert (failed == status_code("failed")).all()
    assert "stand-in failure" in str(ds["branch_message"].sel(v=0.5, init="symmetric").values)
    assert np.isnan(ds["rho"].sel(v=0.5)).all()
    assert (ds["status"].sel(v=0.75, ell=2.0) == status_code("converged")).all()
    summary = sweep.summarize(ds)
    assert summary["points"] == 30
    assert summary["status"]["failed"] == 10
    assert summary["status"]["not_converged"] == 4
    assert summary["median_wall_per_point"] == pytest.approx(0.01)
    # f = 0 boundary: the first grid ell with f > 0; the free length from the pole distance
    assert ds["ell_free"].sel(v=0.75).item() == 3.5
    assert ds["free_pole_distance"].sel(v=0.75).item() == pytest.approx(3.0)
    assert np.isnan(ds["ell_free"].sel(v=0.5).item())
    assert ds["ell_capped_cylinder"].sel(v=0.75).item() == pytest.approx(
        limits.capped_cylinder_ell(0.75)
    )
    # round trip: every variable explains itself
    path = write_netcdf(ds, tmp_path / "rod.nc")
    back = xr.open_dataset(path)
    for name, variable in back.variables.items():
        assert "units" in variable.attrs and "long_name" in variable.attrs, name
    assert back["init"].values.tolist() == ["symmetric", "asymmetric"]
    back.close()


def test_ring_radii_outside_the_geometric_limits_are_not_computed():
    CALLED_RS.clear()
    grid = {"start": 0.1, "stop": 1.4, "step": 0.1}
    ds = sweep.sweep("ring", [0.65], grid, n=8, solver=fake_ring_branch, progress=False)
    r_min, r_max = limits.ring_limits(0.65)
    for _, rs in CALLED_RS:
        assert rs.min() >= r_min and rs.max() <= r_max
    outside = (ds["r"] < r_min) | (ds["r"] > r_max)
    assert (ds["status"].where(outside, -1).isin([-1, status_code("infeasible")])).all()
    assert ds["r_cross"].item() == pytest.approx(0.9)
    assert ds["r_free_prolate"].item() == pytest.approx(0.4)
    assert ds["branch_min"].sel(r=0.8).item() == 0  # prolate lower below r_c
    assert ds["branch_min"].sel(r=1.0).item() == 1
    assert ds["r_max_geom"].item() == pytest.approx(r_max)


def test_distributed_scheduler_gives_the_same_result():
    distributed = pytest.importorskip("distributed")
    grid = [2.0, 3.0, 4.0]
    local = sweep.sweep("rod", [0.75], grid, n=8, solver=fake_rod_branch, progress=False)
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=":0"
    ) as cluster:
        remote = sweep.sweep(
            "rod",
            [0.5, 0.75],
            grid,
            n=8,
            solver=fake_rod_branch,
            scheduler_address=cluster.scheduler_address,
        )
    xr.testing.assert_equal(remote["energy"].sel(v=[0.75]), local["energy"])
    assert (remote["status"].sel(v=0.5) == status_code("failed")).all()


# --------------------------------------------------------------------------- workflow


def _snakemake(workdir, *args, timeout=300):
    """Run snakemake on the repository's Snakefile with ``workdir`` as working directory."""
    cmd = [*SNAKEMAKE, "--directory", str(workdir), *args]
    return subprocess.run(
        cmd, cwd=workdir, capture_output=True, text=True, timeout=timeout, env=os.environ.copy()
    )


def _write_config(path, **changes):
    config = yaml.safe_load(TEST_CONFIG.read_text())
    for key, value in changes.items():
        section, _, sub = key.partition("__")
        if sub:
            config[section][sub] = value
        else:
            config[section] = value
    path.write_text(yaml.safe_dump(config, sort_keys=False))
    return path


def _solvers_available() -> bool:
    env = os.environ.copy()
    env["PYTHONPATH"] = os.pathsep.join(p for p in (env.get("PYTHONPATH", ""), str(SRC)) if p)
    probe = subprocess.run(
        [sys.executable, "-c", "import vesicle.rod, vesicle.ring"], env=env, capture_output=True
    )
    return probe.returncode == 0


def _jobs(dry_run_output: str) -> list[tuple[str, str]]:
    """(rule, output) of every job a dry run lists."""
    jobs = []
    for block in re.split(r"\n(?=(?:local)?rule \w+:)", dry_run_output):
        head = re.match(r"(?:local)?rule (\w+):", block)
        out = re.search(r"^\s+output: (.*)$", block, re.M)
        if head:
            jobs.append((head.group(1), out.group(1) if out else ""))
    return jobs


def test_lint(tmp_path):
    proc = _snakemake(tmp_path, "--lint", "--configfile", str(ROOT / "config" / "config.yaml"))
    assert proc.returncode == 0, proc.stdout + proc.stderr


@pytest.mark.parametrize("path", [*SHIPPED_CONFIGS])
def test_dry_run(tmp_path, path):
    config = yaml.safe_load((ROOT / path).read_text())
    proc = _snakemake(tmp_path, "-n", "--configfile", str(ROOT / path))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    jobs = _jobs(proc.stdout + proc.stderr)
    branches = sorted(out for rule, out in jobs if rule == "phase_branch")
    expected = sorted(
        f"results/sweep/{family}/v~{float(v)}.nc"
        for family in ("rod", "ring")
        for v in config[family]["v"]
    )
    assert branches == expected
    assert not (tmp_path / "results").exists()


def test_schema_fills_defaults(tmp_path):
    (tmp_path / "empty.yaml").write_text("{}\n")
    proc = _snakemake(tmp_path, "-n", "--configfile", str(tmp_path / "empty.yaml"))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert len([j for j in _jobs(proc.stdout + proc.stderr) if j[0] == "phase_branch"]) == 8


@pytest.mark.parametrize(
    ("changes", "words"),
    [
        ({"Nn": 24}, ["Nn"]),  # a typo at the top level
        ({"rod__vv": [0.7]}, ["vv"]),  # a typo in a section
        ({"N": "sixty"}, ["sixty", "integer"]),  # a wrong type
        ({"rod__v": [0.7, 1.5]}, ["1.5"]),  # out of range
        ({"ring__inits": ["prolat"]}, ["prolat"]),  # not one of the allowed values
        ({"dask__workers": 0}, ["0"]),
    ],
)
def test_schema_rejects_bad_config(tmp_path, changes, words):
    from snakemake.exceptions import WorkflowError
    from snakemake.utils import validate

    config = yaml.safe_load(_write_config(tmp_path / "bad.yaml", **changes).read_text())
    with pytest.raises(WorkflowError) as err:
        validate(config, str(SCHEMA))
    message = str(err.value) + "".join(str(a) for a in err.value.args)
    for word in words:
        assert word in message, message


def test_schema_rejects_a_typo_before_any_job_runs(tmp_path):
    config = _write_config(tmp_path / "bad.yaml", rod__ell={"start": 2, "stop": 3, "stpe": 1})
    proc = _snakemake(tmp_path, "-j", "1", "--configfile", str(config))
    assert proc.returncode != 0
    message = proc.stdout + proc.stderr
    assert "stpe" in message and "validat" in message.lower(), message
    assert not (tmp_path / "results").exists()
    assert not (tmp_path / "logs").exists()


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A real run of the test config, in a temporary directory."""
    if not _solvers_available():
        pytest.skip("vesicle.rod / vesicle.ring are not available")
    workdir = tmp_path_factory.mktemp("workflow")
    config = shutil.copy(TEST_CONFIG, workdir / "test.yaml")
    proc = _snakemake(workdir, "-j", "2", "--configfile", str(config), timeout=600)
    assert proc.returncode == 0, proc.stdout[-5000:] + proc.stderr[-5000:]
    (workdir / "snakemake.out").write_text(proc.stdout + proc.stderr)
    return workdir


def test_real_run_prints_point_count_and_median_per_sweep(run_dir):
    """At the end of the run each sweep reports its point count and median time per point."""
    config = yaml.safe_load(TEST_CONFIG.read_text())
    out = (run_dir / "snakemake.out").read_text()
    for family, grid in (("rod", "ell"), ("ring", "r")):
        cfg = config[family]
        points = len(cfg["v"]) * len(sweep.grid_from_spec(cfg[grid])) * len(cfg["inits"])
        line = re.search(rf"^{family} phase .*$", out, re.M)
        assert line, out[-3000:]
        assert f"{points} points" in line.group(0)
        median = re.search(r"median wall time per point ([0-9.e+-]+) s", line.group(0))
        assert median and float(median.group(1)) > 0
    assert re.search(r"^workflow wall time \d+ s$", out, re.M)


def test_real_run_files_explain_themselves(run_dir):
    config = yaml.safe_load(TEST_CONFIG.read_text())
    for family, grid, inits in (
        ("rod", "ell", ["symmetric", "asymmetric"]),
        ("ring", "r", ["prolate", "oblate"]),
    ):
        path = run_dir / "results" / f"{family}_phase.nc"
        with xr.open_dataset(path) as ds:
            assert ds.sizes["v"] == len(config[family]["v"])
            assert ds.sizes[grid] == len(sweep.grid_from_spec(config[family][grid]))
            assert ds["init"].values.tolist() == inits
            for name in ("energy", "force", "status", "rho", "z"):
                assert name in ds, name
            assert set(np.unique(ds["status"].values)) <= set(range(len(STATUS_FLAGS)))
            assert ds["rho"].dims[-1] == "s"
        with netCDF4.Dataset(path) as nc:  # what ncdump -h shows
            for name, variable in nc.variables.items():
                attrs = variable.ncattrs()
                assert "units" in attrs and "long_name" in attrs, (family, name)
            stored = json.loads(nc.getncattr("config"))
            assert stored["N"] == config["N"]
            assert nc.getncattr("N") == (config[family].get("N") or config["N"])
            for key in ("vesicle_version", "git_commit", "N", "tol", "max_wall_per_point"):
                assert key in nc.ncattrs(), key
    for family in ("rod", "ring"):  # the located boundaries, one entry per v
        path = run_dir / "results" / f"{family}_boundaries.nc"
        with netCDF4.Dataset(path) as nc:
            for name, variable in nc.variables.items():
                attrs = variable.ncattrs()
                assert "units" in attrs and "long_name" in attrs, (family, name)
            assert len(nc.dimensions["v"]) == len(config[family]["v"])
    figures = run_dir / "results" / "figures"
    for name in ("fig2b_rod_phase", "fig3c_ring_phase"):
        for ext in ("png", "pdf"):
            assert (figures / f"{name}.{ext}").stat().st_size > 1000
    assert (run_dir / "logs" / "phase" / "rod_assemble.log").read_text().count("points") >= 1


def test_workflow_extra_installs_what_the_report_needs():
    """`pip install -e '.[workflow]'` (the README's set-up) brings what `snakemake --report`
    needs beyond snakemake itself: the requirements of snakemake's "reports" extra."""
    import tomllib
    from importlib.metadata import requires

    from packaging.requirements import Requirement

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    reports = {
        Requirement(r).name.lower()
        for r in requires("snakemake") or []
        if Requirement(r).marker is not None
        and Requirement(r).marker.evaluate({"extra": "reports"})
        and not Requirement(r).marker.evaluate({"extra": ""})
    }
    for extra in ("workflow", "test"):
        names = {Requirement(r).name.lower() for r in project["optional-dependencies"][extra]}
        assert "pygments" in names and reports <= names, (extra, reports - names)


def test_report(run_dir):
    """The report of the finished test-config run is built (what CI checks)."""
    config = run_dir / "test.yaml"
    report = run_dir / "report.html"
    proc = _snakemake(run_dir, "--configfile", str(config), "--report", report.name)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert report.is_file() and report.stat().st_size > 0
    html = report.read_text()
    assert "Fig. 2b" in html and "Fig. 3c" in html


def test_new_v_reruns_only_its_own_job(run_dir, tmp_path):
    workdir = tmp_path / "copy"
    shutil.copytree(run_dir, workdir, symlinks=True)
    config = yaml.safe_load(TEST_CONFIG.read_text())
    same = _snakemake(workdir, "-n", "--configfile", str(workdir / "test.yaml"))
    assert same.returncode == 0 and "Nothing to be done" in same.stdout + same.stderr
    new_v = 0.8
    assert new_v not in config["rod"]["v"]
    bigger = _write_config(workdir / "bigger.yaml", rod__v=[*config["rod"]["v"], new_v])
    dry = _snakemake(workdir, "-n", "--configfile", str(bigger))
    assert dry.returncode == 0, dry.stdout + dry.stderr
    jobs = _jobs(dry.stdout + dry.stderr)
    assert [out for rule, out in jobs if rule == "phase_branch"] == [
        f"results/sweep/rod/v~{new_v}.nc"
    ]
    phase_jobs = [(rule, out) for rule, out in jobs if rule.startswith("phase_")]
    assert {rule for rule, _ in phase_jobs} == {
        "phase_branch",
        "phase_assemble",
        "phase_figure_rod",
    }, jobs
    assert not any("ring" in out for _, out in phase_jobs), jobs
    # and running it leaves the other volumes' files alone
    old = {p: p.stat().st_mtime_ns for p in (workdir / "results" / "sweep").rglob("*.nc")}
    proc = _snakemake(workdir, "-j", "2", "--configfile", str(bigger), timeout=600)
    assert proc.returncode == 0, proc.stdout[-5000:] + proc.stderr[-5000:]
    assert all(p.stat().st_mtime_ns == t for p, t in old.items())
    with xr.open_dataset(workdir / "results" / "rod_phase.nc") as ds:
        assert new_v in ds["v"].values
