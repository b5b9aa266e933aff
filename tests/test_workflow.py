"""The sweep layer (vesicle.pipeline.sweep) and the Snakemake workflow.

The sweep layer is tested with stand-in branch solvers (the physics is tested elsewhere):
failures are recorded and the sweep goes on, infeasible ring radii are not computed, the
pieces assemble into a self-describing file, the phase boundaries are read correctly.

The workflow: ``snakemake --lint``, a dry run, a real run of the test config
(.test/config/config.yaml) in a temporary directory (the repository's results/ is never
touched), the report of that run (and that the ``workflow`` extra installs what the report
needs), the schema refusing a typo or a wrong type before any job runs, and a new v that
reruns only its own job.
"""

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

from vesicle.filaments.rod import branches as rod_branches
from vesicle.model import limits
from vesicle.model.datasets import STATUS_FLAGS, status_code, write_netcdf
from vesicle.pipeline import sweep

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"

TEST_CONFIG = ROOT / ".test" / "config" / "config.yaml"
#: the configs the repository ships: the default run, the paper's, the test config
SHIPPED_CONFIGS = ("config/config.yaml", "config/paper.yaml", ".test/config/config.yaml")
SCHEMA = ROOT / "workflow" / "schemas" / "config.schema.yaml"
SNAKEMAKE = [sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile")]


# --------------------------------------------------------------------------- stand-ins


def failing_at_half(v, targets=(), **kw):
    """The rod's branch computation, failing at v = 0.5."""
    if math.isclose(v, 0.5):
        raise RuntimeError("stand-in failure")
    return rod_branches.compute(v, targets=targets, **kw)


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
    grid = {"start": 2.5, "stop": 4.5, "step": 1.0}
    ds = sweep.sweep("rod", [0.5, 0.75], grid, n=24, compute=failing_at_half, progress=False)
    assert dict(ds.sizes) == {"v": 2, "ell": 3, "init": 2, "s": 25}
    failed = ds["status"].sel(v=0.5)
    assert (failed == status_code("failed")).all()
    assert "stand-in failure" in str(ds["branch_message"].sel(v=0.5, init="symmetric").values)
    assert (ds["status"].sel(v=0.75) == status_code("converged")).all()
    summary = sweep.summarize(ds)
    assert summary["points"] == 12
    assert summary["status"]["failed"] == 6
    assert summary["median_wall_per_point"] > 0
    # the f = 0 boundary: the located zero of the force, the free prolate's pole distance
    assert ds["ell_free"].sel(v=0.75).item() == pytest.approx(
        ds["free_pole_distance"].sel(v=0.75).item(), abs=1e-6
    )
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
    grid = {"start": 0.1, "stop": 1.4, "step": 0.1}
    ds = sweep.sweep("ring", [0.75], grid, n=24, progress=False, scheduler="synchronous")
    r_min, r_max = limits.ring_limits(0.75)
    outside = (ds["r"] < r_min) | (ds["r"] > r_max)
    assert outside.any()
    assert (ds["status"].where(outside, -1).isin([-1, status_code("infeasible")])).all()
    assert (ds["status"].where(~outside, -1) != status_code("infeasible")).all()
    assert ds["r_max_geom"].item() == pytest.approx(r_max)
    rc = ds["r_cross"].item()
    assert 0.9 < rc < 1.1
    assert ds["branch_min"].sel(r=0.8).item() == 0  # prolate lower below r_c
    assert ds["branch_min"].sel(r=1.2).item() == 1


def test_distributed_scheduler_gives_the_same_result():
    distributed = pytest.importorskip("distributed")
    grid = [3.0, 4.0]
    local = sweep.sweep("rod", [0.75], grid, n=24, compute=failing_at_half, progress=False)
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=":0"
    ) as cluster:
        remote = sweep.sweep(
            "rod",
            [0.5, 0.75],
            grid,
            n=24,
            compute=failing_at_half,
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
        [sys.executable, "-c", "import vesicle.filaments.rod, vesicle.filaments.ring"],
        env=env,
        capture_output=True,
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
    branches = {out for rule, out in jobs if rule == "branches"}
    for family in ("rod", "ring"):  # one branch job per v of each sweep, at its N
        n = config[family].get("N") or config.get("N", 48)
        for v in config[family]["v"]:
            assert f"results/branches/{family}/N{n}/v~{float(v):.10g}.nc" in branches
    # the boundaries traced in v (every shipped config locates them at several v), an
    # input of the family's figure, so that the default target builds them
    blocks = _blocks(proc.stdout + proc.stderr)
    for family, figure in (("rod", "fig2b_rod_phase"), ("ring", "fig3c_ring_phase")):
        curves = f"results/{family}_curves.nc"
        assert ("curves", curves) in jobs
        fig = next(b for out, b in blocks.items() if f"{figure}.png" in out)
        assert curves in re.search(r"^\s+input: (.*)$", fig, re.M).group(1)
    # Fig. 3c's companion of the linearly stable states is part of the default target
    for ext in ("png", "pdf"):
        out = f"results/figures/fig3c_ring_phase_stable.{ext}"
        assert any(rule == "phase_figure_ring_stable" and out in o for rule, o in jobs), out
    assert not (tmp_path / "results").exists()


def _blocks(dry_run_output: str) -> dict[str, str]:
    """{output: the text of its job} of every job a dry run lists."""
    out = {}
    for block in re.split(r"\n(?=(?:local)?rule \w+:)", dry_run_output):
        found = re.search(r"^\s+output: (.*)$", block, re.M)
        if found:
            out[found.group(1)] = block
    return out


CURVES = ("results/rod_curves.nc", "results/ring_curves.nc")


def test_curves_keys_change_what_runs(tmp_path):
    """curves.<family>.max_wall and v_start reach the family's curves job and only it: after
    a run of the two curves files (its jobs touched, not run: Snakemake records their
    params), a new rod budget reruns the rod curves alone (its params changed), a ring
    start at v = 0.8 adds the ring's branch job there and reruns the ring curves from it;
    the boundaries at one v trace no curves, and the figure draws without them."""
    base = tmp_path / "test.yaml"
    shutil.copy(TEST_CONFIG, base)
    proc = _snakemake(tmp_path, "-n", "--configfile", str(base), "--", *CURVES)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    for out in _blocks(proc.stdout + proc.stderr):
        for path in out.split(", "):
            (tmp_path / path).parent.mkdir(parents=True, exist_ok=True)
            (tmp_path / path).touch()
    proc = _snakemake(
        tmp_path, "--touch", "-F", "-j", "1", "--configfile", str(base), "--", *CURVES
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr

    changed = _write_config(
        tmp_path / "changed.yaml",
        curves={"rod": {"max_wall": 50.0}, "ring": {"v_start": 0.8}},
    )
    proc = _snakemake(tmp_path, "-n", "--configfile", str(changed), "--", *CURVES)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    text = proc.stdout + proc.stderr
    n = yaml.safe_load(TEST_CONFIG.read_text())["N"]  # the ring's
    new_start = f"results/branches/ring/N{n}/v~0.8.nc"
    assert sorted(_jobs(text)) == sorted(
        [("branches", new_start), ("curves", CURVES[0]), ("curves", CURVES[1])]
    ), text
    blocks = _blocks(text)
    rod, ring = blocks[CURVES[0]], blocks[CURVES[1]]
    assert "Params have changed" in rod and "'max_wall': 50.0" in rod, rod
    assert "'v_start': 0.7" in rod and "'max_wall': 300" not in rod
    assert "Params have changed" in ring and "'v_start': 0.8" in ring, ring
    assert new_start in re.search(r"^\s+input: (.*)$", ring, re.M).group(1)

    one = _write_config(tmp_path / "one.yaml", boundaries={"rod": {"v": [0.7]}, "ring": {}})
    proc = _snakemake(tmp_path, "-n", "-F", "--configfile", str(one))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    blocks = _blocks(proc.stdout + proc.stderr)
    assert CURVES[0] not in blocks and CURVES[1] in blocks
    figures = {rule: b for b in blocks.values() for rule in re.findall(r"rule (\w+):", b)}
    assert "_curves.nc" not in figures["phase_figure_rod"]
    assert CURVES[1] in figures["phase_figure_ring"]


def test_schema_fills_defaults(tmp_path):
    (tmp_path / "empty.yaml").write_text("{}\n")
    proc = _snakemake(tmp_path, "-n", "--configfile", str(tmp_path / "empty.yaml"))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    # the schema's 4 v per family at N = 48, the figures' v among them, and Fig. 1's pressure
    assert len([j for j in _jobs(proc.stdout + proc.stderr) if j[0] == "branches"]) == 9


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


def test_the_ring_model_changes_the_params_of_the_ring_jobs_only(tmp_path):
    """ring.model reaches every ring branch job (the sweep's, the boundaries', the
    figures') as a param: after the jobs are marked done with the default model (pinned),
    a dry run with ring.model = area plans the ring branch files again, for changed
    params, and no rod job."""
    config = yaml.safe_load(TEST_CONFIG.read_text())
    pinned = _write_config(tmp_path / "pinned.yaml")
    area = _write_config(tmp_path / "area.yaml", ring__model="area")

    def files(family):
        n = config[family].get("N") or config["N"]
        return [f"results/branches/{family}/N{n}/v~{float(v):.10g}.nc" for v in config[family]["v"]]

    targets = [*files("ring"), *files("rod")]
    for path in targets:
        # the touch executor marks existing files as made by their jobs, with their params
        (tmp_path / path).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / path).write_text("")
    done = _snakemake(
        tmp_path, "-j", "1", "--touch", "--force", *targets, "--configfile", str(pinned)
    )
    assert done.returncode == 0, done.stdout + done.stderr
    same = _snakemake(tmp_path, "-n", *targets, "--configfile", str(pinned))
    assert same.returncode == 0 and "Nothing to be done" in same.stdout + same.stderr
    dry = _snakemake(tmp_path, "-n", *targets, "--configfile", str(area))
    assert dry.returncode == 0, dry.stdout + dry.stderr
    jobs = _jobs(dry.stdout + dry.stderr)
    assert sorted(out for rule, out in jobs if rule == "branches") == sorted(files("ring"))
    assert "Params have changed" in dry.stdout + dry.stderr


def test_the_asymmetric_init_changes_the_params_of_the_ring_sweep_jobs(tmp_path):
    """ring.inits naming ``asymmetric`` (as the test config does) makes the ring branch
    jobs of the sweep follow the asymmetric branches (a param): after the jobs are marked
    done without it, a dry run with it plans the ring branch files again, for changed
    params, and no rod job."""
    config = yaml.safe_load(TEST_CONFIG.read_text())
    assert "asymmetric" in config["ring"]["inits"]
    without = _write_config(tmp_path / "without.yaml", ring__inits=["prolate", "oblate"])

    def files(family):
        n = config[family].get("N") or config["N"]
        return [f"results/branches/{family}/N{n}/v~{float(v):.10g}.nc" for v in config[family]["v"]]

    targets = [*files("ring"), *files("rod")]
    for path in targets:
        (tmp_path / path).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / path).write_text("")
    done = _snakemake(
        tmp_path, "-j", "1", "--touch", "--force", *targets, "--configfile", str(without)
    )
    assert done.returncode == 0, done.stdout + done.stderr
    dry = _snakemake(tmp_path, "-n", *targets, "--configfile", str(TEST_CONFIG))
    assert dry.returncode == 0, dry.stdout + dry.stderr
    jobs = _jobs(dry.stdout + dry.stderr)
    assert sorted(out for rule, out in jobs if rule == "branches") == sorted(files("ring"))
    assert "Params have changed" in dry.stdout + dry.stderr


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A real run of the test config, in a temporary directory."""
    if not _solvers_available():
        pytest.skip("vesicle.filaments.rod / vesicle.filaments.ring are not available")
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
        ("ring", "r", list(config["ring"]["inits"])),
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
            for key in ("vesicle_version", "git_commit", "N", "tol", "max_wall"):
                assert key in nc.ncattrs(), key
    for family in ("rod", "ring"):  # the located boundaries, one entry per v
        path = run_dir / "results" / f"{family}_boundaries.nc"
        with netCDF4.Dataset(path) as nc:
            for name, variable in nc.variables.items():
                attrs = variable.ncattrs()
                assert "units" in attrs and "long_name" in attrs, (family, name)
            assert len(nc.dimensions["v"]) == len(config[family]["v"])
    from vesicle.viewer import file_kind

    for family in ("rod", "ring"):  # the boundaries traced in v, checked per v
        path = run_dir / "results" / f"{family}_curves.nc"
        with xr.open_dataset(path) as ds:
            assert file_kind(ds) == "curves"
            assert int(ds.attrs["N"]) == (config[family].get("N") or config["N"])
            for name, variable in ds.variables.items():
                assert "units" in variable.attrs and "long_name" in variable.attrs, name
            traced, per_v = ds["location"].values, ds["per_v_location"].values
            both = np.isfinite(traced) & np.isfinite(per_v)
            assert both.sum() >= 2 * len(config[family]["v"]), family  # checked at each v
            assert np.max(np.abs(traced[both] - per_v[both])) < 1e-6, family
    figures = run_dir / "results" / "figures"
    for name in ("fig2b_rod_phase", "fig3c_ring_phase"):
        for ext in ("png", "pdf"):
            assert (figures / f"{name}.{ext}").stat().st_size > 1000
    assert (run_dir / "logs" / "phase" / "rod_data.log").read_text().count("points") >= 1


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
    n = config["rod"].get("N") or config["N"]
    assert [out for rule, out in jobs if rule == "branches"] == [
        f"results/branches/rod/N{n}/v~{new_v}.nc"
    ]
    # the rod's curves read the branch files of every v of its boundaries (the sweep's)
    assert {rule for rule, _ in jobs} == {
        "branches",
        "phase_data",
        "curves",
        "phase_figure_rod",
        "all",
    }
    assert not any("ring" in out for _, out in jobs), jobs
    # and running it leaves the other volumes' files alone
    old = {p: p.stat().st_mtime_ns for p in (workdir / "results" / "branches").rglob("*.nc")}
    proc = _snakemake(workdir, "-j", "2", "--configfile", str(bigger), timeout=600)
    assert proc.returncode == 0, proc.stdout[-5000:] + proc.stderr[-5000:]
    assert all(p.stat().st_mtime_ns == t for p, t in old.items())
    with xr.open_dataset(workdir / "results" / "rod_phase.nc") as ds:
        assert new_v in ds["v"].values


def test_every_variable_has_one_unit_and_one_long_name_across_the_files(run_dir):
    """Every netCDF file the run writes (branch files, grid and boundary datasets, figure
    data, impurity runs): a variable name means one quantity, in one unit, everywhere."""
    seen: dict[str, dict[tuple[str, str], list[str]]] = {}
    files = sorted((run_dir / "results").rglob("*.nc"))
    assert len(files) >= 15, files
    for path in files:
        with netCDF4.Dataset(path) as nc:
            for name, variable in nc.variables.items():
                units = str(getattr(variable, "units", ""))
                long_name = str(getattr(variable, "long_name", ""))
                where = seen.setdefault(name, {})
                where.setdefault((units, long_name), []).append(str(path.relative_to(run_dir)))
    clashes = {name: where for name, where in seen.items() if len(where) > 1}
    assert not clashes, json.dumps(
        {k: {" | ".join(key): v[:2] for key, v in w.items()} for k, w in clashes.items()},
        indent=1,
    )
