"""vesicle.pipeline.traced_boundaries: the boundary curves traced in v from the branch file of one
v pass through the special points the branch files of the other volumes hold
(vesicle.filaments.special_points), the fold curve is singular (g and the smallest singular value
of F_x vanish along it), and the branch-point curve is a zero of the antisymmetric growth
rate of mirror.linear_stability along it.  Small N and short v ranges (the paper's N
and range are measured by bench/boundary_curves.py, and by the slow test below)."""

import json
import math

import numpy as np
import pytest
import xarray as xr

from vesicle.cli import main
from vesicle.filaments import branch_file, ring, rod, special_points
from vesicle.filaments.rod import continuation as rod_continuation
from vesicle.model.datasets import write_netcdf
from vesicle.model.units import UNITS
from vesicle.model.variables import VARIABLES
from vesicle.numerics.two_parameter import MinimallyAugmented
from vesicle.pipeline import traced_boundaries as tb
from vesicle.solvers.sectors import linear_stability

N = 32
TOL = 1e-8
#: the grid volume of the checks (not the start v = 0.7)
V_CHECK = 0.75
#: the keys of a boundary's row of `vesicle curves --json`
ROW_KEYS = {
    "v",
    "location",
    "on_grid",
    "piece",
    "method",
    "pieces",
    "lower_end_reason",
    "upper_end_reason",
    "fallback",
    "start_v",
    "start_location",
    "start_traced",
    "lower_end_v",
    "upper_end_v",
}


@pytest.fixture(scope="module")
def files():
    """The branch files at N = 32, computed once per (family, v) as vesicle boundaries
    computes them."""
    cache = {}

    def get(family, v):
        if (family, v) not in cache:
            cache[family, v] = tb.branch_file_at(family, v, N, TOL)
        return cache[family, v]

    return get


def _on_grid(ds, name):
    row = ds.sel(boundary=name)
    k = int(row["curve_points"])
    v, loc, g = row["v"].values[:k], row["location"].values[:k], row["on_grid"].values[:k]
    return {round(float(a), 10): float(b) for a, b, c in zip(v, loc, g) if c}


def _agree_at(ds, family, per_v, v):
    """Every boundary the branch file at v holds is on the traced curve there to 1e-6,
    and the curve has no point at v where the branch file has none."""
    compared = 0
    for name, _ in tb.BOUNDARIES[family]:
        traced = _on_grid(ds, name).get(v)
        if per_v[name] is None:
            assert traced is None, (name, traced)
            continue
        assert traced == pytest.approx(per_v[name], abs=1e-6), name
        compared += 1
    return compared


@pytest.fixture(scope="module")
def ring_curves(files):
    branches = {v: files("ring", v) for v in (tb.V_CONTACT_START, 0.7)}
    return tb.traced_boundaries(
        "ring", (0.69, 0.76), N, TOL, grid=(0.7, V_CHECK), branches=branches
    )


@pytest.fixture(scope="module")
def rod_curves(files):
    branches = {0.7: files("rod", 0.7)}
    return tb.traced_boundaries("rod", (0.69, 0.76), N, TOL, grid=(0.7, V_CHECK), branches=branches)


def test_ring_curves_pass_through_the_per_v_points(ring_curves, files):
    """At v = 0.75 (a grid volume, not the start) the traced r_c, folds, force zeros and
    the oblate's end agree with the special points of the branch file at 0.75 to 1e-6;
    at the start the curves leave from the branch file's points."""
    ds = ring_curves
    per_v = special_points.ring_points(files("ring", V_CHECK))
    assert _agree_at(ds, "ring", per_v, V_CHECK) == 6
    start = special_points.ring_points(files("ring", 0.7))
    for name in ("r_c", "prolate_fold", "oblate_force_zero"):
        row = ds.sel(boundary=name)
        assert float(row["start_location"]) == start[name]
        assert float(row["start_traced"]) == pytest.approx(start[name], abs=1e-9)
    assert json.loads(ds.attrs["branch_files_computed"]) == []  # every start was given


