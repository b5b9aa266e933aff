"""Run the benchmark scripts of bench/ and write docs/benchmarks.md from what they print.

    python bench/run_all.py --quick            # every script at its smallest setting
    python bench/run_all.py --full             # every script at the settings it defaults to
    python bench/run_all.py --list             # the scripts and the commands of each mode
    python bench/run_all.py --quick --only free_shapes scaling   # some; the rest kept

Each script runs as its own process (``sys.executable``, ``src`` first on ``PYTHONPATH``,
``OMP_NUM_THREADS``, ``OPENBLAS_NUM_THREADS`` and ``MKL_NUM_THREADS`` 1), one after the
other.  docs/benchmarks.md gets one section per script: the commands it ran, the commit
(``git rev-parse --short HEAD``, and whether tracked files differ from it), the date, the
machine (CPU model, cores, the load average when the script started, the Python and NumPy
versions), the exit status and wall time, and what the script printed, verbatim.  A
script that fails (non-zero exit status, or killed after ``--timeout`` seconds) is
reported in its section with its exit status and the last lines it wrote to stderr; the
run goes on with the next script.

:data:`BENCHES` holds one entry per script of bench/: its commands in each mode, or the
reason it is not run.  ``{tmp}`` in a command is a temporary folder of the run (the
scripts' own output files go there, so that a quick run leaves nothing behind);
``bench/resources.py`` reads the pipeline run that ``bench/pipeline_run.py`` leaves there.
A script of bench/ without an entry stops the run (and ``--list`` says so).

This is the one writer of docs/benchmarks.md; the scripts may keep their own data files
under docs/benchmarks/ (docs/benchmarks/paper_resources.tsv, written by
``bench/resources.py`` from a run of config/paper.yaml, is not rewritten here).
"""

from __future__ import annotations

import argparse
import datetime as dt
import os
import platform
import re
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / "bench"
DOC = ROOT / "docs" / "benchmarks.md"
TEST_CONFIG = ".test/config/config.yaml"
THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
MODES = ("quick", "full")
#: seconds after which a script of a quick run is stopped (``--timeout`` overrides)
QUICK_TIMEOUT = 900.0
#: lines of stderr shown for a script that fails
TAIL = 25
MARK = "<!-- bench/run_all.py section: {} -->"


@dataclass(frozen=True)
class Bench:
    """One script of bench/: its section title, its commands in each mode (each command
    the arguments after ``python``, the first being the script), or why it is not run."""

    script: str
    title: str
    quick: tuple[tuple[str, ...], ...] = ()
    full: tuple[tuple[str, ...], ...] = ()
    not_run: str = ""

    def commands(self, mode: str) -> tuple[tuple[str, ...], ...]:
        return self.quick if mode == "quick" else self.full


def _one(command: str) -> tuple[tuple[str, ...], ...]:
    """One command: the script's name and its arguments, separated by spaces."""
    script, *args = command.split()
    return ((f"bench/{script}", *args),)


def _labels(n_a: int, n_b: int, run_args: str) -> tuple[tuple[str, ...], ...]:
    """``rod_labels.py run`` at two N, then ``compare`` of the two."""
    a, b = f"{{tmp}}/rod_labels_N{n_a}", f"{{tmp}}/rod_labels_N{n_b}"
    return (
        ("bench/rod_labels.py", "run", "--n", str(n_a), *run_args.split(), "--out", a),
        ("bench/rod_labels.py", "run", "--n", str(n_b), *run_args.split(), "--out", b),
        ("bench/rod_labels.py", "compare", a, b),
    )


def _entry(script: str, title: str, quick: str, full: str = "") -> Bench:
    return Bench(script, title, _one(f"{script} {quick}"), _one(f"{script} {full}"))


_RESOURCES = "{tmp}/pipeline --out {tmp}/resources.tsv --markdown"

