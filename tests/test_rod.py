"""Rod filament (Sec. 3): physics at small N, the branch dataset, and bad input.

Tolerances are stated where they are used.  The multiplier force carries a bias of about
+10 % that does not shrink with N (the pole-node discretisation of the point force), so it
is compared with the other estimates at 15 %; the axial first integral and 2 dG/dℓ are
compared at a few per cent.
"""

import json
import math
from dataclasses import replace

import numpy as np
import pytest
import xarray as xr
from hypothesis import given, settings
from hypothesis import strategies as st

from vesicle.cli import main
from vesicle.errors import ParameterError
from vesicle.filaments import rod, special_points
from vesicle.filaments.rod import branches as rod_branches
from vesicle.filaments.rod import continuation as rod_continuation
from vesicle.filaments.rod import measures as rod_measures
from vesicle.filaments.rod import relaxation as rod_relaxation
from vesicle.model.datasets import STATUS_FLAGS, status_code
from vesicle.model.dynamics import Problem
from vesicle.model.gauge import EQUAL
from vesicle.model.geometry import Contour
from vesicle.model.limits import bulb_and_tube, capped_cylinder_ell
from vesicle.model.shapes import asymmetric, resample, spheroid
from vesicle.solvers.integrators import Result

V = 0.7
CONVERGED = status_code("converged")


def av(ell=None, v=V):
    return Problem(mode="area_volume", v=v, rod=ell)


def mirrored(c: Contour) -> Contour:
    """The mirror image about z = 0, nodes renumbered from the new bottom pole."""
    return Contour(c.rho[::-1].copy(), -c.z[::-1].copy())


ELLS60 = np.round(np.arange(3.5, 5.61, 0.1), 10)


@pytest.fixture(scope="module")
def branches60():
    """The branch file at v = 0.7, N = 60, with states from below the free length past
    ℓ_c."""
    return rod_branches.compute(V, n=60, tol=1e-8, targets=ELLS60)


@pytest.fixture(scope="module")
def branch60(branches60):
    """Its symmetric states on the grid."""
    return rod_branches.grid(branches60, ELLS60, ["symmetric"])["symmetric"]


# ----------------------------------------------------------------------------- geometry


def two_tube_contour(n, bulb=0.8, tube=0.12, ell=6.0):
    """A sphere with a capped tube along +z and one along −z (smooth union)."""
    z_cap = 0.5 * ell - tube

    def curve(t):
        z = 0.5 * ell * np.cos(np.pi * (1.0 - t))
        rb = np.sqrt(np.maximum(bulb**2 - z**2, 0.0))
        a = np.abs(z)
        rt = np.where(a <= z_cap, tube, np.sqrt(np.maximum(tube**2 - (a - z_cap) ** 2, 0.0)))
        return (rb**6 + rt**6) ** (1 / 6), z

    return resample(curve, n)


def fake_result(contour, force=1.0, mode="area_volume"):
    problem = Problem(mode=mode, v=V if mode == "area_volume" else None, rod=4.0)
    return Result(
        contour=contour,
        problem=problem,
        multipliers={"sigma": 1.0, "pressure": 0.0, "rod_force": 4 * math.pi * force},
        method="fast",
        status="converged",
        residual=0.0,
        steps=0,
        sim_time=0.0,
        wall_time=0.0,
        tol=1e-8,
    )


def test_classifier_on_constructed_shapes():
    """Elongated prolate, two tubes, one tube, and free, from their definitions."""
    assert rod.classify(fake_result(spheroid(120, 0.7))) == "elongated"
    assert rod.classify(fake_result(two_tube_contour(160))) == "symmetric_protrusions"
    one = rod.bulb_tube_start(160, 0.7, 6.0)
    assert rod.classify(fake_result(one)) == "asymmetric_protrusion"
    assert rod.classify(fake_result(mirrored(one))) == "asymmetric_protrusion"
    assert rod.classify(fake_result(one, force=0.0)) == "free"
    attrs = rod.morphology_attrs()
    assert attrs["flag_meanings"].split() == list(rod.MORPHOLOGIES)


