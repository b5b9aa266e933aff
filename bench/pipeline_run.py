"""Wall time and peak memory of a whole pipeline run.

Runs ``snakemake -j J --configfile CONFIG`` in a working directory (default: a fresh
temporary one, so nothing of an earlier run is reused), samples the resident memory of the
whole process tree (Snakemake, its jobs and their Dask workers) every ``--interval``
seconds from /proc, and prints the wall time, the peak of the summed resident memory, the
largest single process, and the end-of-run lines the workflow prints (point count and
median time per point of each sweep).

    python bench/pipeline_run.py --configfile config/paper.yaml [-j 2] [--workdir DIR]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAGE = os.sysconf("SC_PAGE_SIZE")


def _tree_rss(root: int) -> tuple[int, int]:
    """(summed, largest) resident set size in bytes of ``root`` and its descendants."""
    children: dict[int, list[int]] = {}
    rss: dict[int, int] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as fh:
                fields = fh.read().rsplit(")", 1)[1].split()
            with open(f"/proc/{entry}/statm") as fh:
                resident = int(fh.read().split()[1]) * PAGE
        except (OSError, IndexError, ValueError):
            continue  # the process ended while we looked
        pid, ppid = int(entry), int(fields[1])
        children.setdefault(ppid, []).append(pid)
        rss[pid] = resident
    total, largest, stack = 0, 0, [root]
    while stack:
        pid = stack.pop()
        total += rss.get(pid, 0)
        largest = max(largest, rss.get(pid, 0))
        stack.extend(children.get(pid, []))
    return total, largest


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--configfile", default=str(ROOT / "config" / "config.yaml"))
    ap.add_argument("-j", "--jobs", type=int, default=2)
    ap.add_argument("--workdir", default=None, help="default: a new temporary directory")
    ap.add_argument("--interval", type=float, default=0.5)
    args = ap.parse_args()
    workdir = Path(args.workdir or tempfile.mkdtemp(prefix="vesicle-pipeline-"))
    workdir.mkdir(parents=True, exist_ok=True)
    cmd = [
        sys.executable,
        "-m",
        "snakemake",
        "--snakefile",
        str(ROOT / "Snakefile"),
        "--directory",
        str(workdir),
        "-j",
        str(args.jobs),
        "--configfile",
        str(Path(args.configfile).resolve()),
    ]
    print("running:", " ".join(cmd), flush=True)
    peak = {"total": 0, "largest": 0}
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)

    def sample():
        while proc.poll() is None:
            total, largest = _tree_rss(proc.pid)
            peak["total"] = max(peak["total"], total)
            peak["largest"] = max(peak["largest"], largest)
            time.sleep(args.interval)

    sampler = threading.Thread(target=sample, daemon=True)
    sampler.start()
    out = proc.stdout.read()
    proc.wait()
    wall = time.perf_counter() - t0
    sampler.join()
    (workdir / "snakemake.out").write_text(out)
    lines = out.splitlines()
    progress = [line for line in lines if "steps (" in line][-1:]
    tail = progress + [
        line for line in lines if " phase (" in line or line.startswith("workflow wall time")
    ]
    print("\n".join(tail))
    print(f"exit status {proc.returncode}; wall time {wall:.0f} s ({wall / 60:.1f} min)")
    print(
        f"peak resident memory of the process tree {peak['total'] / 2**20:.0f} MiB "
        f"(largest single process {peak['largest'] / 2**20:.0f} MiB)"
    )
    print(f"output in {workdir}")
    sys.exit(proc.returncode)


if __name__ == "__main__":
    main()
