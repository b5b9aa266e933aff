"""Bad input is refused with ParameterError (a ValueError) naming the parameter; valid input
never raises anything else; a solve that cannot finish ends with a status, not an error."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vesicle.errors import ParameterError
from vesicle.impurities.linear_theory import growth_rates, most_unstable_mode
from vesicle.model.dynamics import Problem
from vesicle.model.limits import capped_cylinder_ell, check_ring_radius, ring_limits
from vesicle.model.shapes import check_n, initial_shape, spheroid
from vesicle.solvers.integrators import fast

finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
nonfinite = st.sampled_from([math.nan, math.inf, -math.inf])


def test_parameter_error_is_a_value_error_with_name_value_and_range():
    with pytest.raises(ValueError) as info:
        Problem(mode="area_volume", v=1.5)
    err = info.value
    assert isinstance(err, ParameterError)
    assert err.name == "v" and err.value == 1.5
    assert "(0.0, 1.0]" in str(err)


@settings(max_examples=60, deadline=None)
@given(v=st.floats(min_value=1e-6, max_value=1.0))
def test_valid_reduced_volumes_are_accepted(v):
    Problem(mode="area_volume", v=v)
    r_min, r_max = ring_limits(v)
    assert 0.0 <= r_min <= r_max <= math.sqrt(2.0) + 1e-12
    assert capped_cylinder_ell(v) >= 2.0 - 1e-12


@settings(max_examples=60, deadline=None)
@given(v=st.one_of(st.floats(max_value=0.0), st.floats(min_value=1.0 + 1e-9), nonfinite))
def test_invalid_reduced_volumes_are_refused(v):
    with pytest.raises(ParameterError, match="v"):
        Problem(mode="area_volume", v=v)
    with pytest.raises(ParameterError):
        ring_limits(v)


@settings(max_examples=40, deadline=None)
@given(n=st.one_of(st.integers(max_value=15), st.integers(min_value=16).filter(lambda k: k % 2)))
def test_bad_grid_sizes_are_refused(n):
    with pytest.raises(ParameterError, match="N"):
        check_n(n)


@settings(max_examples=40, deadline=None)
@given(
    name=st.text(min_size=1, max_size=12).filter(
        lambda s: s not in ("sphere", "prolate", "oblate", "asymmetric")
    )
)
def test_unknown_start_names_are_refused(name):
    with pytest.raises(ParameterError, match="init"):
        initial_shape(name, 32, 0.8)


@settings(max_examples=60, deadline=None)
@given(v=st.floats(min_value=0.05, max_value=1.0), r=finite)
def test_ring_radius_inside_or_refused_with_the_limit(v, r):
    r_min, r_max = ring_limits(v)
    if r_min <= r <= r_max:
        check_ring_radius(v, r)
    else:
        with pytest.raises(ParameterError) as info:
            check_ring_radius(v, r)
        assert info.value.name == "r"
        assert f"{r_max:.4g}"[:4] in str(info.value) or f"{r_min:.4g}"[:4] in str(info.value)


@settings(max_examples=60, deadline=None)
@given(
    b=st.floats(min_value=1e-3, max_value=10),
    a2=st.floats(-10, 10),
    lam=st.floats(-10, 10),
    d=st.floats(min_value=1e-3, max_value=10),
    p=st.floats(-100, 100),
)
def test_stability_accepts_valid_parameters(b, a2, lam, d, p):
    bp, bm = growth_rates(np.arange(1, 20), b, a2, lam, d, 0.0, p)
    assert np.all(np.isfinite(bp)) and np.all(bp >= bm)
    most_unstable_mode(b, a2, lam, d, 0.0, p)


@settings(max_examples=40, deadline=None)
@given(
    b=st.one_of(st.floats(max_value=0.0), nonfinite),
    d=st.one_of(st.floats(max_value=0.0), nonfinite),
)
def test_stability_refuses_negative_b_or_d(b, d):
    with pytest.raises(ParameterError):
        growth_rates(2, b, 1.0, 1.0, 1.0)
    with pytest.raises(ParameterError):
        growth_rates(2, 0.1, 1.0, 1.0, d)


@settings(max_examples=30, deadline=None)
@given(field=st.sampled_from(["pressure", "tension", "c0"]), value=nonfinite)
def test_problem_refuses_non_finite_values(field, value):
    with pytest.raises(ParameterError, match=field):
        Problem(mode="area_pressure", **{field: value})


def test_step_budget_ends_with_a_status_and_the_last_state():
    start = spheroid(40, 0.7, "prolate")
    res = fast(Problem(mode="area_volume", v=0.7), start, max_steps=2)
    assert res.status == "not_converged"
    assert res.steps == 2
    assert np.all(np.isfinite(res.contour.rho))
    assert not np.allclose(res.contour.z, start.z)  # the last state, not the start


def test_wall_budget_ends_with_a_status():
    res = fast(Problem(mode="area_volume", v=0.7), spheroid(40, 0.7, "prolate"), max_wall=0.0)
    assert res.status == "not_converged"
    assert "wall" in res.message


def test_divergence_is_a_status_not_an_exception():
    """A tension that makes the sphere blow up under the dynamics: the run reports it."""
    from vesicle.model.shapes import sphere
    from vesicle.solvers.integrators import explicit

    problem = Problem(mode="tension_pressure", tension=-50.0, pressure=0.0)
    res = explicit(problem, sphere(24), max_steps=200000, check_every=50)
    assert res.status == "diverged"


def test_self_intersection_is_detected():
    from vesicle.model.geometry import Geometry
    from vesicle.solvers.integrators import bad_shape, self_intersects

    c = spheroid(40, 0.8, "prolate")
    assert not self_intersects(c.rho, c.z)
    # nodes 0..4 of a bow tie: two segments that cross
    rho, z = np.array([0.0, 1.0, 1.0, 0.5, 0.0]), np.array([0.0, 1.0, 0.0, 1.0, 2.0])
    assert self_intersects(rho, z)
    assert bad_shape(Geometry(rho, z)) == "self-intersection"


def _crosses_by_brute_force(rho, z):
    """Every pair of non-adjacent segments tested (the O(N²) definition)."""
    pts = np.stack((rho, z), axis=1)

    def side(p, q, r):
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])

    k = len(pts) - 1
    for i in range(k):
        for j in range(i + 2, k):
            p1, p2, q1, q2 = pts[i], pts[i + 1], pts[j], pts[j + 1]
            if side(p1, p2, q1) * side(p1, p2, q2) < 0 and side(q1, q2, p1) * side(q1, q2, p2) < 0:
                return True
    return False


@settings(max_examples=150, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(4, 60),
    wiggle=st.floats(0.0, 2.0),
    uneven=st.booleans(),
)
def test_self_intersection_agrees_with_the_all_pairs_test(seed, n, wiggle, uneven):
    """The k-d tree pruned test and the definition agree on random meanders, smooth or
    with uneven segment lengths, crossing or not."""
    from vesicle.solvers.integrators import self_intersects

    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, np.pi, n + 1)
    if uneven:
        t = np.sort(np.concatenate(([0.0, np.pi], rng.uniform(0.0, np.pi, n - 1))))
    rho = np.sin(t) + wiggle * rng.normal(size=n + 1) / n**0.5
    z = -np.cos(t) + wiggle * rng.normal(size=n + 1) / n**0.5
    assert self_intersects(rho, z) == _crosses_by_brute_force(rho, z)