def test_neck_is_read_between_the_nodes():
    """The neck sits where C2 crosses −NECK_C2, linearly between the nodes before the first
    two below it; a single node below (a kink) is no neck."""
    n = 40
    rho = np.linspace(0.0, 1.0, n + 1) ** 2
    z = np.linspace(0.0, 2.0, n + 1)
    c2 = np.full(n + 1, 0.1)
    c2[10:12] = [-0.05, 0.0]  # one node below the threshold
    assert rod_measures._neck(rho, z, c2) is None
    c2[9:14] = [0.0, -0.03, -0.05, -0.03, 0.0]
    neck = rod_measures._neck(rho, z, c2)
    t = rod.NECK_C2 / 0.03
    assert neck[0] == pytest.approx(rho[9] + t * (rho[10] - rho[9]), abs=1e-12)
    assert neck[1] == pytest.approx(z[9] + t * (z[10] - z[9]), abs=1e-12)
    assert neck[2] == 10


def test_morphology_of_a_shape_near_the_aspect_threshold_does_not_depend_on_n():
    """v = 0.8, ℓ = 4.0 (symmetric): neck aspect 1.491 at every N from 96 on, just under
    TUBE_ASPECT; read at the first node below the C2 threshold it was 1.496 / 1.574 /
    1.497 at N = 96 / 120 / 160, and the label alternated."""
    labels = {
        n: rod.classify(rod.relax_rod(Problem(mode="area_volume", v=0.8, rod=4.0), n=n))
        for n in (96, 120, 160)
    }
    assert set(labels.values()) == {"elongated"}, labels


def test_asymmetry_measure():
    """Zero (round-off) for mirror-symmetric contours, positive for a pear, and invariant
    under mirroring."""
    for c in (spheroid(60, 0.7), two_tube_contour(80)):
        assert rod.asymmetry(c.geometry()) < 1e-12
    pear = asymmetric(60, 0.7)
    a = rod.asymmetry(pear.geometry())
    assert a > 0.02
    assert rod.asymmetry(mirrored(pear).geometry()) == pytest.approx(a, rel=1e-10)
    assert rod.centroid_offset(mirrored(pear).geometry()) == pytest.approx(
        -rod.centroid_offset(pear.geometry()), rel=1e-8
    )


@settings(max_examples=15, deadline=None)
@given(amp=st.floats(0.05, 0.3), v=st.floats(0.6, 0.85))
def test_asymmetry_and_morphology_are_mirror_invariant(amp, v):
    c = asymmetric(40, v, amp)
    g, gm = c.geometry(), mirrored(c).geometry()
    assert rod.asymmetry(gm) == pytest.approx(rod.asymmetry(g), rel=1e-9, abs=1e-14)
    assert rod.protrusions(gm) == rod.protrusions(g)[::-1]


def test_axial_first_integral_vanishes_on_a_sphere_under_laplace_pressure():
    """Sphere of radius 1 with σ and p = −2σ (Laplace): no axial force anywhere."""
    theta = math.pi * (1 - np.arange(61) / 60)
    res = fake_result(Contour(np.sin(theta), np.cos(theta)), force=0.0)
    res.multipliers.update(sigma=40.0, pressure=-80.0)
    assert np.max(np.abs(rod.axial_force(res))) < 1e-6  # fourth-order stencils, σ = 40


def test_bulb_tube_start_geometry():
    c = rod.bulb_tube_start(60, 0.7, 6.5)
    g = c.geometry()
    assert g.pole_distance == pytest.approx(6.5, rel=1e-10)
    assert g.area == pytest.approx(4 * math.pi, rel=1e-9)
    assert abs(g.reduced_volume - 0.7) < 0.1


# ----------------------------------------------------------------------------- physics


def test_short_rod_free_and_same_shape_from_either_start():
    """A rod shorter than the free prolate carries no force, and the symmetric and
    asymmetric starts give the same mirror-symmetric shape (Sec. 3)."""
    out = {}
    for init in ("prolate", "asymmetric"):
        r = rod.relax_rod(av(3.0), init=init, n=48, tol=1e-8)
        a = rod.analyse(r)
        assert r.converged
        assert a["force"] == 0.0
        assert a["morphology"] == "free"
        assert a["pole_separation"] > 3.0
        assert a["asymmetry"] < 1e-9
        out[init] = r
    g1, g2 = out["prolate"].geometry, out["asymmetric"].geometry
    assert out["prolate"].energy == pytest.approx(out["asymmetric"].energy, abs=1e-8)
    assert np.max(np.abs(g1.rho - g2.rho)) < 1e-5


