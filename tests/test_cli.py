"""The command line: help, JSON output, and one clear line with exit status 2 on bad input."""

import json
import subprocess
import sys

import pytest

from vesicle.cli import main

PY = [sys.executable, "-m", "vesicle.cli"]


def run(*args):
    return subprocess.run([*PY, *args], capture_output=True, text=True, timeout=300)


def test_help_explains_every_option():
    top = run("--help")
    assert top.returncode == 0
    for sub in ("relax", "limits", "stability", "impurity"):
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


@pytest.mark.parametrize(
    ("args", "name"),
    [
        (["relax", "--v", "1.5"], "v"),
        (["relax", "--v", "0"], "v"),
        (["relax", "--v", "-0.2"], "v"),
        (["relax", "--v", "nan"], "--v"),
        (["relax", "--v", "inf"], "--v"),
        (["relax", "--v", "0.7", "--n", "6"], "N"),
        (["relax", "--v", "0.7", "--n", "41"], "N"),
        (["relax", "--v", "0.7", "--init", "banana"], "--init"),
        (["relax", "--v", "0.7", "--tol", "-1"], "tol"),
        (["relax", "--v", "0.7", "--method", "rk4"], "--method"),
        (["limits", "--v", "2"], "v"),
        (["stability", "--b", "-1", "--a2", "1", "--lam", "1"], "b"),
        (["stability", "--b", "0.1", "--a2", "1", "--lam", "1", "--d", "0"], "d"),
    ],
)
def test_bad_input_one_line_exit_2(args, name, capsys):
    try:
        code = main(args)
    except SystemExit as exc:  # argparse's own checks
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2, err
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert name in lines[0]


def test_bad_input_from_the_shell():
    res = run("relax", "--v", "1.5")
    assert res.returncode == 2
    assert res.stderr.strip().count("\n") == 0
    assert "v=1.5" in res.stderr and "(0.0, 1.0]" in res.stderr
    assert "Traceback" not in res.stderr


def test_limits_json(capsys):
    assert main(["limits", "--v", "0.7", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["ring_r_min"] == 0.0
    assert data["ring_r_max"] == pytest.approx(1.3186, abs=1e-3)
    assert 3.0 < data["capped_cylinder_ell"] < 5.0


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
