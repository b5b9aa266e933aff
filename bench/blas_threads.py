"""BLAS/OpenMP threads and the cost of one boundary computation.

Runs ``vesicle boundaries rod|ring --v 0.7 --n 120 --json`` with ``VESICLE_THREADS=1``
(the default) and with ``VESICLE_THREADS=2``, each alone and while a second process keeps
one core busy, and prints the median wall and CPU time of ``--repeat`` runs of each, with
the ratio to the one-thread run under the same load.  The eight cases run interleaved
(one repetition of each in turn), so that a change of the machine's load reaches all of
them alike.  bench/run_all.py puts the table into docs/benchmarks.md.

    python bench/blas_threads.py [--family rod ring] [--repeat 3] [--n 120]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
VESICLE = [sys.executable, "-m", "vesicle.cli"]
THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def _busy() -> subprocess.Popen:
    """A second process that keeps one core busy until killed."""
    return subprocess.Popen([sys.executable, "-c", "while True: pass"])


def _run(family: str, threads: int, v: float, n: int) -> tuple[float, float]:
    """(wall, CPU) seconds of one ``vesicle boundaries`` run."""
    env = {k: x for k, x in os.environ.items() if k not in THREAD_VARS}
    env["VESICLE_THREADS"] = str(threads)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    cmd = [*VESICLE, "boundaries", family, "--v", str(v), "--n", str(n), "--json"]
    subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def measure(families, repeat: int, v: float, n: int) -> dict:
    cases = [(f, t, b) for f in families for b in (False, True) for t in (1, 2)]
    out = {c: [] for c in cases}
    for _ in range(repeat):
        for family, threads, busy in cases:
            other = _busy() if busy else None
            try:
                out[(family, threads, busy)].append(_run(family, threads, v, n))
            finally:
                if other is not None:
                    other.kill()
                    other.wait()
    return out


def table(results: dict, repeat: int, v: float, n: int) -> str:
    lines = [
        f"`vesicle boundaries FAMILY --v {v:g} --n {n} --json`, medians of {repeat} runs "
        "interleaved; 'busy' is a second process spinning on one core. The ratio is to "
        "the one-thread run under the same load. Load average at the end: "
        f"{os.getloadavg()[0]:.1f}.",
        "",
        "| family | second process | VESICLE_THREADS | wall (s) | CPU (s) | wall ratio |",
        "|---|---|---|---|---|---|",
    ]
    for (family, threads, busy), runs in results.items():
        wall = statistics.median(r[0] for r in runs)
        cpu = statistics.median(r[1] for r in runs)
        base = statistics.median(r[0] for r in results[(family, 1, busy)])
        lines.append(
            f"| {family} | {'busy' if busy else 'none'} | {threads} | {wall:.1f} | "
            f"{cpu:.1f} | {wall / base:.2f} |"
        )
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--family", nargs="+", default=["rod", "ring"], choices=["rod", "ring"])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--v", type=float, default=0.7)
    ap.add_argument("--n", type=int, default=120)
    args = ap.parse_args()
    text = table(measure(args.family, args.repeat, args.v, args.n), args.repeat, args.v, args.n)
    print(text)


if __name__ == "__main__":
    main()