def test_rod_just_past_free_length_gives_symmetric_shape_from_either_start():
    """ℓ = 4.2 < ℓ_c: the pear start also ends mirror-symmetric (same energy, force)."""
    a = rod.relax_rod(av(4.2), init="prolate", n=48)
    b = rod.relax_rod(av(4.2), init="asymmetric", n=48)
    assert a.converged and b.converged
    assert rod.analyse(b)["asymmetry"] < 1e-8
    assert b.energy == pytest.approx(a.energy, abs=1e-8)
    assert rod.analyse(b)["morphology"] == "elongated"


def test_branch_force_nonnegative_zero_below_free_length(branch60):
    ds = branch60
    assert (ds["status"] == CONVERGED).all()
    f = ds["force"].values
    free_len = ds.attrs["free_pole_distance"]
    assert np.all(f >= 0.0)
    below = ds["ell"].values <= free_len
    assert below.any() and (~below).any()
    assert np.all(f[below] == 0.0)
    assert np.all(f[~below] > 0.0)
    assert np.all(ds["morphology"].values[below] == rod.MORPHOLOGIES.index("free"))
    np.testing.assert_allclose(ds["pole_distance"].values[below], free_len)
    np.testing.assert_allclose(ds["pole_distance"].values[~below], ds["ell"].values[~below])
    # the f = 0 boundary lies a little off the capped cylinder of v = 0.7 (Fig. 2b)
    assert abs(free_len - capped_cylinder_ell(V)) < 0.2
    # force rises monotonically along the branch
    assert np.all(np.diff(f[~below]) > 0)
    # mirror-symmetric to the round-off of the Newton solve, which grows with the
    # grading of the nodes toward the poles (chords down to 2 % of the longest here)
    assert np.all(ds["asymmetry"].values < 1e-8)


def test_critical_length_near_paper_value(branches60, branch60):
    """ℓ_c = 4.6 at v = 0.7 (Fig. 2c): the located protrusion of the symmetric branch
    within 0.15 of it at N = 60, and the morphology of the grid states changing at it."""
    ell_c = special_points.rod_points(branches60)["ell_protrusion"]
    assert abs(ell_c - 4.6) < 0.15, ell_c
    morph = branch60["morphology"].values
    ell = branch60["ell"].values
    assert morph[ell < 4.45].max() <= rod.MORPHOLOGIES.index("elongated")
    assert np.all(morph[ell > 4.75] == rod.MORPHOLOGIES.index("symmetric_protrusions"))


def test_force_estimates_agree_where_poles_are_smooth():
    """Before protrusion (3.9 ≤ ℓ ≤ 4.3, N = 120): 2 dE/dℓ and Eq. 15 within 8 % of the
    axial first integral, the multiplier within 15 % of it (its bias) and within 20 % of
    2 dE/dℓ; the energy estimate converges toward the axial one with N."""
    ells = [3.9, 4.1, 4.3]
    fine = rod_branches.on_grid(V, ells, n=120)
    coarse = rod_branches.on_grid(V, ells, n=60)
    assert (fine["status"] == CONVERGED).all()
    ax = fine["force_axial"].values
    assert np.all(ax > 0)
    np.testing.assert_allclose(fine["force_energy"].values, ax, rtol=0.08)
    np.testing.assert_allclose(fine["force_eq15"].values, ax, rtol=0.08)
    # the reported force is 2 dG/dℓ where the rod pushes
    np.testing.assert_array_equal(fine["force"].values, fine["force_energy"].values)
    np.testing.assert_allclose(fine["force_multiplier"].values, ax, rtol=0.15)
    # multiplier (≈ +7 %) against 2 dE/dℓ: 20 %
    mult = fine["force_multiplier"].values
    np.testing.assert_allclose(mult, fine["force_energy"].values, rtol=0.2)
    err_fine = np.abs(fine["force_energy"] - fine["force_axial"]).values
    err_coarse = np.abs(coarse["force_energy"] - coarse["force_axial"]).values
    assert np.all(err_fine < err_coarse)
    np.testing.assert_allclose(fine["rho1"].values, fine["rho2"].values / 2, rtol=0.1)


def test_force_is_twice_energy_slope_on_the_tube_branch():
    """Past ℓ_c (ℓ = 6, one tube, N = 60): 2 dE/dℓ within 3 % of the axial first integral."""
    ds = rod_branches.on_grid(V, [5.8, 6.0], init="asymmetric", n=60)
    assert (ds["one_tube_branch"] == 1).all()
    np.testing.assert_allclose(ds["force_energy"], ds["force_axial"], rtol=0.03)