def test_rod_curves_pass_through_the_per_v_points(rod_curves, files):
    """The same for the rod: ell_free, ell_protrusion, the branch point and the energy
    crossing at v = 0.75 are the branch file's to 1e-6 (the metastable end, where the
    branch file at 0.7 has none at N = 32, is not traced)."""
    ds = rod_curves
    per_v = special_points.rod_points(files("rod", V_CHECK))
    start = special_points.rod_points(files("rod", 0.7))
    assert _agree_at(ds, "rod", per_v, V_CHECK) >= 4
    assert per_v["branch_point_type"] == start["branch_point_type"] == "supercritical"
    if start["ell_metastable_end"] is None:
        assert int(ds["curve_points"].sel(boundary="ell_metastable_end")) == 0
    row = ds.sel(boundary="ell_branch_point")
    assert float(row["start_traced"]) == pytest.approx(start["ell_branch_point"], abs=1e-9)
    c = row["pitchfork_coefficient"].values[: int(row["curve_points"])]
    assert np.all(c[np.isfinite(c)] > 0)  # supercritical along it, as per-v says


def test_dataset_and_json_contract(ring_curves, rod_curves, tmp_path):
    """Every variable has the units and long name of vesicle.model.variables; the file
    round-trips through netCDF; the JSON has its keys per boundary and the metadata."""
    for ds, family in ((ring_curves, "ring"), (rod_curves, "rod")):
        for name in list(ds.data_vars) + list(ds.coords):
            units, long_name = VARIABLES[name]
            assert ds[name].attrs["units"] == UNITS[units], name
            assert ds[name].attrs["long_name"] == long_name, name
        path = tmp_path / f"{family}.nc"
        write_netcdf(ds, path)
        with xr.open_dataset(path) as back:
            assert back.sizes["boundary"] == len(tb.BOUNDARIES[family])
            assert np.array_equal(back["location"].values, ds["location"].values, equal_nan=True)
        out = tb.to_json(ds)
        assert set(out) == {b for b, _ in tb.BOUNDARIES[family]} | {"metadata"}
        for name, row in out.items():
            if name == "metadata":
                continue
            extra = {"pitchfork_coefficient"} if name == "ell_branch_point" else set()
            assert set(row) == ROW_KEYS | extra, name
        fold = out["prolate_fold" if family == "ring" else "ell_free"]
        assert len(fold["v"]) == len(fold["location"]) > 3
        assert min(fold["v"]) == pytest.approx(0.69) and max(fold["v"]) == pytest.approx(0.76)
        assert np.all(np.diff(fold["v"]) > 0)
        assert out["metadata"]["N"] == N and out["metadata"]["family"] == family
        json.dumps(out)


def test_cli_curves_json_from_branch_files(files, tmp_path, capsys):
    """`vesicle curves ring --branches ... --json` starts from the given files (none
    computed) and prints the rows; --out writes the Dataset."""
    paths = []
    for v in (tb.V_CONTACT_START, 0.7):
        paths.append(str(tmp_path / f"v~{v}.nc"))
        write_netcdf(files("ring", v), paths[-1])
    out_nc = tmp_path / "curves.nc"
    argv = ["curves", "ring", "--n", str(N), "--v-min", "0.69", "--v-max", "0.71"]
    argv += ["--grid", "0.7", "--branches", *paths, "--json", "--out", str(out_nc)]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["prolate_fold"]) == ROW_KEYS
    assert json.loads(out["metadata"]["branch_files_computed"]) == []
    assert out["metadata"]["out"] == str(out_nc)
    with xr.open_dataset(out_nc) as ds:
        assert float(ds["start_v"].sel(boundary="r_c")) == 0.7


def test_oblate_end_by_pole_contact_below_v_cut(files):
    """Below v_cut (the fold in v of the oblate's contact curve z_N = z_0) the oblate's
    first pass ends by pole contact: the branch file at v = 0.65 has no oblate fold and
    no r_c, and its contact end is the traced one to 1e-6; the traced oblate fold and
    r_c start at v_cut (a range whose lower end lies above the contact start v = 0.6)."""
    branches = {v: files("ring", v) for v in (tb.V_CONTACT_START, 0.7)}
    ds = tb.traced_boundaries("ring", (0.62, 0.75), N, TOL, grid=(0.65,), branches=branches)
    v_cut = float(ds["lower_end_v"].sel(boundary="oblate_fold"))
    assert 0.65 < v_cut < 0.7
    assert float(ds["lower_end_v"].sel(boundary="r_c")) == pytest.approx(v_cut, abs=1e-12)
    assert float(ds["lower_end_v"].sel(boundary="oblate_end")) == pytest.approx(0.62)
    per_v = special_points.ring_points(files("ring", 0.65))
    assert per_v["oblate_fold"] is None and per_v["r_c"] is None
    assert str(per_v["oblate_end_reason"]).startswith("pole contact")
    assert _on_grid(ds, "oblate_end")[0.65] == pytest.approx(per_v["oblate_end"], abs=1e-6)


