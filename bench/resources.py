"""The measured wall time and peak memory of every job of a workflow run, per rule, and the
resources that cover them.

Reads the Snakemake output of a run (the ``snakemake.out`` that bench/pipeline_run.py
leaves in the run's folder; more with ``--log``) for the benchmark file of each job and
its rule, reads those benchmark tables (``benchmarks/**.tsv``: ``s`` the wall time,
``max_rss`` the peak resident memory in MB of the job's process tree), and writes them as
one table (``--out``, default docs/benchmarks/paper_resources.tsv: rule, benchmark, s,
max_rss).  Prints per rule the largest measurement and what it needs declared, with the
margin of workflow/rules/common.smk (RESOURCE_MARGIN, the floors): ``mem_mb`` and
``runtime`` (minutes) at least the margin times the largest measurement, rounded up.
tests/test_resources.py holds the rules' declarations to this table.

    python bench/pipeline_run.py --configfile config/paper.yaml --workdir /tmp/paper
    python bench/resources.py /tmp/paper
"""

from __future__ import annotations

import argparse
import csv
import math
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_OUT = ROOT / "docs" / "benchmarks" / "paper_resources.tsv"
COLUMNS = ("rule", "benchmark", "s", "max_rss")


def _margins() -> dict[str, float]:
    """RESOURCE_MARGIN, MEM_FLOOR_MB, RUNTIME_FLOOR_MIN as common.smk states them."""
    text = (ROOT / "workflow" / "rules" / "common.smk").read_text()
    out = {}
    for name in ("RESOURCE_MARGIN", "MEM_FLOOR_MB", "RUNTIME_FLOOR_MIN"):
        m = re.search(rf"^{name} = ([0-9.]+)", text, re.MULTILINE)
        out[name] = float(m.group(1))
    return out


def jobs_of(log_text: str) -> dict[str, str]:
    """{benchmark file: rule} of the jobs a Snakemake output lists ("rule NAME:" blocks,
    or "localrule NAME:", with an indented "benchmark: PATH" line)."""
    jobs, rule = {}, None
    for line in log_text.splitlines():
        m = re.match(r"^(?:local)?rule (\w+):$", line.strip())
        if m and not line.startswith(" "):
            rule = m.group(1)
            continue
        m = re.match(r"^\s+benchmark: (\S+)$", line)
        if m and rule:
            jobs[m.group(1)] = rule
    return jobs


def read_benchmark(path: Path) -> dict[str, float]:
    """The largest ``s`` and ``max_rss`` of a benchmark table (one row per repeat; "NA"
    where nothing was measured, read as 0)."""
    with open(path) as fh:
        rows = list(csv.DictReader(fh, delimiter="\t"))

    def num(x):
        try:
            return float(x)
        except (TypeError, ValueError):
            return 0.0

    return {
        "s": max(num(r["s"]) for r in rows),
        "max_rss": max(num(r["max_rss"]) for r in rows),
    }


def needed(s: float, max_rss: float, margins: dict[str, float]) -> tuple[int, int]:
    """(mem_mb, runtime in minutes) that cover a measurement with the margin and floors."""
    k = margins["RESOURCE_MARGIN"]
    mem = max(int(margins["MEM_FLOOR_MB"]), math.ceil(k * max_rss / 100.0) * 100)
    runtime = max(int(margins["RUNTIME_FLOOR_MIN"]), math.ceil(k * s / 60.0))
    return mem, runtime


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="the run's working directory")
    ap.add_argument(
        "--log",
        type=Path,
        action="append",
        default=[],
        help="Snakemake output of the run (default: RUN/snakemake.out; repeatable)",
    )
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    ap.add_argument("--markdown", action="store_true", help="the per-rule table as Markdown")
    args = ap.parse_args(argv)
    logs = args.log or [args.run / "snakemake.out"]
    jobs = {}
    for log in logs:
        jobs.update(jobs_of(log.read_text()))
    rows = []
    for bench, rule in sorted(jobs.items(), key=lambda kv: (kv[1], kv[0])):
        path = args.run / bench
        if not path.exists():
            print(f"no benchmark table {path} (rule {rule}): not run", file=sys.stderr)
            continue
        rows.append({"rule": rule, "benchmark": bench, **read_benchmark(path)})
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with open(args.out, "w", newline="") as fh:
        w = csv.writer(fh, delimiter="\t", lineterminator="\n")
        w.writerow(COLUMNS)
        for r in rows:
            w.writerow([r["rule"], r["benchmark"], f"{r['s']:.2f}", f"{r['max_rss']:.2f}"])
    margins = _margins()
    print(f"{len(rows)} jobs written to {args.out}")
    if args.markdown:
        print(
            "| rule | jobs | largest `s` | largest `max_rss` (MB) | needs `mem_mb` "
            "| needs `runtime` (min) |"
        )
        print("|---|---:|---:|---:|---:|---:|")
    else:
        print(f"{'rule':26s} {'jobs':>4s} {'max s':>8s} {'max_rss MB':>10s}  needs mem_mb, runtime")
    for rule in sorted({r["rule"] for r in rows}):
        mine = [r for r in rows if r["rule"] == rule]
        s = max(r["s"] for r in mine)
        rss = max(r["max_rss"] for r in mine)
        mem, runtime = needed(s, rss, margins)
        if args.markdown:
            print(f"| `{rule}` | {len(mine)} | {s:.0f} | {rss:.0f} | {mem} | {runtime} |")
        else:
            print(f"{rule:26s} {len(mine):4d} {s:8.1f} {rss:10.1f}  {mem}, {runtime}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