def test_asymmetric_shape_has_lower_energy_past_critical_length():
    """v = 0.7, ℓ = 6 (N = 60): one tube, lower in energy than two tubes (Fig. 2a)."""
    sym = rod.relax_rod(av(6.0), init="prolate", n=60)
    asym = rod.relax_rod(av(6.0), init="asymmetric", n=60)
    assert sym.converged and asym.converged
    a_sym, a_asym = rod.analyse(sym), rod.analyse(asym)
    assert a_sym["morphology"] == "symmetric_protrusions"
    assert a_asym["morphology"] == "asymmetric_protrusion"
    # the symmetric start stays symmetric to the Newton round-off, which grows with the
    # grading toward the loaded poles (1.0e-9 measured at N = 60): far below the one tube's
    assert a_sym["asymmetry"] < 1e-8 < 0.05 < a_asym["asymmetry"]
    assert asym.energy < sym.energy - 0.005
    assert asym.geometry.reduced_volume == pytest.approx(V, abs=1e-9)


def test_fixed_pressure_force_rises_to_a_maximum_then_falls():
    """p = −80, area fixed (Fig. 1), N = 60: f(ℓ) has an interior maximum; it falls by
    more than 3 % toward the tether force √(2σ)/2 by ℓ = 5; 2 dG/dℓ (with pV) agrees
    with the axial force to 8 % (to 2 % near the maximum)."""
    ells = np.round(np.arange(2.2, 5.01, 0.2), 10)
    ds = rod_branches.on_grid(None, ells, n=60, pressure=-80.0)
    assert (ds["status"] == CONVERGED).all()
    for name in ("force", "force_axial"):
        f = ds[name].values
        k = int(np.argmax(f))
        assert 0 < k < len(f) - 1, name
        assert np.all(np.diff(f[: k + 1]) > 0)
        assert f[-1] < 0.97 * f[k]
    np.testing.assert_allclose(
        ds["force_energy"], ds["force_axial"], rtol=0.08
    )  # N = 60: up to 7 % near the sphere
    tether = math.sqrt(2 * ds["sigma"].values[-1]) / 2
    assert ds["force_axial"].values[-1] == pytest.approx(tether, rel=0.1)
    assert ds["morphology"].values[-1] == rod.MORPHOLOGIES.index("symmetric_protrusions")


def test_long_rod_bulb_and_tube_radii_approach_sec3():
    """One tube at v = 0.7, N = 60: bulb radius → v^(1/3), tube radius →
    2(1 − v^(2/3))/ℓ′ with ℓ′ = ℓ − 2 v^(1/3), both errors shrinking with ℓ (≈ 1/ℓ′),
    within 11 % and 15 % at ℓ = 8 (the bulb radius converged in N is 10.0 % short of
    v^(1/3) there, N = 240: the tube's volume, tests/test_rod_tubes.py)."""
    bulb_err, tube_err = [], []
    for ell in (6.0, 7.0, 8.0):
        r = rod.relax_rod(av(ell), init="asymmetric", n=60)
        a = rod.analyse(r)
        assert a["morphology"] == "asymmetric_protrusion"
        bulb, tube = bulb_and_tube(V, ell - 2 * V ** (1 / 3))
        bulb_err.append(abs(a["bulb_radius"] / bulb - 1))
        tube_err.append(abs(a["tube_radius"] / tube - 1))
    assert bulb_err[0] > bulb_err[1] > bulb_err[2]
    assert tube_err[0] > tube_err[1] > tube_err[2]
    assert bulb_err[2] < 0.11 and tube_err[2] < 0.15


def test_explicit_scheme_reaches_the_same_state():
    """The paper's explicit scheme (poles pushed in stages) at N = 24 gives the Newton
    state: energy to 1e-6, axial force to 1e-4."""
    # the same discretisation: Eq. 10 keeps the explicit scheme's nodes at equal chords
    fast_r = rod.relax_rod(replace(av(4.8), gauge=EQUAL), n=24, tol=1e-6)
    expl = rod.relax_rod(av(4.8), n=24, method="explicit", tol=1e-6, max_wall=900)
    assert expl.converged, expl.message
    assert expl.method == "explicit"
    assert expl.energy == pytest.approx(fast_r.energy, abs=1e-6)
    ax_expl = rod.analyse(expl, force_energy=math.nan)["force_axial"]
    assert ax_expl == pytest.approx(rod.analyse(fast_r)["force_axial"], abs=1e-4)