def test_fold_curve_is_singular_along_it(files):
    """Along a traced prolate fold curve, g with fresh random borders vanishes (against its
    size three steps off the fold along the branch) and so does the smallest singular
    value of the symmetric-sector Jacobian F_x (dense SVD, independent of g)."""
    v0 = 0.7
    ds = files("ring", v0)
    r0 = special_points.ring_points(ds)["prolate_fold"]
    i = tb._first_pass_state(ds, "prolate", "fold", r0)
    fam = tb._VolumeFamily(ring._RingSystem(v0, N, TOL, ring.RING_GAUGE))
    x0 = tb._x_of(fam.fs, ds, i)
    ext = MinimallyAugmented(fam.family, fam.block("symmetric"), g_tol=tb.G_TOL)
    curve = tb._Curve(ext, [fam], [x0.size])
    b = curve.run(np.append(x0, r0), v0, 0.66, 0.74, (0.68, 0.72), 1)
    assert b.status == "bound" and b.lam[-1] == pytest.approx(0.74)
    rng = np.random.default_rng(7)
    m = x0.size
    probe = MinimallyAugmented(
        fam.family, fam.block("symmetric"), (rng.standard_normal(m), rng.standard_normal(m))
    )
    steps = branch_file.select(ds, "prolate", "step")
    s = ds["arclength"].values
    before = steps[(s[steps] > 0) & (s[steps] < s[i])]
    j = int(before[-3])  # three steps back along the branch at v0
    g_off = abs(probe.value(np.append(tb._x_of(fam.fs, ds, j), ds["r"].values[j]), v0))
    for z, v in zip(b.x, b.lam):
        assert abs(probe.value(z, v)) < 1e-5 * g_off
        f_x = fam.jacobian(z[:-1], z[-1], v)[0].toarray()
        sv = np.linalg.svd(f_x, compute_uv=False)
        assert sv[-1] < 1e-6 * sv[-2]


def test_branch_point_curve_is_a_zero_of_the_antisymmetric_growth_rate(files):
    """The rod's branch-point curve, started from the branch file's zero of the
    antisymmetric growth rate at v = 0.7 and traced to v = 0.72: linear_stability's
    largest antisymmetric growth rate is zero along it (against the rate scale)."""
    ds = files("rod", 0.7)
    ell = special_points.rod_points(ds)["ell_branch_point"]
    i = tb._stored(ds, "symmetric", "zero", ell, ("growth_antisymmetric",))
    problem = rod.rod_problem(0.7)
    fam = tb._VolumeFamily(rod_continuation._RodSystem(problem, N, TOL, problem.gauge, "symmetric"))
    x0 = tb._x_of(fam.fs, ds, i)
    ext = MinimallyAugmented(fam.family, fam.block("antisymmetric"), g_tol=tb.G_TOL, scale="branch")
    curve = tb._Curve(ext, [fam], [x0.size])
    b = curve.run(np.append(x0, ell), 0.7, 0.6, 0.72, (0.71,), 1)
    assert b.status == "bound"
    points = [(z, v) for z, v in zip(b.x, b.lam)]
    points += [(p.x, p.lam) for p in b.special if p.kind in ("target", "bound")]
    for z, v in points:
        fam.fs.set_volume(v)
        st = linear_stability(fam.fs.result(z[:-1], z[-1]))
        scale = float(np.max(np.abs(st.rates)))
        assert abs(st.growth_rate_antisymmetric) < 1e-7 * scale


