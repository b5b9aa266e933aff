"""Spontaneous curvature c0 (Eq. 1, (κ/2)∮(H − c0)² dA): exact checks on the sphere, the
first integral of the shape equation with c0, the force estimates at c0 ≠ 0, and a walk
over every command and family that accepts --c0.

Conventions checked here: E_total = E + σA + pV is stationary, with σ the tension of Eq. 1
(the one :mod:`vesicle.model.dynamics` reports; the paper's Eq.-5 tension is σ + c0²/2) and p
the pressure multiplier (κ = R0 = 1).  On the unit sphere the shape equation reads
2c0 − c0² − 2σ − p = 0, i.e. p + 2σ = c0(2 − c0) (p + 2σ' = 2c0 in Eq.-5 terms).
"""

import json
import math

import numpy as np
import pytest
import xarray as xr

from vesicle import cli
from vesicle.errors import ParameterError
from vesicle.filaments import phase_boundaries as boundaries
from vesicle.filaments import ring, rod
from vesicle.filaments.ring import branches as ring_branches
from vesicle.impurities.spectra import shape_spectrum
from vesicle.model.dynamics import Problem, bending_velocity
from vesicle.model.gauge import POINT_LOAD
from vesicle.model.geometry import Contour
from vesicle.model.shapes import initial_shape, legendre, sphere, spheroid
from vesicle.solvers import sectors as mirror
from vesicle.solvers.integrators import Result, fast

V = 0.7


def eq25_rate(l: int, c0: float, p: float) -> float:
    """M_rr of Eq. 25 with the c0 term: the growth rate of P_l on the sphere at fixed area
    and pressure, −(l+2)(l−1)(l(l+1) − p/2 − c0)."""
    return -(l + 2) * (l - 1) * (l * (l + 1) - p / 2 - c0)


# --------------------------------------------------------------------- the sphere, exactly


@pytest.mark.parametrize("c0", [-1.5, 1.0, 3.0])
def test_sphere_energy_at_fixed_area_is_quarter_of_two_minus_c0_squared(c0):
    """The sphere of area 4π relaxed at fixed area (pressure 0) has E = (2 − c0)²/4 in
    8πκ: (κ/2)(2 − c0)² 4π.  The error falls at fourth order with N (the stencils')."""
    err = []
    for n in (24, 48, 96):
        res = fast(Problem(mode="area_pressure", pressure=0.0, c0=c0), sphere(n))
        assert res.converged
        err.append(abs(res.energy - (2.0 - c0) ** 2 / 4.0))
    assert err[-1] < 1e-7
    assert math.log2(err[0] / err[1]) > 3.5 and math.log2(err[1] / err[2]) > 3.5


@pytest.mark.parametrize(("c0", "p"), [(1.0, 0.0), (1.0, -20.0), (-2.0, 5.0), (3.0, 10.0)])
def test_sphere_tension_at_fixed_area_and_pressure(c0, p):
    """At fixed area and pressure the shape equation on the unit sphere gives
    σ = (c0(2 − c0) − p)/2, the σ of Eq. 1 (the Eq.-5 tension σ + c0²/2 = c0 − p/2)."""
    res = fast(Problem(mode="area_pressure", pressure=p, c0=c0), sphere(48))
    assert res.converged
    assert res.sigma == pytest.approx((c0 * (2.0 - c0) - p) / 2.0, abs=1e-5)
    assert res.sigma + c0**2 / 2 == pytest.approx(c0 - p / 2, abs=1e-5)


@pytest.mark.parametrize("c0", [1.0, -1.5, 3.0])
def test_shape_equation_on_the_sphere_fixes_p_plus_two_sigma(c0):
    """On the unit sphere σ and p enter v_n only as σH + p = 2σ + p, and the bending part
    of v_n is 2c0 C1C2 − c0²H/2 = c0(2 − c0) at every node: so p + 2σ = c0(2 − c0) at
    fixed area and volume as well.  The discrete value converges at fourth order."""
    err = []
    for n in (24, 48, 96):
        geo = sphere(n).geometry()
        err.append(float(np.max(np.abs(bending_velocity(geo, c0) - c0 * (2.0 - c0)))))
    assert err[-1] < 1e-5 * max(1.0, abs(c0))
    assert math.log2(err[0] / err[1]) > 3.5 and math.log2(err[1] / err[2]) > 3.5