# ----------------------------------------------------------------------------- datasets


def test_branch_dataset_explains_itself(branch60):
    ds = branch60
    assert set(ds.dims) == {"ell", "s"}
    for name in (
        "energy",
        "force",
        "force_eq15",
        "force_energy",
        "force_axial",
        "pole_distance",
        "asymmetry",
        "morphology",
        "status",
        "residual",
        "steps",
        "wall_time",
        "sigma",
        "pressure",
        "rho",
        "z",
        "rho1",
        "rho2",
    ):
        assert name in ds, name
    for name in [*ds.data_vars, *ds.coords]:
        assert "units" in ds[name].attrs and "long_name" in ds[name].attrs, name
    assert ds["status"].dtype == np.int8 and ds["morphology"].dtype == np.int8
    assert ds["status"].attrs["flag_meanings"].split() == list(STATUS_FLAGS)
    assert ds["morphology"].attrs["flag_meanings"].split() == list(rod.MORPHOLOGIES)
    assert ds["rho"].dims == ("ell", "s")
    for key in ("N", "tol", "v", "init", "vesicle_version", "git_commit"):
        assert key in ds.attrs, key
    assert ds.attrs["N"] == 60


def test_branch_roundtrips_through_netcdf(tmp_path, branch60):
    from vesicle.model.datasets import write_netcdf

    path = write_netcdf(branch60, tmp_path / "b.nc")
    with xr.open_dataset(path) as back:
        np.testing.assert_array_equal(back["morphology"].values, branch60["morphology"].values)
        np.testing.assert_allclose(back["force"].values, branch60["force"].values)


def test_a_failure_on_the_branch_is_recorded_and_the_grid_goes_on(monkeypatch):
    """The equations failing for 4.19 <= ℓ <= 4.21 (an injected error): the continuation
    steps over the window (its predictor lands beyond it), the rod length inside it gets
    status ``not_converged`` with the reason (its target and the solve from the nearest
    state both fail), the others keep their states, and nothing raises."""
    residual = rod_continuation._RodSystem.residual

    def failing_residual(self, x, ell):
        if 4.19 <= ell <= 4.21:
            raise FloatingPointError("injected failure")
        return residual(self, x, ell)

    monkeypatch.setattr(rod_continuation._RodSystem, "residual", failing_residual)
    ds = rod_branches.on_grid(V, [3.0, 4.0, 4.2, 4.4], n=40, max_wall=60)
    status = ds["status"].values
    assert status.tolist() == [CONVERGED, CONVERGED, status_code("not_converged"), CONVERGED]
    assert np.isnan(ds["energy"].values[2]) and np.isfinite(ds["energy"].values[3])
    notes = json.loads(ds.attrs["point_messages"])
    assert list(notes) == ["4.2"]


def test_unsorted_grid_keeps_its_order():
    ds = rod_branches.on_grid(V, [4.2, 3.0, 4.0], n=40)
    assert ds["ell"].values.tolist() == [4.2, 3.0, 4.0]
    assert ds["force"].values[1] == 0.0 and ds["force"].values[0] > ds["force"].values[2] > 0


