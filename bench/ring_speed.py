"""CPU cost of the ring's branch jobs of a config, with and without the asymmetric
branches, this code against another revision side by side.

For each v of the config's ring sweep: the ring branch job (``ring_branches.compute`` at
the sweep's N and tol, with the sweep's radii as targets, and Fig. 3's at its v) run by
this tree and by the revision ``--base`` (its ``src/`` exported with ``git archive`` into
a temporary directory), the two processes started together so that they see the same
load; first both with the asymmetric branches, then both without.  The CPU seconds are
those of each process (``time.process_time``: the machine's other jobs do not count), the
wall-time budget of a job is ``--max-wall`` (default: so large that no job is cut; the
config's budget cuts the asymmetric branches of a loaded machine after that many seconds,
which would make the work, and so the cost, depend on the load).  Prints a Markdown table
per v and the medians over v of the ratios; ``--json`` stores every number,
``--from-json`` prints the table again.

    python bench/ring_speed.py [--configfile config/config.yaml] [--base main]
                               [--v 0.7 0.8] [--max-wall 3600] [--json out.json]
    python bench/ring_speed.py --from-json out.json
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def grid(spec) -> list[float]:
    """The values of a grid spec of the config (as the workflow's grid_values)."""
    if isinstance(spec, dict):
        count = int((spec["stop"] - spec["start"]) / spec["step"] + 1e-9) + 1
        return [round(spec["start"] + k * spec["step"], 10) for k in range(count)]
    return [round(float(x), 10) for x in spec]


def _config(configfile: str) -> dict:
    """The config with the schema's defaults of the sections read here."""
    import yaml

    cfg = yaml.safe_load(Path(configfile).read_text()) or {}
    props = yaml.safe_load((ROOT / "workflow/schemas/config.schema.yaml").read_text())
    props = props["properties"]
    for key in ("N", "tol"):
        cfg.setdefault(key, props[key]["default"])
    for key in ("ring", "ring_figures"):
        sec = dict(cfg.get(key) or {})
        for name, p in props[key]["properties"].items():
            if "default" in p:
                sec.setdefault(name, p["default"])
        cfg[key] = sec
    return cfg


def jobs(configfile: str) -> list[dict]:
    """The ring branch jobs of the config's sweep (v, N, tol, targets, model), as the
    workflow's rules make them: Fig. 3's radii join the job at its v when its N is the
    sweep's (one branch file)."""
    cfg = _config(configfile)
    ring, fig = cfg["ring"], cfg["ring_figures"]
    n = int(ring["N"] if ring["N"] is not None else cfg["N"])
    n_fig = int(fig["N"] if fig["N"] is not None else cfg["N"])
    out = []
    for v in ring["v"]:
        targets = set(grid(ring["r"]))
        if abs(float(v) - float(fig["v"])) < 1e-12 and n_fig == n:
            targets |= set(grid(fig["r"])) | set(grid(fig["extra_r"]))
        out.append(
            {
                "v": float(v),
                "n": n,
                "tol": float(cfg["tol"]),
                "model": str(ring["model"]),
                "targets": sorted(targets),
            }
        )
    return out


def child(spec: dict) -> dict:
    """Run one job in this process; its CPU and wall seconds and what it computed."""
    import vesicle

    try:
        from vesicle.filaments.ring import branches as ring_branches
    except ImportError:  # a revision before the package was split into layers
        from vesicle import ring_branches

    kw = {"model": spec["model"]} if spec["model"] != "pinned" else {}
    t0, w0 = time.process_time(), time.perf_counter()
    ds = ring_branches.compute(
        spec["v"],
        n=spec["n"],
        tol=spec["tol"],
        targets=spec["targets"],
        max_wall=spec["max_wall"],
        asymmetric=spec["asymmetric"],
        **kw,
    )
    cpu, wall = time.process_time() - t0, time.perf_counter() - w0
    info = json.loads(str(ds.attrs.get("asymmetric_branches", "[]")))
    return {
        "cpu": cpu,
        "wall": wall,
        "points": int(ds.sizes["point"]),
        "branches": [[d["from"], d["branch_point_r"], d["end_status"]] for d in info],
        "module": str(Path(vesicle.__file__).parent),
    }


def start(spec: dict, pythonpath: str | None) -> subprocess.Popen:
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    if pythonpath:
        env["PYTHONPATH"] = pythonpath
    return subprocess.Popen(
        [sys.executable, __file__, "--child", json.dumps(spec)],
        env=env,
        stdout=subprocess.PIPE,
        text=True,
        cwd=tempfile.gettempdir(),
    )


def _wanted(v: float, chosen) -> bool:
    return not chosen or any(abs(v - c) < 1e-9 for c in chosen)


def _position(v: float, chosen) -> int:
    return min(range(len(chosen)), key=lambda k: abs(chosen[k] - v))


def run(args) -> dict:
    base_dir = tempfile.mkdtemp(prefix="ring-speed-base-")
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", args.base, "src"], check=True, capture_output=True
    ).stdout
    subprocess.run(["tar", "-x", "-C", base_dir], input=archive, check=True)
    rev = subprocess.run(
        ["git", "-C", str(ROOT), "rev-parse", "--short", args.base],
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    head = subprocess.run(
        ["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    todo = [j for j in jobs(args.configfile) if _wanted(j["v"], args.v)]
    if args.v:  # in the order asked for
        todo.sort(key=lambda j: _position(j["v"], args.v))
    out = {"base": rev, "head": head, "max_wall": args.max_wall, "rows": []}
    for job in todo:
        row = {"v": job["v"], "n": job["n"], "targets": len(job["targets"])}
        for asym in (True, False):
            spec = {**job, "asymmetric": asym, "max_wall": args.max_wall}
            procs = {"base": start(spec, str(Path(base_dir) / "src")), "this": start(spec, None)}
            for key, p in procs.items():
                text, _ = p.communicate()
                name = f"{key}_{'asym' if asym else 'sym'}"
                row[name] = json.loads(text.strip().splitlines()[-1])
        out["rows"].append(row)
        out["load"] = os.getloadavg()[0]
        if args.json:  # after every v, so that a cut run keeps what it measured
            Path(args.json).write_text(json.dumps(out, indent=1))
        print(f"done v={job['v']:g}", file=sys.stderr, flush=True)
    return out


def report(res: dict) -> None:
    print(
        f"Ring branch jobs of the config (N = {res['rows'][0]['n']}), CPU seconds of each "
        f"process; {res['base']} (before) and {res['head']} (this) started together; "
        f"wall budget {res['max_wall']:g} s; load average at the end {res['load']:.1f}.\n"
    )
    print(
        "| v | before, symmetric | before, with asymmetric | this, symmetric | this, with "
        "asymmetric | this asym / before asym | this asym / before sym | this asym / this "
        "sym | asymmetric branches ends (before; this) |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    ratios = {"a": [], "b": [], "c": []}
    for row in res["rows"]:
        bs, ba = row["base_sym"]["cpu"], row["base_asym"]["cpu"]
        ts, ta = row["this_sym"]["cpu"], row["this_asym"]["cpu"]
        ratios["a"].append(ta / ba)
        ratios["b"].append(ta / bs)
        ratios["c"].append(ta / ts)

        def ends(r):
            return ", ".join(f"{b[0][0]} {b[1]:.4f} {b[2]}" for b in r["branches"]) or "none"

        print(
            f"| {row['v']:g} | {bs:.1f} | {ba:.1f} | {ts:.1f} | {ta:.1f} | {ta / ba:.2f} | "
            f"{ta / bs:.2f} | {ta / ts:.2f} | {ends(row['base_asym'])}; {ends(row['this_asym'])} |"
        )
    keys = ("base_sym", "base_asym", "this_sym", "this_asym")
    tot = {k: sum(r[k]["cpu"] for r in res["rows"]) for k in keys}
    print(
        f"| all | {tot['base_sym']:.1f} | {tot['base_asym']:.1f} | {tot['this_sym']:.1f} | "
        f"{tot['this_asym']:.1f} | {tot['this_asym'] / tot['base_asym']:.2f} | "
        f"{tot['this_asym'] / tot['base_sym']:.2f} | {tot['this_asym'] / tot['this_sym']:.2f} | |"
    )
    med = {k: statistics.median(v) for k, v in ratios.items()}
    print(
        f"\nMedians over v: this with asymmetric / before with asymmetric {med['a']:.2f}, "
        f"/ before without {med['b']:.2f}, / this without {med['c']:.2f}."
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--child", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--configfile", default=str(ROOT / "config" / "config.yaml"))
    ap.add_argument("--base", default="main")
    ap.add_argument("--v", type=float, nargs="*", default=None)
    ap.add_argument("--max-wall", type=float, default=3600.0)
    ap.add_argument("--json", default=None)
    ap.add_argument("--from-json", default=None)
    args = ap.parse_args()
    if args.child:
        print(json.dumps(child(json.loads(args.child))))
        return
    if args.from_json:
        report(json.loads(Path(args.from_json).read_text()))
        return
    report(run(args))


if __name__ == "__main__":
    main()