@pytest.mark.parametrize("c0", [0.0, 1.0, -1.0])
def test_multipliers_at_fixed_area_and_volume_near_the_sphere(c0):
    """At v = 1 the constraint gradients of A and V are parallel on the sphere and only
    p + 2σ is fixed; the near-spherical equilibria (v → 1, the P_2 deformation of
    amplitude ε ∝ √(1 − v)) fix both: their P_2 equation needs the rate of Eq. 25 to
    vanish, 6 − p/2 − c0 = 0, so p → 12 − 2c0 and σ → (c0(2 − c0) − p)/2 =
    −6 + 2c0 − c0²/2 (σ of Eq. 1).  The prolate and the oblate (ε of either sign) leave
    them at O(ε) on opposite sides, their mean at O(ε²) = O(1 − v) (N = 48)."""
    sigma_lim, p_lim = -6.0 + 2.0 * c0 - c0**2 / 2.0, 12.0 - 2.0 * c0
    dev = {}
    for v in (0.999, 0.9996):
        d = []
        for init in ("prolate", "oblate"):
            res = fast(Problem(mode="area_volume", v=v, c0=c0), spheroid(48, v, init))
            assert res.converged
            d.append((res.sigma - sigma_lim, res.pressure - p_lim))
        dev[v] = np.array(d)
    half = {v: np.abs(d[0] - d[1]) / 2.0 for v, d in dev.items()}  # the O(ε) part
    assert np.all(half[0.9996] < 0.7 * half[0.999])  # ε ratio √0.4 = 0.63
    mean = {v: np.abs(d.mean(axis=0)) for v, d in dev.items()}  # the O(ε²) part
    assert np.all(mean[0.9996] < 5e-3)
    assert np.all(mean[0.9996] < 0.5 * mean[0.999])  # 1 − v ratio 0.4


@pytest.mark.parametrize(("c0", "p"), [(1.0, 0.0), (3.0, -20.0), (7.0, 0.0), (-2.0, 5.0)])
def test_sphere_stability_with_c0_is_eq25(c0, p):
    """mirror.linear_stability at the sphere (fixed area, pressure p, spontaneous curvature
    c0): the growth rates are M_rr = −(l+2)(l−1)(l(l+1) − p/2 − c0) of Eq. 25, even l
    mirror-symmetric; at p = 0 the sphere loses stability to P_2 for c0 > 6 (c0 = 7:
    μ_2 = +4)."""
    res = fast(Problem(mode="area_pressure", pressure=p, c0=c0), sphere(32))
    assert res.converged
    st = mirror.linear_stability(res)
    expected = sorted((eq25_rate(l, c0, p) for l in (2, 3, 4)), reverse=True)
    for j, mu in enumerate(expected):
        assert st.rates[j] == pytest.approx(mu, rel=5e-3, abs=0.02)
    unstable = 6.0 - p / 2.0 - c0 < 0.0
    assert st.stable == (0 if unstable else 1)


def _mode_rate(l: int, c0: float, p: float, n: int = 32) -> float:
    """Measured rate of a P_l deformation of amplitude 1e-4 of the sphere in a
    time-accurate run (fixed area, pressure p, spontaneous curvature c0), the unperturbed
    run subtracted.  The amplitude is small because the growing mode's rate moves at first
    order in it (l = 2, c0 = 7: 4.095, 4.036, 4.019 at 1e-3, 3e-4, 1e-4)."""
    beta = eq25_rate(l, c0, p)
    t_end = 1.2 / abs(beta)
    problem = Problem(mode="area_pressure", pressure=p, c0=c0)

    def run(contour):
        ts, amps = [], []

        def obs(t, rho, z, lam):
            ts.append(t)
            amps.append(shape_spectrum(rho, z, l)[l])

        fast(
            problem,
            contour,
            dt_fixed=0.005 / abs(beta),
            max_time=t_end,
            observer=obs,
            stop_at_tol=False,
        )
        return np.array(ts), np.array(amps)

    t, a = run(legendre(n, {l: 1e-4}))
    _, a0 = run(sphere(n))
    return float(np.polyfit(t, np.log(np.abs(a - a0)), 1)[0])