def test_pitchfork_coefficient_predicts_the_one_tube_branch():
    """At the rod's branch point (v = 0.7, N = 40) the pitchfork coefficient c of
    ℓ − ℓ_bp = c a² has the sign of the one-tube branch's direction (the switched run of
    vesicle.filaments.rod) and its size: a, the antisymmetric part of the run's first state (a
    ≈ 0.01) in the units of the null vector, gives (ℓ − ℓ_bp)/a² within 1 % of c (the
    next states, a = 0.10-0.18, within the a⁴ term: 7-15 %)."""
    n, v0 = 40, 0.7
    sym_sys, _, sym = rod.symmetric_run(v0, n, ell_max=4.9)
    q = rod.first_branch_point(sym)
    fam = tb._VolumeFamily(
        rod_continuation._RodSystem(sym_sys.problem, n, sym_sys.tol, sym_sys.gauge, "symmetric")
    )
    ext = MinimallyAugmented(fam.family, fam.block("antisymmetric"), g_tol=tb.G_TOL, scale="branch")
    curve = tb._Curve(ext, [fam], [q.x.size])
    b = curve.run(np.append(q.x, q.lam), v0, 0.69, 0.71, (0.7,), 1)
    piece = curve.piece(None, b, "branch point")
    piece.on_grid[:] = False
    piece.on_grid[0] = True
    c = tb._criticality(fam, ext, piece)[0][0]
    full, one = rod.one_tube_run(sym_sys, q, amplitude=0.005, ell_max=q.lam + 0.1, stability=False)
    _, w, _ = ext.test(piece.states[0][0][1], piece.location[0], v0)
    phi = np.asarray(fam.fs.qy_anti @ w).ravel()
    phi = phi / np.max(np.abs(phi))
    y = np.asarray(full.qy @ one.x[0]).ravel()
    a = float(phi @ y) / float(phi @ phi)
    assert np.sign(c) == np.sign(one.lam[1] - q.lam) == 1.0  # supercritical, as per-v says
    assert (one.lam[0] - q.lam) / a**2 == pytest.approx(c, rel=1e-2)


@pytest.mark.slow
def test_paper_resolution_agrees_with_the_per_v_points():
    """At N = 120 over v ∈ [0.65, 0.75] (start 0.7, grid 0.65, 0.75), every boundary of
    both diagrams agrees with the branch files of the grid volumes to 1e-6, but the rod's
    metastable end, a nearly flat zero of a difference Jacobian's antisymmetric block
    (docs/continuation.md: noise-limited to ~1e-5)."""
    n, grid = 120, (0.65, 0.75)
    for family in ("rod", "ring"):
        files = {v: tb.branch_file_at(family, v, n, TOL) for v in (0.6, 0.65, 0.7, 0.75)}
        ds = tb.traced_boundaries(family, (0.65, 0.75), n, TOL, grid=grid, branches=files)
        for v in grid:
            points = special_points.rod_points if family == "rod" else special_points.ring_points
            per_v = points(files[v])
            for name, _ in tb.BOUNDARIES[family]:
                traced = _on_grid(ds, name).get(v)
                if per_v[name] is None or traced is None:
                    assert (per_v[name] is None) == (traced is None), (family, name, v)
                    continue
                tol = 3e-5 if name == "ell_metastable_end" else 1e-6
                assert abs(traced - per_v[name]) < tol, (family, name, v, traced, per_v[name])
        assert not math.isnan(float(ds["start_traced"].sel(boundary=tb.BOUNDARIES[family][0][0])))


