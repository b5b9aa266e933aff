"""``vesicle plot`` and ``vesicle info`` (vesicle.viewer) on small files of every kind the
pipeline writes, made here by the package's own functions at low N: a ``relax --out`` file,
rod and ring phase datasets from real sweeps, a short impurity run, branch files (the rod's
at c0 = 0 and 0.5, the ring's), the boundary datasets joined from them as the workflow's
phase_data job does, and curves files (traced in v and in c0; the fast tests take the
files the workflow writes when a tracing yields nothing, a slow one real traced curves)."""

import re

import numpy as np
import pytest
import xarray as xr

from vesicle import viewer
from vesicle.cli import main
from vesicle.filaments.ring import branches as ring_branches
from vesicle.filaments.rod import branches as rod_branches
from vesicle.model.datasets import STATUS_FLAGS, provenance, write_netcdf
from vesicle.pipeline import located_boundaries, sweep
from vesicle.pipeline import traced_boundaries as tb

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


@pytest.fixture(scope="module")
def pipeline_files(tmp_path_factory):
    """Branch files, boundary datasets and curves files as the workflow names them, made
    once for the module: the rod's symmetric branch up to ell = 4.6 at c0 = 0 and 0.5, the
    ring's branch file at v = 0.7 (N = 24), a failed ring branch file, the boundary
    datasets joined from them (:func:`located_boundaries.from_branch_files`, dims
    ``c0, v, boundary``, with the phase_data job's provenance), and the curves files the
    curves jobs write when the tracing yields nothing."""
    d = tmp_path_factory.mktemp("pipeline")
    rod = {
        c0: rod_branches.compute(
            0.7, n=24, tol=1e-7, c0=c0, one_tube=False, seeded=False, ell_max=4.6
        )
        for c0 in (0.0, 0.5)
    }
    ring = ring_branches.compute(0.7, n=24, tol=1e-7, targets=[0.5, 1.0], max_wall=120.0)
    task = sweep.tasks_for("ring", [0.8], n=24, tol=1e-7, max_wall=1.0)[0]
    made = {
        "rod_branches": (rod[0.5], d / "branches/rod/N24/v~0.7_c0~0.5.nc"),
        "ring_branches": (ring, d / "branches/ring/N24/v~0.7.nc"),
        "failed_branches": (
            sweep.failed_branches(task, "no force-free prolate"),
            d / "branches/ring/N24/v~0.8.nc",
        ),
        "curves": (
            tb.failed_curves("ring", (0.6, 0.8), 24, 1e-7, "no start found", grid=(0.7,)),
            d / "ring_curves.nc",
        ),
        "c0_curves": (
            tb.failed_c0_curves("rod", 0.7, (0.0, 0.5), 24, 1e-7, "no start found"),
            d / "rod_c0_curves.nc",
        ),
    }
    for family, files in (("rod", list(rod.values())), ("ring", [ring])):
        ds = located_boundaries.from_branch_files(family, files)
        ds.attrs.update(provenance(family=family, N=24, tol=1e-7, branch_files=["a.nc", "b.nc"]))
        made[f"{family}_boundaries"] = (ds, d / f"{family}_boundaries.nc")
    paths = {}
    for key, (ds, path) in made.items():
        path.parent.mkdir(parents=True, exist_ok=True)
        paths[key] = write_netcdf(ds, path)
    return paths


#: the kind of each file, and the words of its first line
KIND = {
    "relax": ("relax", "one relaxed shape"),
    "impurity": ("impurity", "impurity run"),
    "rod_phase": ("rod_phase", "rod phase dataset"),
    "ring_phase": ("ring_phase", "ring phase dataset"),
    "rod_branches": ("branches", "rod branch file"),
    "ring_branches": ("branches", "ring branch file"),
    "failed_branches": ("branches", "ring branch file"),
    "rod_boundaries": ("boundaries", "rod boundary dataset"),
    "ring_boundaries": ("boundaries", "ring boundary dataset"),
    "curves": ("curves", "ring boundary curves traced in v"),
    "c0_curves": ("curves", "rod boundary curves traced in c0"),
}


def _path(key, files, pipeline_files):
    return files[key] if key in files else pipeline_files[key]


def _check_description(path, kind, words, capsys):
    """What ``vesicle info`` prints against the file itself: the kind, every dim and its
    size, every global attribute, the counts of every status variable, every variable
    with its dims, units and long name."""
    ds = viewer.open_result(path)
    assert viewer.file_kind(ds) == kind
    text = _info(capsys, path)
    lines = text.splitlines()
    assert lines[0].startswith(f"{path}: {words}"), lines[0]
    assert lines[0].endswith("dims " + ", ".join(f"{d}={n}" for d, n in ds.sizes.items()))
    for key, value in ds.attrs.items():
        shown = f"  {key} = " in text or f"{key}={value}" in text
        assert shown, (key, text)
    for name, var in [*ds.coords.items(), *ds.data_vars.items()]:
        dims = f"({', '.join(var.dims)})" if var.dims else "(scalar)"
        line = next((x for x in lines if x.startswith(f"  {name} {dims} [")), None)
        assert line is not None, (name, text)
        assert f"[{var.attrs['units']}]" in line, line
        assert line.split("]: ", 1)[1].startswith(var.attrs["long_name"]), line
    for name, var in ds.data_vars.items():
        if not (name == "status" or name.endswith("_status")):
            continue
        values = var.values.ravel()
        if values.dtype.kind in "iu":
            meanings = var.attrs["flag_meanings"].split()
            want = [
                f"{int((values == i).sum())} {m}"
                for i, m in enumerate(meanings)
                if (values == i).any()
            ]
        else:
            names, counts = np.unique(values.astype(str), return_counts=True)
            want = [f"{c} {n or '(empty)'}" for n, c in zip(names, counts)]
        counted = [x for x in lines if "status of the" in x or x.startswith(f"{name} of the")]
        assert any(", ".join(want) in x for x in counted), (name, want, counted)
    return text