@pytest.mark.parametrize(("l", "c0"), [(2, 1.0), (3, 4.0), (2, 7.0)])
def test_time_accurate_mode_rates_with_c0(l, c0):
    """The dynamics itself (not its linearisation): a P_l deformation decays, or grows
    (l = 2, c0 = 7 > 6), at the rate of Eq. 25 with the c0 term, to 1 % (the implicit
    Euler steps of 0.005/|μ| account for 0.3 %)."""
    assert _mode_rate(l, c0, 0.0) == pytest.approx(eq25_rate(l, c0, 0.0), rel=0.01)


# ----------------------------------------------------------------- free shapes: dE/dv = −p/6


@pytest.mark.parametrize("c0", [0.0, 1.0, -1.0])
@pytest.mark.parametrize("init", ["prolate", "oblate"])
def test_free_energy_slope_in_v_is_the_pressure(c0, init):
    """E + σA + pV stationary at fixed area: dE_phys/dV = −p.  With E in 8πκ and
    V = 4πv/3 that is dE/dv = −p/6 (2 dE/dv = −p/3); central differences over v ± 0.002 at
    v = 0.8, N = 80, to 1e-4 (3e-5 measured; the gap falls with N)."""
    v, h, n = 0.8, 0.002, 80
    mid = fast(Problem(mode="area_volume", v=v, c0=c0), initial_shape(init, n, v))
    assert mid.converged
    e = []
    for vv in (v - h, v + h):
        r = fast(Problem(mode="area_volume", v=vv, c0=c0), mid.contour, multipliers=mid.multipliers)
        assert r.converged
        e.append(r.energy)
    dedv = (e[1] - e[0]) / (2.0 * h)
    assert dedv == pytest.approx(-mid.pressure / 6.0, rel=1e-4)


# ------------------------------------------------------- the first integral with c0


def _sphere_result(c0: float, sigma: float, pressure: float, n: int = 60) -> Result:
    theta = math.pi * (1 - np.arange(n + 1) / n)
    return Result(
        contour=Contour(np.sin(theta), np.cos(theta)),
        problem=Problem(mode="area_volume", v=1.0, c0=c0, rod=2.0),
        multipliers={"sigma": sigma, "pressure": pressure, "rod_force": 0.0},
        method="fast",
        status="converged",
        residual=0.0,
        steps=0,
        sim_time=0.0,
        wall_time=0.0,
        tol=1e-8,
    )


@pytest.mark.parametrize("c0", [1.0, -2.0, 3.0])
def test_axial_first_integral_vanishes_on_the_sphere_with_c0(c0):
    """The unit sphere with σ = 40 and p = c0(2 − c0) − 2σ solves the shape equation with
    c0: the axial force vanishes at every parallel (it is sin²θ (σ + c0²/2 − c0 + p/2)
    on the sphere, so the c0 terms are needed: without them it would be
    sin²θ (c0 − c0²/2))."""
    sigma = 40.0
    res = _sphere_result(c0, sigma, c0 * (2.0 - c0) - 2.0 * sigma)
    assert np.max(np.abs(rod.axial_force(res))) < 1e-6
    off = _sphere_result(c0, sigma, -2.0 * sigma)  # the c0 = 0 Laplace pressure
    theta = math.pi * (1 - np.arange(61) / 60)
    expect = 2 * math.pi * np.sin(theta) ** 2 * (c0**2 / 2 - c0) / (4 * math.pi)
    np.testing.assert_allclose(rod.axial_force(off), expect, atol=1e-6)


@pytest.mark.parametrize("c0", [1.0, -1.0])
@pytest.mark.parametrize(("v", "init"), [(0.7, "prolate"), (0.8, "oblate")])
def test_first_integral_vanishes_along_free_shapes_with_c0(c0, v, init):
    """A free equilibrium at c0 ≠ 0 carries no axial force at any parallel (N = 60, to
    1e-4 of the scale of its terms, ρ σ; the profile of the c0 = 0 formula is O(c0))."""
    res = fast(Problem(mode="area_volume", v=v, c0=c0), initial_shape(init, 60, v))
    assert res.converged
    prof = rod.axial_force(res)
    assert np.max(np.abs(prof)) < 1e-4