@pytest.mark.parametrize(
    "argv",
    [
        ["rod", "--v-min", "0.8", "--v-max", "0.7"],
        ["ring", "--n", "33"],
        ["ring", "--v-start", "0.99"],
        ["rod", "--v-min", "0"],
        ["rod", "--grid", "1.5"],
        ["ring", "--branches", "/nonexistent/v~0.7.nc"],
    ],
)
def test_cli_refuses_bad_flags(argv, capsys):
    """Bad input prints one line naming the flag and exits 2."""
    assert main(["curves", *argv]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "--" in lines[0]


def test_branch_files_of_another_n_are_refused(files, capsys, tmp_path):
    """A branch file at another N is refused, naming --branches."""
    path = tmp_path / "v~0.7.nc"
    write_netcdf(files("ring", 0.7), path)
    argv = ["curves", "ring", "--n", "40", "--v-min", "0.69", "--v-max", "0.71"]
    assert main([*argv, "--branches", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--branches" in err[0]


def test_vesicle_info_describes_a_curves_file(ring_curves, tmp_path, capsys):
    """`vesicle info` names the kind, the range and start, and per boundary its points and
    its largest difference from the per-v values it was checked against; `vesicle plot`
    refuses the file (no shapes), naming it."""
    path = tmp_path / "ring_curves.nc"
    write_netcdf(ring_curves, path)
    assert main(["info", str(path)]) == 0
    text = capsys.readouterr().out
    assert "ring boundary curves traced in v" in text
    assert "started at v = 0.7; N = 32" in text
    line = next(x for x in text.splitlines() if x.strip().startswith("prolate_fold:"))
    assert "checked against per-v, max |traced - per-v|" in line
    assert main(["plot", str(path), "--out", str(tmp_path / "x.png")]) == 2
    assert "boundary-curves file" in capsys.readouterr().err


def test_a_curve_is_cut_where_the_per_v_definition_moves():
    """At N = 48 (too coarse for the rod: docs/rod.md) the first stability range of the
    symmetric rod above the energy crossing reaches the end of the run at v = 0.75, so
    the branch file there has no metastable end, while the zero the curve follows from
    v = 0.7 goes on (at ℓ ≈ 6.14): the curve is cut at v = 0.7, the fallback names 0.75,
    and the other boundaries agree with the file at 0.75 to 1e-6."""
    n = 48
    files = {v: tb.branch_file_at("rod", v, n, TOL) for v in (0.7, 0.75)}
    ds = tb.traced_boundaries("rod", (0.69, 0.76), n, TOL, grid=(0.7, 0.75), branches=files)
    per_v = special_points.rod_points(files[0.75])
    assert per_v["ell_metastable_end"] is None
    row = ds.sel(boundary="ell_metastable_end")
    assert float(row["upper_end_v"]) == 0.7
    assert str(row["upper_end_reason"].values).startswith("cut at v=0.7: the per-v boundary")
    assert "0.75" in str(row["curve_fallback"].values)
    for name in ("ell_free", "ell_protrusion", "ell_branch_point"):
        assert _on_grid(ds, name)[0.75] == pytest.approx(per_v[name], abs=1e-6), name
        k = int(ds["curve_points"].sel(boundary=name))
        checked = ds["per_v_location"].sel(boundary=name).values[:k]
        assert np.isfinite(checked).sum() == 2  # 0.7 and 0.75, both files at hand


def test_max_wall_bounds_every_curve(files):
    """A wall-time budget too short for one corrector solve: no curve starts (the
    workflow's job then writes a curves file without points, traced_boundaries.failed_curves)."""
    branches = {v: files("ring", v) for v in (tb.V_CONTACT_START, 0.7)}
    with pytest.raises(ArithmeticError, match="did not start"):
        tb.traced_boundaries("ring", (0.69, 0.71), N, TOL, max_wall=1e-9, branches=branches)


def test_a_start_at_the_end_of_the_range_gives_one_point_per_v():
    """Started at v_min (as the workflow's test config starts at its lowest boundary
    volume): the start and the target or bound located at it again are one point, so that
    every boundary has one value per v (v strictly increasing along each piece; at
    tol = 1e-7 the oblate fold's lower run used to give v = 0.7 twice)."""
    tol = 1e-7
    branches = {v: tb.branch_file_at("ring", v, N, tol) for v in (tb.V_CONTACT_START, 0.7)}
    ds = tb.traced_boundaries(
        "ring", (0.7, 0.75), N, tol, v_start=0.7, grid=(0.7, 0.75), branches=branches
    )
    for i, name in enumerate(ds["boundary"].values):
        k = int(ds["curve_points"].values[i])
        assert k >= 2, name
        v, piece = ds["v"].values[i, :k], ds["piece"].values[i, :k]
        for j in np.unique(piece):
            assert np.all(np.diff(v[piece == j]) > 0), (name, v)
        assert np.sum(np.abs(v - 0.7) < 1e-12) == 1, (name, v)
        assert int(ds["on_grid"].values[i, 0]) == 1
