"""The command line: help, JSON output, and one clear line with exit status 2 on bad input."""

import json
import subprocess
import sys

import numpy as np
import pytest

from vesicle.cli import build_parser, checks, main
from vesicle.model import limits

PY = [sys.executable, "-m", "vesicle.cli"]


def run(*args):
    return subprocess.run([*PY, *args], capture_output=True, text=True, timeout=300)


def test_help_explains_every_option():
    top = run("--help")
    assert top.returncode == 0
    for sub in ("relax", "limits", "stability", "impurity", "plot", "info"):
        assert sub in top.stdout
    relax = run("relax", "--help")
    assert relax.returncode == 0
    for flag in (
        "--v",
        "--pressure",
        "--init",
        "--n",
        "--method",
        "--out",
        "--json",
        "--rod",
        "--ring",
        "--tol",
    ):
        assert flag in relax.stdout


def test_relax_json(tmp_path, capsys):
    out = tmp_path / "free.nc"
    assert (
        main(["relax", "--v", "0.7", "--init", "prolate", "--n", "40", "--json", "--out", str(out)])
        == 0
    )
    data = json.loads(capsys.readouterr().out)
    for key in (
        "energy",
        "reduced_volume",
        "pole_distance",
        "equator_radius",
        "sigma",
        "pressure",
        "converged",
        "wall_time",
    ):
        assert key in data
    assert data["converged"] is True
    assert data["reduced_volume"] == pytest.approx(0.7, abs=1e-9)
    assert data["energy"] == pytest.approx(1.6433, abs=1e-3)

    import xarray as xr

    ds = xr.open_dataset(out)
    for name, variable in ds.variables.items():
        assert "units" in variable.attrs, name
        assert "long_name" in variable.attrs, name
    assert ds.attrs["method"] == "fast"
    assert "git_commit" in ds.attrs and "vesicle_version" in ds.attrs
    assert float(ds["energy"]) == pytest.approx(data["energy"])