@pytest.fixture(scope="module")
def rod_states():
    """v = 0.7, ℓ = 4.0, 4.6, 5.0 (prolate start) and ℓ = 6 (one tube), at c0 = 0, 1, −1
    and N = 60, analysed."""
    out = {}
    for c0 in (0.0, 1.0, -1.0):
        for ell, init in (
            (4.0, "prolate"),
            (4.6, "prolate"),
            (5.0, "prolate"),
            (6.0, "asymmetric"),
        ):
            res = rod.relax_rod(Problem(mode="area_volume", v=V, rod=ell, c0=c0), init=init, n=60)
            out[c0, ell, init] = (res, rod.analyse(res) if res.converged else None)
    return out


def test_first_integral_with_c0_is_constant_and_is_two_dg_dl(rod_states):
    """At c0 = ±1 the first integral is constant along the meridian (spread < 1e-3 of the
    force) and equals 2 dG/dℓ within 1 % at N = 60, as at c0 = 0."""
    for (c0, ell, init), (res, a) in rod_states.items():
        assert res.converged, (c0, ell, init, res.message)
        f = a["force_energy"]
        assert f > 0.0, (c0, ell)
        assert a["force_axial_spread"] < 1e-3 * f, (c0, ell, init, a["force_axial_spread"])
        assert a["force_axial"] == pytest.approx(f, rel=1e-2), (c0, ell, init)


def test_no_state_resolved_at_c0_0_is_unresolved_at_c0_1(rod_states):
    """The resolution check carries c0: every state that passes it at c0 = 0 passes it at
    c0 = ±1 on the same grid (N = 60)."""
    for (c0, ell, init), (_, a) in rod_states.items():
        if c0 == 0.0:
            continue
        base_res, base = rod_states[0.0, ell, init]
        why0 = rod.resolution(
            base["force_multiplier"],
            base["force_axial"],
            base["force_axial_spread"],
            base["force_energy"],
        )
        assert base_res.converged and why0 == ""
        why = rod.resolution(
            a["force_multiplier"], a["force_axial"], a["force_axial_spread"], a["force_energy"]
        )
        assert why == "", (c0, ell, init, why)


def test_first_integral_with_c0_converges_to_two_dg_dl():
    """v = 0.7, ℓ = 4.6, c0 = 1: |force_axial − 2 dG/dℓ| falls with N (N = 60, 120) and
    is below 1e-4 of the force at N = 120; Eq. 15 approaches 2 dG/dℓ as well."""
    gaps, eq15 = [], []
    for n in (60, 120):
        res = rod.relax_rod(Problem(mode="area_volume", v=V, rod=4.6, c0=1.0), n=n)
        a = rod.analyse(res)
        gaps.append(abs(a["force_axial"] / a["force_energy"] - 1.0))
        eq15.append(abs(a["force_eq15"] / a["force_energy"] - 1.0))
    assert gaps[1] < 1e-4 and gaps[1] < gaps[0]
    assert eq15[1] < eq15[0] < 0.05


def test_ring_estimates_with_c0_approach_two_de_dr():
    """v = 0.7, r = 0.9 (prolate), c0 = 1, N = 60 and 120: the multiplier and the kink of
    ∂_sH across the ring approach 2 dE/dr (ring.branch_force_energy) with N, and twice
    Eq. (ring2) as printed approaches it too (first order, docs/ring.md)."""
    gap = {}
    for n in (60, 120):
        res = ring.relax_ring(Problem(mode="area_volume", v=V, ring=0.9, c0=1.0), n=n)
        assert res.converged
        a = ring.analyse(res, stability=False)
        fe = ring.branch_force_energy(res)
        gap[n] = {
            "force": abs(a["force"] / fe - 1.0),
            "force_kink": abs(a["force_kink"] / fe - 1.0),
            "force_ring2": abs(2.0 * a["force_ring2"] / fe - 1.0),
        }
    for k in gap[60]:
        assert gap[120][k] < gap[60][k], (k, gap)
    assert gap[120]["force"] < 1e-3 and gap[120]["force_kink"] < 0.02


def test_ring_energy_slope_along_the_branch_is_the_multiplier():
    """ring.branch_force_energy (2 dE/dr from the branch tangent) against central
    differences of two solved states at r ± 1e-3, c0 = 1, N = 48."""
    p = Problem(mode="area_volume", v=V, ring=1.0, c0=1.0)
    res = ring.relax_ring(p, n=48)
    e = [ring.relax_ring(Problem(v=V, ring=r, c0=1.0), n=48).energy for r in (0.999, 1.001)]
    assert ring.branch_force_energy(res) == pytest.approx((e[1] - e[0]) / 0.001, rel=1e-5)