def test_cli_reports_rod_measurements(capsys):
    assert main(["relax", "--v", "0.7", "--rod", "4.2", "--n", "40", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    for key in ("force", "force_eq15", "rho1", "rho2", "pole_separation", "morphology"):
        assert key in data, key
    assert data["morphology"] == "elongated"
    assert data["force"] > 0 and data["pole_separation"] == pytest.approx(4.2)


def test_resolution_check_compares_the_independent_force_estimates():
    assert rod.resolution(30.0, 28.0, 0.01, 28.1) == ""  # within 2 % of the force
    why = rod.resolution(40.7, -51.8, 0.01, 73.6)  # v = 0.95, l = 7, N = 120
    assert "2 dG/dl" in why
    assert "varies" in rod.resolution(36.0, 30.0, 48.3)  # the first integral not constant
    assert rod.resolution(0.0, 1e-6, 1e-6) == ""  # a free vesicle
    assert "released" in rod.resolution(0.0, 13.7, 0.14)


@pytest.mark.parametrize(
    ("n", "status", "words"),
    [(40, "unresolved", "2 dG/dl"), (80, "converged", ""), (160, "converged", "")],
)
def test_a_tube_the_grid_does_not_resolve_is_flagged(capsys, n, status, words):
    """v = 0.9, l = 6: at N = 40 the held state's axial force (12.70) and 2 dG/dl (14.07)
    part by 10 %, so the state is flagged; from N = 80 on the estimates agree within 2 %
    (axial force 14.69 at N = 80, 14.51 at N = 160; the same relax, only N changes)."""
    assert main(["relax", "--v", "0.9", "--rod", "6", "--n", str(n), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["converged"] is True
    assert data["status"] == status
    assert (words in data["resolution"]) if words else data["resolution"] == ""


def test_thin_tubes_near_the_sphere_are_resolved_at_n120(capsys):
    """v = 0.95, l = 6: two tubes of radius ≈ 0.017, thinner than π/N = 0.026 at N = 120,
    held by a pushing rod; the graded gauge resolves them (the force estimates agree) and
    the energy at N = 120 is within 1e-4 of the one at N = 240, the force within 1 %."""
    out = {}
    for n in (120, 240):
        assert main(["relax", "--v", "0.95", "--rod", "6", "--n", str(n), "--json"]) == 0
        out[n] = json.loads(capsys.readouterr().out)
        assert out[n]["status"] == "converged" and out[n]["resolution"] == ""
        assert out[n]["morphology"] == "symmetric_protrusions"
        assert out[n]["tube_radius"] < math.pi / 120
    assert out[120]["energy"] == pytest.approx(out[240]["energy"], rel=1e-4)
    assert out[120]["force"] == pytest.approx(out[240]["force"], rel=1e-2)


@pytest.mark.parametrize(("ell", "init"), [(4.6, "prolate"), (6.0, "asymmetric")])
def test_rod_energy_converges_at_fourth_order_on_the_point_load_gauge(ell, init):
    """v = 0.7, the symmetric state at l = 4.6 and the one-tube state at l = 6, each
    relaxed from its start at N = 120, 160, 240: the observed order of the energy (p of
    E(N) = E∞ − C N^−p through the three) is above 3.5 (3.91 and 3.78; 3.95 and 3.82 from
    N = 120, 240, 480, README), that of a grading toward the loaded poles whose strength b
    is the same at every N ≥ 120.  With b ∝ 1/N there (the graded region shrinking at a
    fixed spacing in log ρ) both orders are 2.98."""
    ns = (120, 160, 240)
    energy = []
    for n in ns:
        res = rod.relax_rod(av(ell), init=init, n=n)
        assert res.converged
        energy.append(rod.analyse(res)["energy"])
    d1, d2 = energy[1] - energy[0], energy[2] - energy[1]
    assert d1 > 0.0 and d2 > 0.0  # from below, monotone

    def ratio(p):
        return (ns[0] ** -p - ns[1] ** -p) / (ns[1] ** -p - ns[2] ** -p)

    assert d1 / d2 > ratio(3.5)  # the ratio grows with p


@pytest.mark.slow
def test_one_tube_near_the_sphere_from_the_asymmetric_start(capsys):
    """v = 0.95, l = 6, N = 120: the bulb-and-tube seeds do not converge there; the relax
    falls back on the branch switched at the symmetric branch point, as the sweep does, and
    finds the one-tube state, lower than the symmetric one."""
    energy = {}
    for init in ("prolate", "asymmetric"):
        argv = ["relax", "--v", "0.95", "--rod", "6", "--n", "120", "--init", init, "--json"]
        assert main(argv) == 0
        data = json.loads(capsys.readouterr().out)
        assert data["status"] == "converged"
        energy[init] = data["energy"]
    assert data["morphology"] == "asymmetric_protrusion"
    assert energy["asymmetric"] < energy["prolate"] - 0.01


# ----------------------------------------------------------------------------- bad input


@pytest.mark.parametrize("ell", [0.0, -1.0, math.nan, math.inf])
def test_bad_rod_length_raises(ell):
    with pytest.raises(ParameterError) as err:
        rod_branches.on_grid(V, [4.0, ell], n=40)
    assert err.value.name == "ell"
    with pytest.raises(ParameterError) as err:
        rod.relax_rod(av(4.0), n=40, init="nope")
    assert err.value.name == "init"
    with pytest.raises(ParameterError) as err:
        Problem(mode="area_volume", v=V, rod=ell)
    assert err.value.name == "ell"


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"init": "sideways"}, "init"),
        ({"n": 41}, "N"),
        ({"tol": -1.0}, "tol"),
        ({"max_wall": 0.0}, "max_wall"),
        ({"pressure": -80.0}, "pressure"),
    ],
)
def test_bad_branch_arguments_raise(kwargs, name):
    with pytest.raises(ParameterError) as err:
        rod_branches.on_grid(V, [4.0], **kwargs)
    assert err.value.name == name