@pytest.mark.parametrize("key", sorted(KIND))
def test_info_describes_every_kind_of_file(key, files, pipeline_files, capsys):
    kind, words = KIND[key]
    _check_description(_path(key, files, pipeline_files), kind, words, capsys)


def test_info_of_branch_files_and_a_boundary_dataset(pipeline_files, capsys):
    """A branch file: the sources with their states and the special points located on
    them; a failed branch file: the failure's message; a boundary dataset of two c0: each
    boundary's located range, equal to the special points of each c0's branch file."""
    ring = viewer.open_result(pipeline_files["ring_branches"])
    out = _info(capsys, pipeline_files["ring_branches"])
    assert "v=0.7" in out and "N=24" in out
    source = ring["source"].values.astype(str)
    for src in dict.fromkeys(source):
        assert re.search(rf"{src}: {int((source == src).sum())} states, r ", out), (src, out)
    special = ring["kind"].values.astype(str)
    line = next(x for x in out.splitlines() if x.startswith("special points: "))
    assert line.count(" at r=") == int(
        np.isin(special, ["step", "target", "free"], invert=True).sum()
    )

    out = _info(capsys, pipeline_files["failed_branches"])
    assert "failed: no force-free prolate" in out and "states" not in out

    out = _info(capsys, pipeline_files["rod_boundaries"])
    assert "c0: 0 to 0.5 (2 values)" in out and "status of the (c0, v): 2 located" in out
    rod = viewer.open_result(pipeline_files["rod_boundaries"])
    for name in rod["boundary"].values.astype(str):
        loc = rod["location"].sel(boundary=name).values
        ok = np.isfinite(loc)
        if ok.any():
            want = f"  {name}: located at {int(ok.sum())} of {loc.size} (c0, v), ell "
            assert f"{want}{loc[ok].min():.6g} to {loc[ok].max():.6g}" in out, out
        else:
            assert f"  {name}: none located" in out


def test_info_of_curves_files_that_hold_no_points(pipeline_files, capsys):
    out = _info(capsys, pipeline_files["curves"])
    assert "v: 0.6 to 0.8, started at v = 0.7" in out and "failed: no start found" in out
    for name, _ in tb.BOUNDARIES["ring"]:
        assert f"  {name}: not traced" in out
    out = _info(capsys, pipeline_files["c0_curves"])
    assert "c0: 0 to 0.5 at v = 0.7" in out


@pytest.mark.slow
def test_info_of_traced_curves_in_v_and_in_c0(tmp_path, capsys):
    """Real traced curves (N = 24): the rod's boundaries in v over [0.69, 0.71] and in c0
    over [0, 0.5] at v = 0.7; the description names every variable and each curve's
    points and its largest distance from the per-v (per-c0) value."""
    b0 = tb.branch_file_at("rod", 0.7, 24, 1e-8, 300.0, c0=0.0)
    b1 = tb.branch_file_at("rod", 0.7, 24, 1e-8, 300.0, c0=0.5)
    in_v = tb.traced_boundaries("rod", (0.69, 0.71), 24, 1e-8, grid=(0.7,), branches={0.7: b0})
    in_c0 = tb.traced_in_c0(
        "rod", 0.7, (0.0, 0.5), 24, 1e-8, grid=(0.0, 0.5), branches={0.0: b0, 0.5: b1}
    )
    for ds, name, mu in ((in_v, "rod_curves.nc", "v"), (in_c0, "rod_c0_curves.nc", "c0")):
        path = write_netcdf(ds, tmp_path / name)
        text = _check_description(path, "curves", "rod boundary curves traced in", capsys)
        for i, b in enumerate(ds["boundary"].values.astype(str)):
            k = int(ds["curve_points"].values[i])
            if k:
                assert f"  {b}: {k} points, {mu} " in text, text


def test_a_file_of_no_known_kind_gets_one_line_naming_it(tmp_path, capsys):
    path = tmp_path / "other.nc"
    xr.Dataset({"a": ("x", np.arange(3.0))}).to_netcdf(path)
    assert main(["info", str(path)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and str(path) in err, err


@pytest.mark.parametrize("key", ["rod_branches", "rod_boundaries", "curves"])
def test_plot_refuses_a_file_without_shapes_to_select(key, pipeline_files, tmp_path, capsys):
    out = tmp_path / "x.png"
    code, _, err = _plot(capsys, pipeline_files[key], "--out", out)
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1 and str(pipeline_files[key]) in err, err
    assert "'vesicle info' describes" in err and not out.exists()