# --------------------------------------------------------- library functions pass c0 down


def test_the_ring_branch_file_keeps_its_c0():
    """ring_branches.compute stores c0 and solves at it (the state at r = 0.9 equals the one
    relax_ring finds at that c0), and ring_boundaries refuses branches of another c0."""
    ds = ring_branches.compute(V, n=32, c0=1.0, targets=[0.9], inits=("prolate",))
    assert float(ds.attrs["c0"]) == 1.0
    got = ring_branches.grid(ds, [0.9], ["prolate"])["prolate"]
    ref = ring.relax_ring(Problem(v=V, ring=0.9, c0=1.0), n=32)
    assert float(got["energy"][0]) == pytest.approx(ref.energy, rel=1e-8)
    with pytest.raises(ParameterError, match="c0"):
        boundaries.ring_boundaries(V, 32, branches=ds, c0=0.0)


def test_symmetric_run_carries_c0():
    """rod.symmetric_run(c0=...) builds its free shape and its system at c0; its points
    have the energy of Eq. 1 at that c0 (recomputed from the stored shapes)."""
    sysr, free, br = rod.symmetric_run(V, 32, ell_max=4.2, stability=False, c0=1.0)
    assert sysr.problem.c0 == 1.0 and free.problem.c0 == 1.0
    ref = fast(
        Problem(mode="area_volume", v=V, c0=1.0, gauge=POINT_LOAD), initial_shape("prolate", 32, V)
    )
    assert free.energy == pytest.approx(ref.energy, rel=1e-7)
    for x, lam, e in zip(br.x, br.lam, br.reduced["energy"], strict=True):
        rho, z, _ = sysr.unpack(x)
        assert e == pytest.approx(Contour(rho, z).geometry().energy(1.0), rel=1e-12), lam


# ------------------------------------------------ every command and family that takes --c0


def _json(capsys, argv) -> dict:
    assert cli.main([*argv, "--json"]) == 0, argv
    return json.loads(capsys.readouterr().out)


def _impurity(capsys, tmp_path, c0) -> dict:
    out = tmp_path / f"imp{c0}.nc"
    argv = ["impurity", "--n", "32", "--t-end", "0.02", "--n-frames", "3"]
    _json(capsys, [*argv, "--c0", str(c0), "--out", str(out)])
    with xr.open_dataset(out) as ds:
        return {
            "energy": float(ds["energy"].values[-1]),
            "p2": float(ds["shape_spectrum"].values[-1, 2]),
        }


def _free_energy(rows) -> float:
    """The energy at the located zero of the rod force (the free shape) of a rod run."""
    return next(r["energy"] for r in rows if r["kind"] == "zero" and r["name"] == "force")


#: (argv without --c0, what must change with c0: names of numbers in the JSON, or a
#: function of the JSON); every family of ``relax`` and every subcommand with --c0
WALK = {
    "relax free v": (["relax", "--v", "0.7", "--n", "32"], ("energy", "pole_distance")),
    "relax free oblate": (
        ["relax", "--v", "0.8", "--init", "oblate", "--n", "32"],
        ("energy", "pole_distance"),
    ),
    "relax rod": (["relax", "--v", "0.7", "--rod", "4.6", "--n", "32"], ("energy", "force")),
    "relax rod one tube": (
        ["relax", "--v", "0.7", "--rod", "6", "--init", "asymmetric", "--n", "48"],
        ("energy", "force", "equator_radius"),
    ),
    "relax rod pressure": (
        ["relax", "--pressure", "-80", "--rod", "3", "--n", "32"],
        ("energy", "force", "equator_radius"),
    ),
    "relax ring prolate": (
        ["relax", "--v", "0.7", "--ring", "0.9", "--init", "prolate", "--n", "32"],
        ("energy", "force", "pole_distance"),
    ),
    "relax ring oblate": (
        ["relax", "--v", "0.7", "--ring", "1.0", "--init", "oblate", "--n", "32"],
        ("energy", "force", "pole_distance"),
    ),
    "stability": (
        ["stability", "--b", "0.1", "--a2", "1", "--lam", "2"],
        lambda d: d["beta_plus"][1:4],  # l = 2..4 (l = 1 is the translation, 0)
    ),
    "boundaries ring": (
        ["boundaries", "ring", "--v", "0.7", "--n", "32"],
        ("r_c", "energy_at_r_c", "prolate_free_r"),
    ),
    "boundaries rod": (
        ["boundaries", "rod", "--v", "0.7", "--n", "24"],
        lambda d: [d["ell_free"], _free_energy(d["special_points"]["symmetric"])],
    ),
    "branch ring": (
        ["branch", "ring", "--v", "0.7", "--init", "oblate", "--n", "24"],
        ("free_energy", "free_r"),
    ),
    "branch rod": (
        ["branch", "rod", "--v", "0.7", "--n", "24"],
        lambda d: [d["free_pole_distance"], _free_energy(d["special_points"])],
    ),
}