def test_bad_point_arguments_raise():
    with pytest.raises(ParameterError) as err:
        rod.relax_rod(av(None), n=40)
    assert err.value.name == "rod"
    with pytest.raises(ParameterError) as err:
        rod.relax_rod(av(4.0), n=40, method="implicit")
    assert err.value.name == "method"
    with pytest.raises(ParameterError) as err:
        rod_branches.on_grid(None, [4.0], n=40)
    assert err.value.name == "v"
    with pytest.raises(ParameterError) as err:
        rod_branches.on_grid(1.5, [4.0], n=40)
    assert err.value.name == "v"


def test_a_run_out_of_steps_goes_on_from_its_last_point(monkeypatch):
    """relax_rod: a continuation run that ends short of the rod by its step budget (here
    after two steps) is continued from its last point with its tangent, and reaches the
    same state."""
    problem = Problem(mode="area_volume", v=V, rod=4.4)
    full = rod.relax_rod(problem, init="prolate", n=40)
    monkeypatch.setattr(rod_continuation, "MAX_POINTS", 2)
    monkeypatch.setattr(rod_relaxation, "RESTARTS", 40)
    short = rod.relax_rod(problem, init="prolate", n=40)
    assert full.converged and short.converged, short.message
    assert short.geometry.pole_distance == pytest.approx(4.4, abs=1e-8)
    assert short.energy == pytest.approx(full.energy, rel=1e-8)


def test_one_tube_state_balances_its_poles_not_its_body():
    """v = 0.7, ℓ = 6, one tube, N = 120: the centre is pinned by the imbalance of the two
    pole forces, not by a body force, so the axial first integral is constant along the
    meridian to 1e-3 of its value (a rigid drift left a spread of 8.6e-3 and σ converging
    at first order) and agrees with 2 dG/dℓ to 1e-4."""
    res = rod.relax_rod(av(6.0), init="asymmetric", n=120)
    assert res.converged, res.message
    assert res.problem.multipliers()[-1] == "pole_imbalance"
    assert "drift" not in res.multipliers
    a = rod.analyse(res)
    assert a["morphology"] == "asymmetric_protrusion"
    assert a["force_axial_spread"] < 1e-3 * a["force_axial"]
    assert a["force_energy"] == pytest.approx(a["force_axial"], rel=1e-4)
    assert a["force"] == a["force_energy"]
    # the imbalance is a lattice effect of the point loads: small against the rod force
    assert abs(res.multipliers["pole_imbalance"]) < 3e-3 * res.multipliers["rod_force"]
    # the paper's explicit scheme keeps the rigid drift
    assert res.problem.multipliers(explicit=True)[-1] == "drift"


def test_a_rod_length_the_branch_file_does_not_store_is_solved_from_its_nearest_state(
    branches60,
):
    """A grid value that is not a stored target is one corrector solve at fixed ℓ from the
    nearest stored state of its branch: with the targets at ℓ = 4.9 removed from the
    branch file, the grid state there is the same to 1e-8 in energy, on the symmetric and
    on the one-tube branch."""
    full = rod_branches.grid(branches60, [4.9], rod.BRANCH_INITS)
    ell = branches60["ell"].values
    kind = branches60["kind"].values.astype(str)
    keep = ~((np.abs(ell - 4.9) < 1e-9) & (kind == "target"))
    thinned = branches60.isel(point=np.flatnonzero(keep))
    sym = rod_branches.grid(thinned, [4.9], ["symmetric"])["symmetric"]
    assert int(sym["status"][0]) == CONVERGED
    assert float(sym["energy"][0]) == pytest.approx(float(full["symmetric"]["energy"][0]), abs=1e-8)
    one = rod_branches.solve_missing(thinned, "one_tube", 4.9)
    assert one is not None and float(one["asymmetry"]) > rod.ASYMMETRY_THRESHOLD
    assert float(one["energy"]) == pytest.approx(float(full["asymmetric"]["energy"][0]), abs=1e-8)
