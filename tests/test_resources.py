"""Every rule declares the memory and the time limit its jobs need (``mem_mb``,
``runtime``), and no job of the paper config measured more than its declaration allows
with the stated margin: the declarations of a dry run of config/paper.yaml against the
benchmark tables of a run of it (docs/benchmarks/paper_resources.tsv, written by
bench/resources.py; docs/cluster.md)."""

import csv
import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TABLE = ROOT / "docs" / "benchmarks" / "paper_resources.tsv"


def _bench_module():
    spec = importlib.util.spec_from_file_location("resources", ROOT / "bench" / "resources.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _jobs(dry_run: str) -> list[dict]:
    """The jobs of a dry run: rule, benchmark file, declared resources."""
    jobs, job = [], None
    for line in dry_run.splitlines():
        m = re.match(r"^(?:local)?rule (\w+):$", line)
        if m:
            job = {"rule": m.group(1), "benchmark": None, "resources": {}}
            jobs.append(job)
            continue
        if job is None or not line.startswith("    "):
            continue
        key, _, value = line.strip().partition(": ")
        if key == "benchmark":
            job["benchmark"] = value
        elif key == "resources":
            job["resources"] = dict(item.split("=", 1) for item in value.split(", "))
    return jobs


@pytest.fixture(scope="module")
def paper_jobs(tmp_path_factory):
    workdir = tmp_path_factory.mktemp("paper-dry-run")
    out = subprocess.run(
        [
            sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile"),
            "--directory", str(workdir), "-n", "all", "results/settings.json",
            "--configfile", str(ROOT / "config" / "paper.yaml"),
        ],
        capture_output=True, text=True, timeout=300, check=True,
    )  # fmt: skip
    jobs = _jobs(out.stdout + out.stderr)
    assert len(jobs) > 50  # the paper config's DAG: dozens of branch jobs
    return jobs


@pytest.fixture(scope="module")
def measured():
    with open(TABLE) as fh:
        rows = list(csv.DictReader(fh, delimiter="\t"))
    return {row["benchmark"]: row for row in rows}


def test_every_rule_that_runs_has_a_benchmark_and_declares_its_resources(paper_jobs):
    for job in paper_jobs:
        if job["rule"] == "all":  # the target rule: no job runs
            continue
        assert job["benchmark"], f"rule {job['rule']} has no benchmark: directive"
        for key in ("mem_mb", "runtime"):
            assert key in job["resources"], f"rule {job['rule']} declares no {key}"


def test_every_rule_of_the_paper_config_was_measured(paper_jobs, measured):
    rules = {job["rule"] for job in paper_jobs if job["benchmark"]}
    assert rules - {row["rule"] for row in measured.values()} == set()


def test_no_job_measured_more_than_its_declaration_allows(paper_jobs, measured):
    """Each job's declaration against the largest measurement of its rule (so that a new
    value of a wildcard, a v or a c0, is held to what its rule's jobs measured)."""
    margins = _bench_module()._margins()
    k = margins["RESOURCE_MARGIN"]
    assert k >= 1.2
    peak, wall = {}, {}
    for row in measured.values():
        rule = row["rule"]
        peak[rule] = max(peak.get(rule, 0.0), float(row["max_rss"]))
        wall[rule] = max(wall.get(rule, 0.0), float(row["s"]))
    assert max(peak.values()) > 100 and max(wall.values()) > 60  # a real run was measured
    over = []
    for job in paper_jobs:
        rule = job["rule"]
        if rule not in peak:
            continue
        mem_mb = float(job["resources"]["mem_mb"])
        runtime_s = 60.0 * float(job["resources"]["runtime"])
        if k * peak[rule] > mem_mb:
            over.append(f"{rule}: {k} x max_rss {peak[rule]} MB > mem_mb {mem_mb:g}")
        if k * wall[rule] > runtime_s:
            over.append(f"{rule}: {k} x {wall[rule]} s > runtime {runtime_s / 60:g} min")
    assert not over, "\n".join(sorted(set(over)))


def test_the_margin_reads_as_the_bench_script_writes():
    bench = _bench_module()
    margins = bench._margins()
    mem, runtime = bench.needed(125.0, 410.0, margins)
    k = margins["RESOURCE_MARGIN"]
    assert mem >= k * 410.0 and mem % 100 == 0 and mem >= margins["MEM_FLOOR_MB"]
    assert runtime * 60 >= k * 125.0 and runtime >= margins["RUNTIME_FLOOR_MIN"]


def test_a_job_with_a_wall_clock_budget_may_use_it(paper_jobs):
    """A branch job (boundaries.<family>.max_wall) and an impurity run (impurity.max_wall)
    get at least the margin times the budget the config gives them, whatever was
    measured: SLURM does not stop a job the config lets run that long."""
    import yaml

    margins = _bench_module()._margins()
    config = yaml.safe_load((ROOT / "config" / "paper.yaml").read_text())
    schema = yaml.safe_load((ROOT / "workflow" / "schemas" / "config.schema.yaml").read_text())
    impurity_budget = config.get("impurity", {}).get(
        "max_wall", schema["properties"]["impurity"]["properties"]["max_wall"]["default"]
    )
    budgets = {
        "branches": max(config["boundaries"][f]["max_wall"] for f in ("rod", "ring")),
        "impurity_run": impurity_budget,
    }
    seen = set()
    for job in paper_jobs:
        if job["rule"] in budgets:
            seen.add(job["rule"])
            runtime_s = 60.0 * float(job["resources"]["runtime"])
            assert runtime_s >= margins["RESOURCE_MARGIN"] * budgets[job["rule"]], job
    assert seen == set(budgets)
