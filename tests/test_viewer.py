"""``vesicle plot`` and ``vesicle info`` (vesicle.viewer) on small files made by the package:
a ``relax --out`` file, tiny rod and ring phase datasets from real sweeps at low N, and a
short impurity run."""

import re

import numpy as np
import pytest
import xarray as xr

from vesicle import viewer
from vesicle.cli import main
from vesicle.model.datasets import STATUS_FLAGS, write_netcdf
from vesicle.pipeline import sweep

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Small result files of every kind, made once for the module."""
    d = tmp_path_factory.mktemp("viewer")
    paths = {
        "relax": d / "free.nc",
        "relax_rod": d / "rod.nc",
        "rod_phase": d / "rod_phase.nc",
        "ring_phase": d / "ring_phase.nc",
        "impurity": d / "impurity.nc",
    }
    common = ["--n", "32", "--tol", "1e-7"]
    assert main(["relax", "--v", "0.7", *common, "--out", str(paths["relax"])]) == 0
    assert (
        main(["relax", "--v", "0.7", "--rod", "4.5", *common, "--out", str(paths["relax_rod"])])
        == 0
    )
    options = {"n": 24, "tol": 1e-7, "max_wall": 120.0}
    options.update(scheduler="synchronous", progress=False)
    rod = sweep.sweep("rod", [0.7, 0.85], [3.0, 4.0], **options)
    write_netcdf(rod, paths["rod_phase"])
    ring = sweep.sweep("ring", [0.7, 0.9], [0.4, 1.0, 1.3], **options)
    write_netcdf(ring, paths["ring_phase"])
    impurity = ["impurity", "--n", "24", "--t-end", "0.005", "--n-frames", "5"]
    assert main([*impurity, "--out", str(paths["impurity"]), "--json"]) == 0
    return paths


def _plot(capsys, *args):
    code = main(["plot", *map(str, args)])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _is_png(path):
    return path.stat().st_size > 10_000 and path.read_bytes()[:8] == PNG_MAGIC


def test_file_kinds(files):
    for kind in ("relax", "rod_phase", "ring_phase", "impurity"):
        assert viewer.file_kind(viewer.open_result(files[kind])) == kind
    assert viewer.file_kind(viewer.open_result(files["relax_rod"])) == "relax"


def test_plot_a_relax_file(files, tmp_path, capsys):
    out = tmp_path / "free.png"
    code, stdout, err = _plot(capsys, files["relax"], "--out", out)
    assert code == 0, err
    assert _is_png(out)
    assert f"wrote {out}" in stdout
    pdf = tmp_path / "rod.pdf"
    code, stdout, err = _plot(capsys, files["relax_rod"], "--out", pdf)
    assert code == 0, err
    assert pdf.read_bytes()[:5] == b"%PDF-"


def test_relax_shape_has_the_stored_energy_force_and_status(files):
    ds = viewer.open_result(files["relax_rod"])
    shape = viewer.select_shape(ds)
    assert shape.energy == pytest.approx(float(ds["energy"]))
    # the force the rod family reports (2 dG/dl), not the multiplier
    assert shape.force == pytest.approx(ds.attrs["filament_force"])
    assert shape.force == pytest.approx(ds.attrs["filament_force_energy"])
    assert shape.force != pytest.approx(float(ds["rod_force"]), rel=1e-3)
    assert shape.status == ds.attrs["status"] == "converged"
    assert shape.rod == 4.5 and shape.point == {"v": 0.7, "rod": 4.5}
    # the file's H is the mean curvature the viewer computes for a phase point
    np.testing.assert_allclose(shape.colour, viewer._mean_curvature(shape.rho, shape.z))
    title = viewer._title(shape)
    assert "E = " in title and "f = " in title and "status converged" in title


def test_plot_a_rod_phase_point_takes_the_nearest_grid_values(files, tmp_path, capsys):
    out = tmp_path / "rod_point.png"
    code, stdout, err = _plot(
        capsys, files["rod_phase"], "--v", "0.72", "--ell", "3.9", "--out", out
    )
    assert code == 0, err
    assert _is_png(out)
    assert "took v = 0.7 " in stdout and "0.72" in stdout
    assert "took ell = 4 " in stdout and "3.9" in stdout
    assert re.search(r"took init = \w+ \(the lowest-energy converged state\)", stdout), stdout


def test_rod_phase_shape_matches_the_dataset(files):
    ds = viewer.open_result(files["rod_phase"])
    shape = viewer.select_shape(ds, v=0.85, ell=4.0, init="asymmetric")
    point = ds.sel(v=0.85, ell=4.0, init="asymmetric")
    assert shape.point == {"v": 0.85, "ell": 4.0, "init": "asymmetric"}
    assert shape.notes == []  # exact grid values: nothing to say
    np.testing.assert_array_equal(shape.rho, point["rho"].values)
    assert shape.energy == pytest.approx(float(point["energy"]))
    assert shape.force == pytest.approx(float(point["force"]))
    assert shape.status == STATUS_FLAGS[int(point["status"])]
    # the default init is the lowest-energy converged one
    default = viewer.select_shape(ds, v=0.85, ell=4.0)
    good = ds.sel(v=0.85, ell=4.0)
    energy = np.where(good["status"].values == 0, good["energy"].values, np.inf)
    assert default.point["init"] == str(good["init"].values[int(np.argmin(energy))])


def test_plot_a_ring_phase_point(files, tmp_path, capsys):
    out = tmp_path / "ring.png"
    code, stdout, err = _plot(
        capsys, files["ring_phase"], "--v", "0.7", "--r", "1.0", "--init", "oblate", "--out", out
    )
    assert code == 0, err
    assert _is_png(out)
    assert "r = 1" in stdout and "init = oblate" in stdout


@pytest.mark.parametrize(
    ("kind", "args", "words"),
    [
        ("rod_phase", ["--v", "0.5", "--ell", "3"], ["--v=0.5", "[0.7, 0.85]"]),
        ("rod_phase", ["--v", "0.7", "--ell", "9"], ["--ell=9.0", "[3, 4]"]),
        ("rod_phase", ["--v", "0.7"], ["--ell must be given", "[3, 4]"]),
        ("rod_phase", ["--ell", "3"], ["--v must be given", "0.7, 0.85"]),
        ("rod_phase", ["--v", "0.7", "--ell", "3", "--init", "prolate"], ["--init", "symmetric"]),
        ("rod_phase", ["--v", "0.7", "--r", "1"], ["--r=1.0", "rod_phase"]),
        ("ring_phase", ["--v", "0.7", "--ell", "3"], ["--ell=3.0", "ring"]),
        (
            "ring_phase",
            ["--v", "0.9", "--r", "0.4", "--init", "prolate"],
            ["--r=0.4", "infeasible"],
        ),
        ("relax", ["--v", "0.7"], ["--v=0.7", "relax file"]),
        ("impurity", ["--time", "1"], ["--time=1.0", "[0, 0.005]"]),
        ("impurity", ["--v", "0.7"], ["--v=0.7", "impurity"]),
    ],
)
def test_bad_selection_names_the_flag_and_the_range(files, tmp_path, capsys, kind, args, words):
    out = tmp_path / "bad.png"
    code, _, err = _plot(capsys, files[kind], *args, "--out", out)
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1, err
    for word in words:
        assert word in err, err
    assert not out.exists()


def test_bad_file_and_output(files, tmp_path, capsys):
    code, _, err = _plot(capsys, tmp_path / "missing.nc", "--out", tmp_path / "x.png")
    assert code == 2 and "FILE" in err and "missing.nc" in err
    code, _, err = _plot(capsys, files["relax"], "--out", tmp_path / "x.jpg")
    assert code == 2 and "--out" in err and ".png or .pdf" in err
    text = tmp_path / "notes.txt"
    text.write_text("not netCDF\n")
    assert main(["info", str(text)]) == 2
    assert "could not be read as netCDF" in capsys.readouterr().err


def test_plot_an_impurity_run(files, tmp_path, capsys):
    out = tmp_path / "impurity.png"
    code, stdout, err = _plot(capsys, files["impurity"], "--time", "0.004", "--out", out)
    assert code == 0, err
    assert _is_png(out)
    assert "took time = 0.005" in stdout
    ds = viewer.open_result(files["impurity"])
    shape = viewer.select_shape(ds)
    assert shape.colour_label.startswith("impurity field phi")
    np.testing.assert_array_equal(shape.colour, ds["phi"].isel(time=-1).values)
    assert shape.force is None and shape.status == ds.attrs["status"]


def _info(capsys, path):
    assert main(["info", str(path)]) == 0
    return capsys.readouterr().out


def test_info_of_a_phase_dataset(files, capsys):
    for kind, grid in (("rod_phase", "ell"), ("ring_phase", "r")):
        out = _info(capsys, files[kind])
        assert len(out.strip().splitlines()) <= 5, out
        with xr.open_dataset(files[kind]) as ds:
            dims = ", ".join(f"{d}={n}" for d, n in ds.sizes.items())
            assert f"dims {dims}" in out
            codes = ds["status"].values.ravel()
            counts = [
                f"{int((codes == i).sum())} {name}"
                for i, name in enumerate(STATUS_FLAGS)
                if (codes == i).any()
            ]
            assert f"status of the {codes.size} points: {', '.join(counts)}" in out, out
            lo, hi = float(ds[grid].min()), float(ds[grid].max())
            assert f"{grid}: {lo:g} to {hi:g}" in out
        assert "vesicle_version=" in out and "git_commit=" in out and "N=24" in out


def test_info_of_a_relax_file_and_an_impurity_run(files, capsys):
    out = _info(capsys, files["relax_rod"])
    assert "dims s=33" in out and "status converged" in out and "rod=4.5" in out
    assert "method=fast" in out
    out = _info(capsys, files["impurity"])
    assert "time: 0 to 0.005 (5 frames)" in out
    assert "dims time=5, s=25" in out and "b=0.1" in out


def test_info_of_branch_files_and_a_boundary_dataset(tmp_path, capsys):
    """``vesicle info`` recognises a branch file, a failed branch file and a boundary
    dataset, and reports what each holds: the sources with their states and the special
    points located on them; the failure's message; each boundary's located range."""
    from vesicle.filaments.ring import branches as ring_branches
    from vesicle.pipeline import located_boundaries as boundary_curves

    ring = ring_branches.compute(0.7, n=24, tol=1e-7, targets=[0.5, 1.0], max_wall=120.0)
    paths = {"branches": tmp_path / "ring_v0.7.nc", "failed": tmp_path / "failed.nc"}
    write_netcdf(ring, paths["branches"])
    task = sweep.tasks_for("ring", [0.8], n=24, tol=1e-7, max_wall=1.0)[0]
    write_netcdf(sweep.failed_branches(task, "no force-free prolate"), paths["failed"])
    paths["boundaries"] = tmp_path / "ring_boundaries.nc"
    write_netcdf(boundary_curves.from_branches("ring", ring), paths["boundaries"])
    kinds = {k: viewer.file_kind(viewer.open_result(p)) for k, p in paths.items()}
    assert kinds == {"branches": "branches", "failed": "branches", "boundaries": "boundaries"}

    assert main(["info", str(paths["branches"])]) == 0
    out = capsys.readouterr().out
    assert "ring branch file" in out and "v=0.7" in out and "N=24" in out
    for src in dict.fromkeys(ring["source"].values.astype(str)):
        count = int((ring["source"].values.astype(str) == src).sum())
        assert re.search(rf"{src}: {count} states, r ", out), (src, out)
    special = ring["kind"].values.astype(str)
    assert "special points:" in out
    assert out.count(" at r=") == int(
        np.isin(special, ["step", "target", "free"], invert=True).sum()
    )

    assert main(["info", str(paths["failed"])]) == 0
    out = capsys.readouterr().out
    assert "failed: no force-free prolate" in out and "states" not in out

    assert main(["info", str(paths["boundaries"])]) == 0
    out = capsys.readouterr().out
    assert "ring boundary dataset" in out and "status of the v: 1 located" in out
    for name in boundary_curves.from_branches("ring", ring)["boundary"].values.astype(str):
        assert f"  {name}: " in out