#: every script of bench/, in the order run (pipeline_run before resources, which reads it)
BENCHES: tuple[Bench, ...] = (
    _entry("free_shapes.py", "Free vesicles against N", "--v 0.7 --n 24 48 96"),
    _entry(
        "integrators.py",
        "The two integrators",
        "--small 16 24 --large --repeat 1 --explicit-budget 5",
    ),
    _entry("scaling.py", "Cost of the fast path against N", "--repeat 1 --n 24 48 96"),
    _entry("profile_fast.py", "Where the time of a fast relaxation goes", "--n 32 --repeat 1"),
    _entry("blas_threads.py", "BLAS threads", "--family rod --repeat 1 --n 32"),
    _entry(
        "rod_convergence.py",
        "The rod filament against N",
        "--n 24 --skip p80 tubes --out {tmp}/rod_convergence",
    ),
    Bench(
        "rod_labels.py",
        "The Fig. 2b labels of the rod at two resolutions",
        quick=_labels(24, 32, "--v 0.7 --ell 3:5:0.5"),
        full=_labels(48, 96, "--v 0.6 0.7 0.8 0.9"),
    ),
    _entry("ring_convergence.py", "The ring filament against N", "--n 24 32 48"),
    _entry("ring_models.py", "The ring's models", "--v 0.7 --n-table 24 --n 24 32 48 --r 1.0"),
    _entry(
        "ring_speed.py",
        "The asymmetric ring states: cost of the ring's branch jobs",
        f"--configfile {TEST_CONFIG}",
    ),
    _entry(
        "c0_convergence.py",
        "Force estimates at spontaneous curvature against N",
        "--n 24 32 48",
    ),
    _entry(
        "c0_boundaries.py",
        "Located boundaries at spontaneous curvature against N",
        "--family rod --v 0.7 --n 24 32 48",
    ),
    _entry(
        "c0_curves.py",
        "Boundaries traced in c0",
        "--family rod --n 24 --c0 0 0.5 --out {tmp}/c0_curves",
    ),
    _entry(
        "boundary_curves.py",
        "Boundary curves traced in v against per-v location",
        "--n 24 --v-min 0.68 --v-max 0.72 --check-v 0.7",
    ),
    _entry("impurity_rates.py", "Impurity growth rates against Eq. 26", "--n 16 32"),
    _entry(
        "impurity_resolution.py",
        "Impurity runs at two resolutions",
        "--figures fig5 --n 24 48 --t-end 0.1 --n-frames 11",
    ),
    _entry(
        "impurity_speed.py",
        "The impurity integrator against its reference commit",
        "--repeat 1 --figures fig5 --n 24 --n-frames 11 --large --no-fig4",
    ),
    _entry(
        "pipeline_run.py",
        "The whole pipeline",
        f"--configfile {TEST_CONFIG} --workdir {{tmp}}/pipeline",
        "--workdir {tmp}/pipeline",
    ),
    _entry(
        "resources.py", "Wall time and memory per rule of that pipeline run", _RESOURCES, _RESOURCES
    ),
    Bench(
        "compare_runs.py",
        "Two pipeline runs side by side",
        not_run="it compares two results/ folders named on its command line "
        "(python bench/compare_runs.py RESULTS_A RESULTS_B) and measures nothing by itself",
    ),
)


def scripts() -> list[str]:
    """The scripts of bench/ (this one excepted)."""
    return sorted(p.name for p in BENCH.glob("*.py") if p.name != Path(__file__).name)


def missing() -> list[str]:
    """The scripts of bench/ that have no entry in :data:`BENCHES`."""
    known = {b.script for b in BENCHES}
    return [s for s in scripts() if s not in known]


def shown(command: tuple[str, ...]) -> str:
    return "python " + " ".join(command)


def listing() -> str:
    lines = []
    for b in BENCHES:
        lines.append(f"{b.script}: {b.title}")
        if b.not_run:
            lines.append(f"  not run: {b.not_run}")
            continue
        for mode in MODES:
            for command in b.commands(mode):
                lines.append(f"  {mode}: {shown(command)}")
    for name in missing():
        lines.append(f"{name}: NO ENTRY in bench/run_all.py (give it its quick and full commands)")
    return "\n".join(lines)


