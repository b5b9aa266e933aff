"""Stability from the energy: the second variation on the constraint manifold against the
sphere's Eq. 25, against the growth rates of the dynamics (signs, numbers, zeros along a
branch), against the energy of states held off the ring's position, and against
relaxations started off the mirror symmetry."""

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.optimize import brentq

from vesicle.filaments import branch_file, ring
from vesicle.filaments.ring import branches as ring_branches
from vesicle.filaments.ring import symmetric_state
from vesicle.model import ring_models
from vesicle.model.dynamics import Problem
from vesicle.model.geometry import Contour
from vesicle.model.shapes import sphere
from vesicle.solvers.integrators import fast
from vesicle.solvers.second_variation import offset_stiffness, second_variation
from vesicle.solvers.sectors import least_stable_mode, linear_stability

V = 0.7
N = 40


def _state(model, init, r, n=N):
    return ring.relax_ring(Problem(v=V, ring=r, ring_model=model), init, n=n)


@pytest.mark.parametrize("p", [0.0, -20.0])
def test_second_variation_of_the_sphere_is_eq25(p):
    """At fixed area and pressure the sphere's second variation has the rates
    −(l+2)(l−1)(l(l+1) − p/2) of Eq. 25, even l symmetric, odd antisymmetric."""
    res = fast(Problem(mode="area_pressure", pressure=p), sphere(32))
    sv = second_variation(res)
    for j, l in enumerate((2, 3, 4)):
        assert sv.rates[j] == pytest.approx(-(l + 2) * (l - 1) * (l * (l + 1) - p / 2), rel=5e-3)
        assert sv.parity[j] == (1 if l % 2 == 0 else -1)


CASES = [
    ("pinned", "prolate", 1.0),
    ("pinned", "oblate", 1.15),
    ("area", "prolate", 1.0),
    ("area", "prolate", 0.8),
    ("sliding", "prolate", 0.8),
    ("sliding", "oblate", 1.25),
]


@pytest.mark.parametrize(("model", "init", "r"), CASES)
def test_the_dynamics_rates_are_the_second_variation_s(model, init, r):
    """Sector by sector the same number of unstable modes; in the antisymmetric sector,
    where the models differ, the same rates to 1e-6 (the ring's rows are the exact
    gradients of its constraints); in the symmetric one to the discretisation of the
    area's first variation (σ H against the exact gradient of the discrete area)."""
    res = _state(model, init, r)
    st, sv = linear_stability(res), second_variation(res)
    assert sv.stationarity < 1e-9
    for par, rtol in ((-1, 1e-6), (1, 2e-2)):
        a = st.rates[st.parity == par]
        b = sv.rates[sv.parity == par]
        assert np.sum(a > 0) == np.sum(b > 0)
        np.testing.assert_allclose(b[:5], a[:5], rtol=rtol, atol=1e-6 * abs(a[0]))


def _zero(fun, a, b):
    return brentq(fun, a, b, xtol=1e-11, rtol=4 * np.finfo(float).eps)


def _branch_zeros(model, init, n, fold_tol):
    ds = ring_branches.compute(V, n=n, model=model, inits=(init,))
    seg = ds["segment"].values
    zeros = [
        float(ds["r"].values[i])
        for i in branch_file.select(ds, init, "zero", "growth_antisymmetric")
        if seg[i] == 0
    ]
    assert zeros
    for r0 in zeros:

        def rate(r):
            return second_variation(symmetric_state(ds, init, r)).growth_rate_antisymmetric

        assert abs(_zero(rate, r0 - 1e-3, r0 + 1e-3) - r0) < 1e-6
    if init == "prolate":
        folds = branch_file.select(ds, init, "fold")
        r_f = float(ds["r"].values[folds[np.argmin(np.abs(seg[folds]))]])

        def sym(r):
            return second_variation(symmetric_state(ds, init, r)).growth_rate_symmetric

        assert sym(r_f - 1e-3) < 0.0 < sym(r_f - 1e-9)
        assert abs(_zero(sym, r_f - 1e-3, r_f - 1e-9) - r_f) < fold_tol


@pytest.mark.parametrize(("model", "init"), [("pinned", "prolate"), ("area", "oblate")])
def test_stability_changes_along_a_branch_are_the_second_variation_s(model, init):
    """The antisymmetric stability change located on a whole branch (the dynamics'
    largest rate) is the zero of the second variation's to 1e-6 in r (N = 60).  At the
    fold, where the symmetric sector changes, the two carry the difference between the
    tension's field σH of the normal velocity and the exact gradient of the discrete
    area (4.5e-6 in r at N = 60, 1.1e-6 at N = 120)."""
    _branch_zeros(model, init, 60, 1e-5)


