"""vesicle.traced_boundaries: the boundary curves traced in v pass through the points the
per-v location finds, the fold curve is singular (g and the smallest singular value of
F_x vanish along it), and the branch-point curve is a zero of the antisymmetric growth
rate of mirror.linear_stability along it.  Small N and short v ranges (the paper's N
and range are measured by bench/boundary_curves.py)."""

import json

import numpy as np
import pytest

from vesicle import boundaries, ring, rod
from vesicle import traced_boundaries as tb
from vesicle.cli import main
from vesicle.mirror import linear_stability
from vesicle.two_parameter import MinimallyAugmented

N = 32


def _on_grid(ds, name):
    row = ds.sel(boundary=name)
    k = int(row["points"])
    v, loc, g = row["v"].values[:k], row["location"].values[:k], row["on_grid"].values[:k]
    return {round(float(a), 10): float(b) for a, b, c in zip(v, loc, g) if c}


@pytest.fixture(scope="module")
def ring_curves():
    return tb.traced_boundaries("ring", (0.69, 0.73), N, v_start=0.7, grid=(0.72,))


def test_ring_curves_pass_through_the_per_v_points(ring_curves):
    """At v = 0.72 (a grid volume, not the start) the traced r_c, folds and force zeros
    agree with vesicle.boundaries.ring_boundaries to 1e-6."""
    ds = ring_curves
    branches = {
        "prolate": tb._ring_start(0.72, "prolate", N, 1e-8, 600.0, "upper"),
        "oblate": tb._ring_start(0.72, "oblate", N, 1e-8, 600.0, "lower"),
    }
    per_v = boundaries.ring_boundaries(0.72, N, branches=branches)
    for name in ("r_c", "prolate_fold", "prolate_force_zero", "oblate_fold", "oblate_force_zero"):
        traced = _on_grid(ds, name)[0.72]
        assert traced == pytest.approx(per_v[name], abs=1e-6), name
    # the start itself: the traced curve leaves from the located point
    for name in ("r_c", "prolate_fold", "oblate_force_zero"):
        row = ds.sel(boundary=name)
        assert float(row["start_traced"]) == pytest.approx(float(row["start_location"]), abs=1e-9)


def test_ring_json_and_dataset_contract(ring_curves):
    """Every variable has units and a long name; the JSON has v and location per
    boundary and the metadata."""
    ds = ring_curves
    for name in list(ds.data_vars) + list(ds.coords):
        assert "units" in ds[name].attrs and "long_name" in ds[name].attrs, name
    out = tb.to_json(ds)
    assert set(out) == {b for b, _ in tb.BOUNDARIES["ring"]} | {"metadata"}
    fold = out["prolate_fold"]
    assert len(fold["v"]) == len(fold["location"]) > 3
    assert min(fold["v"]) == pytest.approx(0.69) and max(fold["v"]) == pytest.approx(0.73)
    assert np.all(np.diff(fold["v"]) > 0)
    assert out["metadata"]["N"] == N
    json.dumps(out)


def test_oblate_end_by_pole_contact_below_v_cut():
    """Below v_cut (the fold in v of the oblate's contact curve z_N = z_0) the oblate's
    first pass ends by pole contact: the per-v location at v = 0.65 has no oblate fold and
    no r_c, and its contact end is the traced one to 1e-6; the traced oblate fold and
    r_c start at v_cut (a range whose lower end lies above the contact start v = 0.6)."""
    ds = tb.traced_boundaries("ring", (0.62, 0.75), N, v_start=0.7, grid=(0.65,))
    v_cut = float(ds["lower_end_v"].sel(boundary="oblate_fold"))
    assert 0.65 < v_cut < 0.7
    assert float(ds["lower_end_v"].sel(boundary="r_c")) == pytest.approx(v_cut, abs=1e-12)
    assert float(ds["lower_end_v"].sel(boundary="oblate_end")) == pytest.approx(0.62)
    branches = {
        "prolate": tb._ring_start(0.65, "prolate", N, 1e-8, 600.0, "upper"),
        "oblate": tb._ring_start(0.65, "oblate", N, 1e-8, 600.0, "lower"),
    }
    per_v = boundaries.ring_boundaries(0.65, N, branches=branches)
    assert per_v["oblate_fold"] is None and per_v["r_c"] is None
    assert str(per_v["oblate_end_reason"]).startswith("pole contact")
    assert _on_grid(ds, "oblate_end")[0.65] == pytest.approx(per_v["oblate_end"], abs=1e-6)