def test_relax_pressure_mode(capsys):
    assert main(["relax", "--pressure", "-20", "--n", "32", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["sigma"] == pytest.approx(10.0, abs=1e-3)
    assert data["energy"] == pytest.approx(1.0, abs=1e-5)  # N = 32


def _error_line(args, capsys):
    """Exit status and the one stderr line of ``vesicle ARGS``."""
    try:
        code = main(args)
    except SystemExit as exc:  # argparse's own checks
        code = exc.code
    err = capsys.readouterr().err
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert len(lines) == 1, err
    return code, lines[0]


@pytest.mark.parametrize(
    ("args", "name"),
    [
        (["relax", "--v", "nan"], "--v"),
        (["relax", "--v", "inf"], "--v"),
        (["relax", "--v", "0.7", "--init", "banana"], "--init"),
        (["relax", "--v", "0.7", "--method", "rk4"], "--method"),
        (["relax", "--v", "0.7", "--n", "forty"], "--n"),
        (["relax", "--v", "0.7", "--pressure", "-20"], "--pressure"),
        (["relax", "--rod", "3"], "--v"),
        (["relax", "--pressure", "nan"], "--pressure must be finite"),
        (["stability", "--b", "0.1", "--a2", "inf", "--lam", "1"], "--a2 must be finite"),
        (["impurity", "--lam", "nan"], "--lam must be finite"),
        (["plot", "x.nc"], "--out"),
    ],
)
def test_argparse_errors_name_the_flag(args, name, capsys):
    code, line = _error_line(args, capsys)
    assert code == 2, line
    assert name in line, line


R_MIN_09, R_MAX_09 = limits.ring_limits(0.9)
R_MAX_07 = limits.ring_limits(0.7)[1]


@pytest.mark.parametrize(
    ("args", "flag", "valid"),
    [
        # relax
        (["relax", "--v", "1.5"], "--v=1.5", "(0, 1]"),
        (["relax", "--v", "0"], "--v=0.0", "(0, 1]"),
        (["relax", "--v", "-0.2"], "--v=-0.2", "(0, 1]"),
        (["relax", "--v", "0.7", "--rod", "-1"], "--rod=-1.0", "(0, 100]"),
        (["relax", "--pressure", "-80", "--rod", "0"], "--rod=0.0", "(0, 100]"),
        (["relax", "--v", "0.7", "--rod", "150"], "--rod=150.0", "(0, 100]"),
        (["relax", "--v", "1", "--rod", "3"], "--rod=3.0", "<= 2 at --v 1: the only vesicle"),
        (["relax", "--v", "1", "--rod", "2.01", "--method", "explicit"], "--rod=2.01", "sphere"),
        (["relax", "--v", "0.7", "--ring", "5"], "--ring=5.0", f"(0, {R_MAX_07:.6g}] at --v 0.7"),
        (["relax", "--v", "0.7", "--ring", "1.32"], "--ring=1.32", "r_max(v) = 1.31859"),
        (["relax", "--v", "0.7", "--ring", "0"], "--ring=0.0", f"(0, {R_MAX_07:.6g}]"),
        (
            ["relax", "--v", "0.9", "--ring", "0.5"],
            "--ring=0.5",
            f"[{R_MIN_09:.6g}, {R_MAX_09:.6g}] at --v 0.9: [r_min(v), r_max(v)]",
        ),
        (["relax", "--v", "0.9", "--ring", "1.3"], "--ring=1.3", f"{R_MAX_09:.6g}]"),
        (["relax", "--pressure", "-20", "--ring", "1"], "--ring=1.0", "needs --v"),
        (["relax", "--v", "0.7", "--ring", "1", "--init", "sphere"], "--init='sphere'", "prolate"),
        (["relax", "--v", "0.7", "--n", "6"], "--n=6", "even integer in [16, 20000]"),
        (["relax", "--v", "0.7", "--n", "41"], "--n=41", "even integer in [16, 20000]"),
        (["relax", "--v", "0.7", "--tol", "-1"], "--tol=-1.0", "(0, 1]"),
        (["relax", "--v", "0.7", "--tol", "0"], "--tol=0.0", "(0, 1]"),
        (["relax", "--v", "0.7", "--max-wall", "-5"], "--max-wall=-5.0", "(0, inf)"),
        (["relax", "--v", "0.7", "--c0", "80"], "--c0=80.0", "[-50, 50]"),
        (["relax", "--v", "0.7", "--init-v", "2"], "--init-v=2.0", "(0, 1]"),
        (
            ["relax", "--v", "0.7", "--tension", "1"],
            "--tension=1.0",
            "only be given with --pressure",
        ),
        # raised inside the library, reported under the flag it came from
        (["relax", "--v", "0.03", "--init", "oblate"], "--v=0.03", "v >= 0.05"),
        (
            ["relax", "--v", "0.7", "--init-v", "0.03", "--init", "oblate"],
            "--init-v=0.03",
            ">= 0.05",
        ),
        # limits, stability, impurity
        (["limits", "--v", "2"], "--v=2.0", "(0, 1]"),
        (["stability", "--b", "-1", "--a2", "1", "--lam", "1"], "--b=-1.0", "(0, inf)"),
        (["stability", "--b", "0.1", "--a2", "1", "--lam", "1", "--d", "0"], "--d=0.0", "(0, inf)"),
        (
            ["stability", "--b", "0.1", "--a2", "1", "--lam", "1", "--l-max", "0"],
            "--l-max=0",
            ">= 1",
        ),
        (["impurity", "--b", "0"], "--b=0.0", "(0, inf)"),
        (["impurity", "--d", "-1"], "--d=-1.0", "(0, inf)"),
        (["impurity", "--a4", "-1"], "--a4=-1.0", "[0, inf)"),
        (["impurity", "--n", "23"], "--n=23", "even integer in [16, 20000]"),
        (["impurity", "--t-end", "0"], "--t-end=0.0", "(0, inf)"),
        (["impurity", "--seed", "-1"], "--seed=-1", ">= 0"),
        (["impurity", "--l-noise", "0"], "--l-noise=0", "[1, 400]"),
        (["impurity", "--amplitude", "0.9"], "--amplitude=0.9", "[0, 0.5]"),
        (["impurity", "--n-frames", "1"], "--n-frames=1", "[2, 100000]"),
        (["impurity", "--rtol", "0"], "--rtol=0.0", "(0, 1)"),
        (["impurity", "--c0", "-60"], "--c0=-60.0", "[-50, 50]"),
        # plot (the selection flags against a file: tests/test_viewer.py)
        (["plot", "x.nc", "--out", "x.png", "--dpi", "5"], "--dpi=5", "[20, 1200]"),
    ],
)
def test_bad_input_names_the_flag_and_the_range(args, flag, valid, capsys):
    code, line = _error_line(args, capsys)
    assert code == 2, line
    assert line.startswith(f"vesicle {args[0]}: error: invalid {flag}: "), line
    assert valid in line, line


def test_ring_limit_is_r_max_of_the_two_caps(capsys):
    """Just inside r_max(0.7) is accepted by the check; just outside is refused with it."""
    r_max = limits.ring_limits(0.7)[1]
    assert r_max == pytest.approx(1.3186, abs=1e-4)
    code, line = _error_line(["relax", "--v", "0.7", "--ring", f"{R_MAX_07 + 1e-6}"], capsys)
    assert code == 2 and "--ring" in line and "1.31859" in line
    args = build_parser().parse_args(["relax", "--v", "0.7", "--ring", f"{R_MAX_07}"])
    checks.check_relax(args)  # no error: the limit itself is allowed


def test_bad_input_from_the_shell():
    res = run("relax", "--v", "1.5")
    assert res.returncode == 2
    assert res.stderr.strip().count("\n") == 0
    assert "--v=1.5" in res.stderr and "(0, 1]" in res.stderr
    assert "Traceback" not in res.stderr
    res = run("relax", "--v", "0.7", "--rod", "-1")
    assert res.returncode == 2
    assert "invalid --rod=-1.0: must lie in (0, 100]" in res.stderr
    assert "ell=" not in res.stderr


def test_limits_json(capsys):
    assert main(["limits", "--v", "0.7", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["ring_r_min"] == 0.0
    assert data["ring_r_max"] == pytest.approx(1.3186, abs=1e-3)
    assert 3.0 < data["capped_cylinder_ell"] < 5.0
    assert data["rod_ell_max"] is None  # below v = 1 a rod of any length fits
    assert main(["limits", "--v", "1", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["rod_ell_max"] == 2.0  # the unit sphere's pole distance
    assert data["ring_r_min"] == data["ring_r_max"] == 1.0


def test_an_impossible_rod_is_refused_before_solving(monkeypatch, capsys):
    """At v = 1 a rod longer than the unit sphere's diameter is refused with the reason
    and exit 2, and nothing is solved; a shorter one is released: the free sphere, f = 0."""
    from vesicle.filaments import rod

    monkeypatch.setattr(rod, "relax_rod", lambda *a, **k: pytest.fail("a solve was started"))
    code, line = _error_line(["relax", "--v", "1.0", "--rod", "3", "--json"], capsys)
    assert code == 2
    assert line.startswith("vesicle relax: error: invalid --rod=3.0: must be <= 2 at --v 1"), line
    assert "unit sphere" in line and "2 apart" in line
    monkeypatch.undo()
    assert main(["relax", "--v", "1.0", "--rod", "1.5", "--n", "32", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["converged"] is True
    assert data["reduced_volume"] == pytest.approx(1.0, abs=1e-9)
    assert data["pole_distance"] == pytest.approx(2.0, abs=0.02)  # the sphere at N = 32
    assert data["force_multiplier"] == 0.0


#: a state of each family that --method explicit accepts, at v = 0.7 (the rod pushes: the
#: free prolate's poles are less than 4.5 apart; the ring is stepped out from the free
#: prolate's equator radius 0.42)
EXPLICIT_CASES = {"free": [], "rod": ["--rod", "4.5"], "ring": ["--ring", "0.9"]}


@pytest.mark.parametrize("family", sorted(EXPLICIT_CASES))
def test_method_explicit_runs_the_explicit_scheme(family, capsys):
    """What a result says ran, ran: --method explicit takes many explicit steps over a
    positive simulated time from the start of --method fast, and ends at the fast state's
    energy to the steady-state tolerance (the explicit scheme keeps its nodes at equal
    chords, Eq. 10, so the fast state is solved on equal chords too).  N = 16 keeps the
    explicit scheme's steps (dt ~ 0.03 ds^4) to seconds."""
    from dataclasses import replace

    from vesicle.filaments import ring, rod
    from vesicle.model.dynamics import Problem
    from vesicle.model.gauge import EQUAL
    from vesicle.model.shapes import initial_shape
    from vesicle.solvers.integrators import relax

    n, tol, flags = 16, 1e-6, EXPLICIT_CASES[family]
    args = ["relax", "--v", "0.7", *flags, "--n", str(n), "--tol", str(tol), "--json"]
    assert main([*args, "--method", "explicit"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["method"] == "explicit" and out["converged"] is True, out
    assert out["steps"] > 1 and out["sim_time"] > 0.0, out
    extra = {"rod": float(flags[1])} if family == "rod" else {}
    extra = {"ring": float(flags[1])} if family == "ring" else extra
    problem = replace(Problem(mode="area_volume", v=0.7, **extra), gauge=EQUAL)
    if family == "rod":
        fast = rod.relax_rod(problem, init="prolate", n=n, tol=tol)
    elif family == "ring":
        fast = ring.relax_ring(problem, init="prolate", n=n, tol=tol)
    else:
        fast = relax(problem, initial_shape("prolate", n, 0.7), tol=tol)
    assert fast.converged and fast.method == "fast"
    assert out["energy"] == pytest.approx(fast.energy, abs=tol)
    if family != "free":
        assert out["pole_distance" if family == "rod" else "equator_radius"] == pytest.approx(
            float(flags[1]), abs=1e-8
        )


def test_stability_json(capsys):
    assert (
        main(
            [
                "stability",
                "--b",
                "0.1",
                "--a2",
                "1",
                "--a4",
                "1",
                "--lam",
                "3",
                "--d",
                "1",
                "--c0",
                "0",
                "--p",
                "0",
                "--json",
            ]
        )
        == 0
    )
    data = json.loads(capsys.readouterr().out)
    assert data["l_star"] == 6
    assert data["lambda_critical"] == pytest.approx(1.0954, abs=1e-3)
    assert "beta_plus" in data


@pytest.mark.parametrize(
    ("args", "flag"),
    [
        (["sweep", "rod", "--v", "1.2", "--grid", "3:4:1", "--out", "x.nc"], "--v"),
        (["sweep", "rod", "--v", "0.7", "--grid", "4:3:1", "--out", "x.nc"], "--grid"),
        (["sweep", "rod", "--v", "0.7", "--grid", "3:4:0", "--out", "x.nc"], "--grid"),
        (["sweep", "rod", "--v", "0.7", "--grid", "a,b", "--out", "x.nc"], "--grid"),
        (["sweep", "rod", "--v", "0.7", "--grid", "3", "--n", "41", "--out", "x.nc"], "--n"),
        (
            ["sweep", "rod", "--v", "0.7", "--grid", "3", "--inits", "oblate", "--out", "x"],
            "--inits",
        ),
        (
            ["sweep", "rod", "--v", "0.7", "--grid", "3", "--ring-model", "area", "--out", "x"],
            "--ring-model",
        ),
        (["sweep", "ring", "--v", "0.7", "--grid", "1", "--c0", "99", "--out", "x.nc"], "--c0"),
        (
            ["sweep", "ring", "--v", "0.7", "--grid", "1", "--workers", "0", "--out", "x"],
            "--workers",
        ),
        (["sweep", "rod", "--v", "0.7", "--grid", "3,2", "--out", "x.nc"], "--grid"),
        (["sweep", "rod", "--v", "0.7", "0.7", "--grid", "3", "--out", "x.nc"], "--v"),
        (["sweep", "ring", "--v", "0.7", "--grid", "1", "--c0", "1", "1", "--out", "x"], "--c0"),
        (["located-boundaries", "ring", "--v", "0.7", "0", "--out", "x.nc"], "--v"),
        (["located-boundaries", "ring", "--v", "0.7", "0.7", "--out", "x.nc"], "--v"),
        (
            ["located-boundaries", "rod", "--v", "0.7", "--max-wall", "-1", "--out", "x"],
            "--max-wall",
        ),
    ],
)
def test_sweep_commands_refuse_bad_flags(args, flag, capsys, tmp_path):
    """A bad flag of ``sweep`` or ``located-boundaries``: status 2 and one line naming it,
    before any computation (no file written)."""
    out = tmp_path / "x.nc"
    args = [str(out) if a in ("x", "x.nc") else a for a in args]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and flag in err[0]
    assert not out.exists()


def test_sweep_command_writes_the_library_sweep(tmp_path, capsys):
    """``vesicle sweep`` writes the grid dataset of vesicle.pipeline.sweep.sweep for the
    same arguments (statuses and energies), records its own command line, and prints the
    file and its status counts."""
    import xarray as xr

    from vesicle.model.datasets import STATUS_FLAGS
    from vesicle.pipeline.sweep import sweep

    out = tmp_path / "rod.nc"
    args = ["sweep", "rod", "--v", "0.7", "--grid", "3:4:1", "--n", "24", "--out", str(out)]
    assert main([*args, "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    want = sweep("rod", [0.7], {"start": 3.0, "stop": 4.0, "step": 1.0}, n=24, c0=[0.0])
    with xr.open_dataset(out) as got:
        status = got["status"].values
        assert (status == STATUS_FLAGS.index("converged")).any()
        np.testing.assert_array_equal(status, want["status"].values)
        ok = np.isfinite(want["energy"].values)
        assert ok.any()
        np.testing.assert_allclose(got["energy"].values[ok], want["energy"].values[ok], rtol=1e-10)
        assert json.loads(got.attrs["command"]) == ["vesicle", *args, "--json"]
    codes, counts = np.unique(status, return_counts=True)
    assert summary["out"] == str(out)
    assert summary["status"] == {STATUS_FLAGS[c]: int(k) for c, k in zip(codes, counts)}