def _values(out: dict, what) -> list[float]:
    return list(what(out)) if callable(what) else [out[k] for k in what]


@pytest.mark.parametrize("case", sorted(WALK))
def test_c0_changes_every_command(capsys, case):
    """Changing --c0 from 0 to 1 changes the energy (and a shape measure, or the growth
    rates) that the command reports: c0 is never accepted and dropped.  A state that
    stayed the same would keep the numbers to the last digit."""
    argv, what = WALK[case]
    base = _json(capsys, [*argv, "--c0", "0"])
    moved = _json(capsys, [*argv, "--c0", "1"])
    if "status" in base:
        assert base["status"] == moved["status"] == "converged", (base["status"], moved["status"])
    if "c0" in moved:
        assert moved["c0"] == 1.0
    a, b = _values(base, what), _values(moved, what)
    assert len(a) == len(b) and a
    for x, y in zip(a, b, strict=True):
        assert abs(x - y) > 1e-6 * max(1.0, abs(x)), (case, a, b)


def test_c0_changes_the_impurity_run(capsys, tmp_path):
    """``vesicle impurity --c0``: the bending energy and the dynamics both see c0 (the
    P_2 amplitude relaxes at the c0-dependent rate of Eq. 25)."""
    base, moved = _impurity(capsys, tmp_path, 0.0), _impurity(capsys, tmp_path, 1.0)
    assert abs(moved["energy"] - base["energy"]) > 1e-3
    assert abs(moved["p2"] - base["p2"]) > 1e-3 * abs(base["p2"])


def test_c0_changes_the_sweep(capsys, tmp_path):
    """``vesicle sweep --c0``: the grid's energies at c0 = 1 differ from those at c0 = 0
    at every converged point, and the file holds the c0 asked for."""
    import xarray as xr

    energies = []
    for c0 in ("0", "1"):
        out = tmp_path / f"rod_c0_{c0}.nc"
        argv = ["sweep", "rod", "--v", "0.7", "--grid", "3:4:1", "--n", "24", "--c0", c0]
        assert cli.main([*argv, "--out", str(out), "--json"]) == 0
        capsys.readouterr()
        with xr.open_dataset(out) as ds:
            assert ds["c0"].values.tolist() == [float(c0)]
            energies.append(ds["energy"].values.copy())
    a, b = energies
    ok = np.isfinite(a) & np.isfinite(b)
    assert ok.any()
    assert np.all(np.abs(a[ok] - b[ok]) > 1e-6)


def test_every_command_with_c0_is_walked():
    """Every subcommand that takes --c0 is in the walk above (a new one must be added)."""
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    with_c0 = {
        name
        for name, p in sub.choices.items()
        if any("--c0" in a.option_strings for a in p._actions)
    }
    # plot's --c0 selects one of the c0 a phase dataset holds: the shape and energy drawn
    # are that c0's (tests/test_c0_axis.py, test_vesicle_plot_draws_the_c0_asked_for)
    walked = {case.split()[0] for case in WALK} | {"impurity", "plot", "sweep"}
    assert with_c0 == walked


@pytest.mark.parametrize("command", [["boundaries", "ring"], ["branch", "rod"]])
def test_c0_out_of_range_is_refused(capsys, command):
    assert cli.main([*command, "--v", "0.7", "--c0", "80"]) == 2
    err = capsys.readouterr().err
    assert "--c0" in err and "[-50, 50]" in err