def test_fold_curve_is_singular_along_it():
    """Along a traced prolate fold curve, g with fresh random borders vanishes (against its
    size a step off the fold along the branch) and so does the smallest singular value of
    the symmetric-sector Jacobian F_x (dense SVD, independent of g)."""
    v0 = 0.7
    ds = tb._ring_start(v0, "prolate", N, 1e-8, 600.0, "upper")
    r0 = float(ds.attrs["upper_end_r"])
    fam = tb._VolumeFamily(ring._RingSystem(v0, N, 1e-8, ring.RING_GAUGE))
    i = tb._nearest(ds, r0, "upper")
    x0 = tb._ring_state(fam, ds, i)
    ext = MinimallyAugmented(fam.family, fam.block("symmetric"), g_tol=tb.G_TOL)
    curve = tb._Curve(ext, [fam], [x0.size])
    b = curve.run(np.append(x0, r0), v0, 0.66, 0.74, (0.68, 0.72), 1)
    assert b.status == "bound" and b.lam[-1] == pytest.approx(0.74)
    rng = np.random.default_rng(7)
    m = x0.size
    probe = MinimallyAugmented(
        fam.family, fam.block("symmetric"), (rng.standard_normal(m), rng.standard_normal(m))
    )
    off = tb._ring_state(fam, ds, i - 3)  # three steps back along the branch at v0
    g_off = abs(probe.value(np.append(off, ds["r"].values[i - 3]), v0))
    for z, v in zip(b.x, b.lam):
        assert abs(probe.value(z, v)) < 1e-5 * g_off
        f_x = fam.jacobian(z[:-1], z[-1], v)[0].toarray()
        s = np.linalg.svd(f_x, compute_uv=False)
        assert s[-1] < 1e-6 * s[-2]


def test_branch_point_curve_is_a_zero_of_the_antisymmetric_growth_rate():
    """The rod's branch-point curve, started from the located zero of the antisymmetric
    growth rate at v = 0.7 and traced to v = 0.72: linear_stability's largest
    antisymmetric growth rate is zero along it (against the rate scale), and at v = 0.72
    the curve agrees with the per-v location on a symmetric run to 1e-6."""
    n = 40
    sym_sys, _, sym = rod.symmetric_run(0.7, n, ell_max=4.9)
    (q,) = [p for p in sym.specials("zero", "growth_antisymmetric") if p.status == "located"][:1]
    fam = tb._VolumeFamily(
        rod._RodSystem(sym_sys.problem, n, sym_sys.tol, sym_sys.gauge, "symmetric")
    )
    ext = MinimallyAugmented(fam.family, fam.block("antisymmetric"), g_tol=tb.G_TOL, scale="branch")
    curve = tb._Curve(ext, [fam], [q.x.size])
    b = curve.run(np.append(q.x, q.lam), 0.7, 0.6, 0.72, (0.71,), 1)
    assert b.status == "bound"
    points = [(z, v) for z, v in zip(b.x, b.lam)]
    points += [(p.x, p.lam) for p in b.special if p.kind in ("target", "bound")]
    for z, v in points:
        fam.fs.set_volume(v)
        st = linear_stability(fam.fs.result(z[:-1], z[-1]))
        scale = float(np.max(np.abs(st.rates)))
        assert abs(st.growth_rate_antisymmetric) < 1e-7 * scale
    at_end = next(p for p in b.special if p.kind == "bound")
    _, _, run_b = rod.symmetric_run(0.72, n, ell_max=4.9)
    located = [p for p in run_b.specials("zero", "growth_antisymmetric") if p.status == "located"]
    assert at_end.x[-1] == pytest.approx(located[0].lam, abs=1e-6)


def test_pitchfork_coefficient_predicts_the_one_tube_branch():
    """At the rod's branch point (v = 0.7, N = 40) the pitchfork coefficient c of
    ℓ − ℓ_bp = c a² has the sign of the one-tube branch's direction (the switched run of
    vesicle.rod) and its size: a, the antisymmetric part of the run's first state (a
    ≈ 0.01) in the units of the null vector, gives (ℓ − ℓ_bp)/a² within 1 % of c (the
    next states, a = 0.10-0.18, within the a⁴ term: 7-15 %)."""
    n, v0 = 40, 0.7
    sym_sys, _, sym = rod.symmetric_run(v0, n, ell_max=4.9)
    q = next(p for p in sym.specials("zero", "growth_antisymmetric") if p.status == "located")
    fam = tb._VolumeFamily(
        rod._RodSystem(sym_sys.problem, n, sym_sys.tol, sym_sys.gauge, "symmetric")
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


@pytest.mark.parametrize(
    "argv",
    [
        ["rod", "--v-min", "0.8", "--v-max", "0.7"],
        ["ring", "--n", "33"],
        ["ring", "--v-start", "0.99"],
        ["rod", "--v-min", "0"],
    ],
)
def test_cli_refuses_bad_flags(argv, capsys):
    """Bad input prints one line naming the flag and exits 2."""
    assert main(["curves", *argv]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "--" in lines[0]