# --------------------------------------------------------------------------- the machine


def _git(*args: str) -> str:
    out = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True)
    return out.stdout.strip() if out.returncode == 0 else ""


def commit(written: Path | None = None) -> str:
    """``abc1234 (clean tree)`` or ``abc1234 (dirty tree: 3 tracked files differ)``; the
    file this run writes (``written``) does not count."""
    head = _git("rev-parse", "--short", "HEAD") or "unknown"
    inside = written is not None and written.resolve().is_relative_to(ROOT)
    skip = written.resolve().relative_to(ROOT).as_posix() if inside else None
    changed = [
        line
        for line in _git("status", "--porcelain", "--untracked-files=no").splitlines()
        if line.split(maxsplit=1)[-1] != skip
    ]
    if not changed:
        return f"{head} (clean tree)"
    return f"{head} (dirty tree: {len(changed)} tracked files differ from it)"


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine() -> str:
    import numpy

    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    return (
        f"{cpu_model()}, {os.cpu_count()} cores, load average {load} (1, 5, 15 min) at the "
        f"start; Python {platform.python_version()}, NumPy {numpy.__version__}"
    )


# --------------------------------------------------------------------------- running


@dataclass
class Outcome:
    command: str
    status: int | str
    wall: float
    stdout: str
    stderr: str


def environment() -> dict[str, str]:
    env = dict(os.environ)
    env.update(dict.fromkeys(THREAD_VARS, "1"))
    src = str(ROOT / "src")
    env["PYTHONPATH"] = os.pathsep.join(x for x in (src, env.get("PYTHONPATH", "")) if x)
    return env