@pytest.mark.slow
@pytest.mark.parametrize("model", ring_models.MODELS)
def test_stability_changes_at_n120_are_the_second_variation_s(model):
    """At N = 120: the antisymmetric zeros on the prolate's first pass to 1e-6 in r, the
    fold to 2e-6."""
    _branch_zeros(model, "prolate", 120, 2e-6)


# -------------------------------------------------------------- relaxing off symmetry
def _kicked_run(res, amplitude=1e-4, periods=5.0):
    """The time-accurate dynamics from ``res`` kicked along its least stable
    antisymmetric mode, without imposing the mirror symmetry: the mode, the measured rate
    of its amplitude and the end state."""
    mode = least_stable_mode(res, -1)
    c = res.contour
    start = Contour(c.rho + amplitude * mode.rho, c.z + amplitude * mode.z)
    lam = {k: v + amplitude * mode.multipliers[k] for k, v in res.multipliers.items()}
    t_end = periods / abs(mode.rate)
    ts, amp = [], []

    def obs(t, rho, z, lam):
        ts.append(t)
        amp.append(float(np.max(np.abs(rho - rho[::-1]))))

    run = fast(
        res.problem,
        start,
        multipliers=lam,
        dt_fixed=t_end / 400,
        max_time=t_end,
        stop_at_tol=False,
        observer=obs,
    )
    ts, amp = np.array(ts), np.array(amp)
    late = ts > 1.0 / abs(mode.rate)
    return mode, np.polyfit(ts[late], np.log(amp[late]), 1)[0], amp[-1] / amp[0], run


RELAX = [
    ("pinned", "prolate", 1.0, True),
    ("pinned", "prolate", 1.15, False),
    ("area", "prolate", 0.8, True),
    ("area", "prolate", 1.0, False),
    ("sliding", "oblate", 1.25, True),
    ("sliding", "prolate", 0.8, False),
]


@pytest.mark.parametrize(("model", "init", "r", "stable"), RELAX)
def test_a_kicked_state_returns_exactly_where_it_is_stable(model, init, r, stable):
    """A symmetric state plus a small antisymmetric perturbation, relaxed without the
    mirror symmetry, returns to the symmetric state where the second variation is
    positive (and Newton's method from there lands on it to round-off) and leaves it
    where it is not, at the second variation's rate."""
    res = _state(model, init, r)
    sv = second_variation(res)
    assert (sv.growth_rate_antisymmetric < 0) == stable
    mode, measured, ratio, run = _kicked_run(res)
    assert mode.rate == pytest.approx(sv.growth_rate_antisymmetric, rel=1e-6)
    assert measured == pytest.approx(mode.rate, rel=0.05)
    if stable:
        assert ratio < 0.02
        back = fast(res.problem, run.contour, multipliers=run.multipliers, dt0=1e3)
        assert back.converged
        assert (
            np.max(np.hypot(back.contour.rho - res.contour.rho, back.contour.z - res.contour.z))
            < 1e-8
        )
    else:
        assert ratio > 50.0


# ------------------------------------------------------- the ring held off its position
OFFSETS = [("prolate", 0.4), ("prolate", 0.8), ("oblate", 1.25), ("oblate", 1.0)]


@pytest.mark.parametrize(("init", "r"), OFFSETS)
def test_the_energy_off_the_ring_s_position_curves_as_the_stability_says(init, r):
    """E(δ) of the state held with its position row at δ (arclength, or area, below the
    ring minus above), from the energies of the solved states, has the curvature the
    second variation predicts, and it is negative exactly where the ring free to slide
    (the sliding model) is unstable."""
    base = _state("pinned", init, r, n=48)
    sliding = second_variation(
        replace(
            base,
            problem=replace(base.problem, ring_model="sliding"),
            multipliers={
                k: base.multipliers.get(k, 0.0)
                for k in replace(base.problem, ring_model="sliding").multipliers()
            },
        )
    )
    for model, step in (("pinned", 0.01), ("area", 0.05)):
        energies = []
        for d in (-step, step):
            p = replace(base.problem, ring_model=model, ring_offset=d)
            lam = {k: base.multipliers.get(k, 0.0) for k in p.multipliers()}
            held = fast(p, base.contour, multipliers=lam, dt0=1e3)
            assert held.converged
            energies.append(held.energy)
        curvature = (energies[0] + energies[1] - 2.0 * base.energy) / step**2
        predicted = offset_stiffness(base, model)
        assert curvature == pytest.approx(predicted, rel=0.05)
        assert (curvature > 0) == (sliding.growth_rate_antisymmetric < 0)
    assert math.isfinite(sliding.growth_rate_antisymmetric)


def test_offsets_are_refused_where_there_is_no_position():
    res = _state("pinned", "prolate", 0.8)
    with pytest.raises(ring_models.ParameterError, match="model"):
        offset_stiffness(res, "sliding")