def run(command: tuple[str, ...], tmp: Path, timeout: float | None) -> Outcome:
    """Run one command in its own process group (so that a timeout stops its children
    too) and keep what it printed."""
    args = [a.replace("{tmp}", str(tmp)) for a in command]
    t0 = time.perf_counter()
    proc = subprocess.Popen(
        [sys.executable, *args],
        cwd=ROOT,
        env=environment(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        out, err = proc.communicate(timeout=timeout)
        status: int | str = proc.returncode
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
        status = f"killed after the timeout of {timeout:g} s"
    return Outcome(shown(command), status, time.perf_counter() - t0, out, err)


def section(b: Bench, mode: str, tmp: Path, timeout: float | None, out: Path) -> tuple[str, bool]:
    """Run the commands of ``b`` (a failed one stops the rest of this script) and return
    its Markdown section and whether every command succeeded."""
    lines = [MARK.format(b.script), f"## {b.title}", ""]
    if b.not_run:
        lines += [f"`bench/{b.script}` is not run by bench/run_all.py: {b.not_run}.", ""]
        return "\n".join(lines), True
    when = dt.datetime.now(dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    lines += [
        f"- script: `bench/{b.script}`, {mode} run (`python bench/run_all.py --{mode}`)",
        f"- commit: {commit(out)}",
        f"- date: {when}",
        f"- machine: {machine()}",
    ]
    outcomes = []
    for command in b.commands(mode):
        print(f"[{b.script}] {shown(command)}", flush=True)
        outcomes.append(run(command, tmp, timeout))
        o = outcomes[-1]
        print(f"[{b.script}] exit status {o.status}, {o.wall:.0f} s", flush=True)
        if o.status != 0:
            break
    for o in outcomes:
        lines += [
            "",
            f"`{o.command}`: exit status {o.status}, wall time {o.wall:.0f} s"
            + ("" if o.status == 0 else " (FAILED)"),
            "",
            "```text",
            o.stdout.rstrip("\n") or "(nothing printed)",
            "```",
        ]
        if o.status != 0:
            tail = o.stderr.rstrip("\n").splitlines()[-TAIL:]
            lines += [
                "",
                f"The last {len(tail)} lines of its stderr:",
                "",
                "```text",
                *(tail or ["(nothing)"]),
                "```",
            ]
    skipped = len(b.commands(mode)) - len(outcomes)
    if skipped:
        lines += ["", f"({skipped} later command(s) of this script not run.)"]
    lines.append("")
    return "\n".join(lines), all(o.status == 0 for o in outcomes)


HEAD = """# Benchmarks

Written by `python bench/run_all.py --quick|--full [--only SCRIPT]` (do not edit by hand:
rerun it). Each section is one script of bench/, with the mode it ran in, the commands,
the commit, the date, the machine and its load when the script started, and the script's
own output, verbatim. `--quick`
runs every script at its smallest setting (a few N, one repetition: the orders and ratios
are those of coarse grids), `--full` at the settings the scripts default to
(`python bench/run_all.py --list` prints both). The machine is shared: timings vary by
tens of per cent from one run to the next, so the ratios measured side by side in one
script, not the seconds, are the figures to read. Convergence in N of the filament
problems is in [docs/rod.md](rod.md) and [docs/ring.md](ring.md), of the impurity runs in
[docs/impurities.md](impurities.md); the wall time and memory of every job of a run of
config/paper.yaml are in the table docs/benchmarks/paper_resources.tsv (`bench/resources.py`).
"""


def kept_sections(path: Path) -> dict[str, str]:
    """The sections of an earlier docs/benchmarks.md, by script."""
    if not path.is_file():
        return {}
    pattern = re.compile(r"^<!-- bench/run_all\.py section: (\S+) -->$", re.M)
    text = path.read_text()
    marks = list(pattern.finditer(text))
    return {
        m.group(1): text[m.start() : (marks[i + 1].start() if i + 1 < len(marks) else None)]
        for i, m in enumerate(marks)
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    group = ap.add_mutually_exclusive_group(required=True)
    group.add_argument("--quick", action="store_true", help="each script at its smallest setting")
    group.add_argument("--full", action="store_true", help="each script at its defaults")
    group.add_argument("--list", action="store_true", help="print the scripts and commands")
    ap.add_argument(
        "--only",
        nargs="+",
        default=None,
        metavar="SCRIPT",
        help="run these scripts only "
        "(name.py or name); the other sections of --out are kept as they are",
    )
    ap.add_argument("--out", type=Path, default=DOC, help="default docs/benchmarks.md")
    ap.add_argument(
        "--timeout",
        type=float,
        default=None,
        help="seconds after which a script is "
        f"stopped and reported as failed (default {QUICK_TIMEOUT:g} for --quick, none for "
        "--full)",
    )
    args = ap.parse_args(argv)
    if args.list:
        print(listing())
        return 1 if missing() else 0
    if missing():
        print(f"run_all.py: no entry for {', '.join(missing())} in BENCHES", file=sys.stderr)
        return 2
    mode = "quick" if args.quick else "full"
    timeout = args.timeout if args.timeout is not None else (QUICK_TIMEOUT if args.quick else None)
    chosen = [b.script for b in BENCHES]
    if args.only:
        names = {n if n.endswith(".py") else f"{n}.py" for n in args.only}
        unknown = names - set(chosen)
        if unknown:
            print(f"run_all.py: --only: no script {', '.join(sorted(unknown))}", file=sys.stderr)
            return 2
        chosen = [s for s in chosen if s in names]
    kept = kept_sections(args.out) if args.only else {}
    sections = dict(kept)
    failed = []
    with tempfile.TemporaryDirectory(prefix="vesicle-bench-") as tmp:
        for b in BENCHES:
            if b.script not in chosen:
                continue
            sections[b.script], ok = section(b, mode, Path(tmp), timeout, args.out)
            if not ok:
                failed.append(b.script)
            args.out.parent.mkdir(parents=True, exist_ok=True)
            body = [sections[x.script] for x in BENCHES if x.script in sections]
            args.out.write_text(HEAD + "\n" + "\n".join(body))
    print(f"wrote {args.out}" + (f"; failed: {', '.join(failed)}" if failed else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
