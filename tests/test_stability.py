"""Linear stability of the sphere with curvature-coupled impurities (Eqs. 25-26)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vesicle.errors import ParameterError
from vesicle.impurities.linear_theory import (
    critical_coupling,
    critical_coupling_closed_form,
    eigenvectors,
    format_table,
    growth_rates,
    matrix,
    most_unstable_mode,
    spontaneous_separation,
    stability_table,
)


def hand_matrix(l, b, a2, lam, d, c0=0.0, p=0.0):
    """Eq. 25 written out again, element by element, for one integer l."""
    ll = l * (l + 1)
    return np.array(
        [
            [-(l + 2) * (l - 1) * (ll - p / 2 - c0), (2 + ll) * lam],
            [d * ll * (l + 2) * (l - 1) * lam, -d * ll * (b * ll + a2)],
        ],
        dtype=float,
    )


PARAMS = [
    # b, a2, lam, d, c0, p
    (0.1, 1.0, 2.0, 1.0, 0.0, 0.0),
    (0.1, -2.0, 2.0, 1.0, 0.0, 0.0),
    (0.1, -1.0, 3.0, 1.0, 0.0, 0.0),
    (0.05, 1.0, 3.0, 0.5, 0.3, -40.0),
    (0.2, 0.5, -1.5, 2.0, -1.0, 10.0),
]


# ----------------------------------------------------------------------------- Eq. 25


@pytest.mark.parametrize("prm", PARAMS)
def test_matrix_matches_eq25(prm):
    ls = np.arange(1, 12)
    m = matrix(ls, *prm)
    assert m.shape == (11, 2, 2)
    for i, l in enumerate(ls):
        np.testing.assert_allclose(m[i], hand_matrix(int(l), *prm), rtol=1e-14, atol=0)
    assert matrix(3, *prm).shape == (2, 2)


def test_l1_is_translation():
    # (l+2)(l-1) = 0: M_rr = M_phir = 0 whatever lam, so beta = {0, M_phiphi(1)}
    for lam in (0.0, 1.0, 7.0):
        m = matrix(1, 0.1, -0.5, lam, 1.0, 0.3, -5.0)
        assert m[0, 0] == 0.0 and m[1, 0] == 0.0
        bp, bm = growth_rates(1, 0.1, -0.5, lam, 1.0, 0.3, -5.0)
        assert sorted([bp, bm]) == sorted([0.0, -2.0 * (0.2 - 0.5)])


def test_pressure_enters_as_p_over_2():
    # M_rr = -(l+2)(l-1)(l(l+1) - p/2 - c0): p = 2 c0 shifts nothing
    a = matrix(4, 0.1, 1.0, 0.0, 1.0, c0=1.5, p=0.0)
    b = matrix(4, 0.1, 1.0, 0.0, 1.0, c0=0.0, p=3.0)
    assert a[0, 0] == b[0, 0] == -18 * (20 - 1.5)


# ----------------------------------------------------------------------------- Eq. 26


@pytest.mark.parametrize("prm", PARAMS)
def test_lambda_zero_decouples_exactly(prm):
    b, a2, _, d, c0, p = prm
    ls = np.arange(1, 40)
    bp, bm = growth_rates(ls, b, a2, 0.0, d, c0, p)
    ll = ls * (ls + 1.0)
    m_rr = -(ls + 2.0) * (ls - 1.0) * (ll - p / 2 - c0)
    m_pp = -d * ll * (b * ll + a2)
    assert np.array_equal(bp, np.maximum(m_rr, m_pp))
    assert np.array_equal(bm, np.minimum(m_rr, m_pp))


@pytest.mark.parametrize("prm", PARAMS)
def test_growth_rates_are_eigenvalues(prm):
    ls = np.arange(1, 25)
    bp, bm = growth_rates(ls, *prm)
    for i, l in enumerate(ls):
        m = hand_matrix(int(l), *prm)
        ev = np.sort(np.linalg.eigvals(m).real)
        scale = np.abs(m).max()
        assert abs(bp[i] - ev[1]) <= 1e-12 * scale
        assert abs(bm[i] - ev[0]) <= 1e-12 * scale
        # Eq. 26 written literally
        disc = (m[0, 0] - m[1, 1]) ** 2 + 4 * m[0, 1] * m[1, 0]
        assert disc >= 0
        lit = 0.5 * (m[0, 0] + m[1, 1] + math.sqrt(disc))
        assert abs(bp[i] - lit) <= 1e-12 * scale


@settings(max_examples=200, deadline=None)
@given(
    l=st.integers(1, 60),
    b=st.floats(1e-3, 10),
    a2=st.floats(-10, 10),
    lam=st.floats(-10, 10),
    d=st.floats(1e-2, 10),
    c0=st.floats(-5, 5),
    p=st.floats(-100, 100),
)
def test_trace_and_determinant(l, b, a2, lam, d, c0, p):
    m = hand_matrix(l, b, a2, lam, d, c0, p)
    bp, bm = growth_rates(l, b, a2, lam, d, c0, p)
    assert isinstance(bp, float)
    assert bp >= bm
    scale = np.abs(m).max() + 1.0
    assert abs((bp + bm) - np.trace(m)) <= 1e-11 * scale
    assert abs(bp * bm - np.linalg.det(m)) <= 1e-10 * scale**2


def test_complex_return_is_real_for_positive_d():
    bp, bm = growth_rates(np.arange(1, 10), 0.1, 1.0, 3.0, 1.0, return_complex=True)
    assert np.iscomplexobj(bp) and np.all(bp.imag == 0) and np.all(bm.imag == 0)


@pytest.mark.parametrize("prm", [*PARAMS, (0.1, 1.0, 0.0, 1.0, 0.0, 0.0)])
@pytest.mark.parametrize("normalize", [False, True])
def test_eigenvectors_satisfy_m_x_equals_beta_x(prm, normalize):
    ls = np.arange(1, 20)
    vp, vm = eigenvectors(ls, *prm, normalize=normalize)
    bp, bm = growth_rates(ls, *prm)
    m = matrix(ls, *prm)
    for beta, vec in ((bp, vp), (bm, vm)):
        assert vec.shape == (19, 2)
        norm = np.linalg.norm(vec, axis=-1)
        assert np.all(norm > 0)
        if normalize:
            np.testing.assert_allclose(norm, 1.0, rtol=1e-14)
        resid = np.einsum("lij,lj->li", m, vec) - beta[:, None] * vec
        scale = np.abs(m).max(axis=(1, 2)) * norm
        assert np.all(np.linalg.norm(resid, axis=-1) <= 1e-11 * scale)


def test_eigenvector_form_of_eq26():
    # (delta, zeta) = (M_rphi, beta - M_rr) when that is not zero
    l, prm = 3, (0.1, 1.0, 2.0, 1.0, 0.0, 0.0)
    m = hand_matrix(l, *prm)
    vp, vm = eigenvectors(l, *prm)
    bp, bm = growth_rates(l, *prm)
    np.testing.assert_allclose(vp, [m[0, 1], bp - m[0, 0]], rtol=1e-13)
    np.testing.assert_allclose(vm, [m[0, 1], bm - m[0, 0]], rtol=1e-13)


# ----------------------------------------------------------------------------- lambda*


def test_critical_coupling_paper_value():
    cc = critical_coupling(0.1, 1.0)
    assert abs(cc.lam - 1.095) < 1e-3
    assert cc.lam == pytest.approx(math.sqrt(18 * 0.1 + 3 * 1.0) / 2, rel=1e-14)
    assert cc.lam_numeric == pytest.approx(cc.lam, rel=1e-12)
    assert cc.closed_form == pytest.approx(cc.lam, rel=1e-14)
    assert cc.l == 2
    assert not cc.unstable_at_zero and not cc.translation_unstable
    assert critical_coupling_closed_form(0.1, 1.0) == pytest.approx(math.sqrt(1.2), rel=1e-15)


@pytest.mark.parametrize("b,a2", [(0.1, 1.0), (0.05, 1.0), (0.3, 0.1), (0.1, -0.5), (1.0, 5.0)])
def test_max_beta_plus_vanishes_at_lambda_star(b, a2):
    lam_star = critical_coupling(b, a2, d=1.7).lam
    assert lam_star == pytest.approx(math.sqrt(18 * b + 3 * a2) / 2, rel=1e-13)
    ls = np.arange(2, 201)
    for sign in (1.0, -1.0):  # the threshold is in |lambda|
        bp, _ = growth_rates(ls, b, a2, sign * lam_star, 1.7)
        assert abs(bp.max()) < 1e-10
        assert growth_rates(ls, b, a2, sign * lam_star * (1 - 1e-6), 1.7)[0].max() < 0
        assert growth_rates(ls, b, a2, sign * lam_star * (1 + 1e-6), 1.7)[0].max() > 0


def test_critical_coupling_by_scan_with_pressure():
    # p = -40: lambda_l^2 = (L + 20)(bL + a2)/(L + 2) is smallest at l = 3, not l = 2
    cc = critical_coupling(0.1, 1.0, p=-40.0)
    assert cc.l == 3 and cc.closed_form is None
    assert cc.lam == pytest.approx(math.sqrt(32 * 2.2 / 14), rel=1e-14)
    assert cc.lam_numeric == pytest.approx(cc.lam, rel=1e-12)
    lams = np.linspace(0, 4, 4001)
    ls = np.arange(2, 60)
    unstable = [growth_rates(ls, 0.1, 1.0, x, 1.0, 0.0, -40.0)[0].max() > 0 for x in lams]
    first = lams[int(np.argmax(unstable))]
    assert abs(first - cc.lam) <= 1e-3


def test_critical_coupling_zero_when_unstable_without_coupling():
    cc = critical_coupling(0.1, -2.0)  # -a2 > 6b: shape-coupled impurity modes unstable
    assert cc.lam == 0.0 and cc.unstable_at_zero and cc.translation_unstable
    cc = critical_coupling(0.1, 1.0, p=20.0)  # M_rr(2) = -4(6 - 10) > 0
    assert cc.lam == 0.0 and cc.unstable_at_zero and cc.l == 2


def test_critical_coupling_independent_of_d():
    assert critical_coupling(0.1, 1.0, d=0.01).lam == critical_coupling(0.1, 1.0, d=100.0).lam


# ----------------------------------------------------------------------------- l*


def brute_l_star(b, a2, lam, p, l_lo=2):
    best, arg = -np.inf, None
    for l in range(l_lo, 100):
        ev = np.linalg.eigvals(hand_matrix(l, b, a2, lam, 1.0, 0.0, p)).real.max()
        if ev > best:
            best, arg = ev, l
    return arg, best


@pytest.mark.parametrize(
    "b,a2,lam,p,expected",
    [
        (0.1, -1.0, 3.0, 0.0, 7),  # Fig. 5: the text states l* = 6; Eq. 25 gives 7
        (0.1, 1.0, 3.0, 0.0, 6),  # Fig. 6
        (0.1, 1.0, 2.5, 0.0, 5),  # Fig. 7
        (0.05, 1.0, 3.0, 0.0, 9),  # Fig. 8
        (0.1, 1.0, 3.0, -40.0, 5),  # Fig. 9
    ],
)
def test_most_unstable_mode_figs(b, a2, lam, p, expected):
    res = most_unstable_mode(b, a2, lam, 1.0, 0.0, p, l_min=2, a4=1.0)
    arg, best = brute_l_star(b, a2, lam, p)
    assert res.l == arg == expected
    assert res.beta_plus == pytest.approx(best, rel=1e-12)
    assert res.unstable


def test_most_unstable_mode_all_stable():
    res = most_unstable_mode(0.1, 1.0, 0.5)  # lam < lam* = 1.095
    assert res.l == 1 and res.beta_plus == 0.0 and not res.unstable
    res2 = most_unstable_mode(0.1, 1.0, 0.5, l_min=2)
    assert res2.l == 2 and res2.beta_plus < 0 and not res2.unstable


# ----------------------------------------------------------------------------- lambda = 0


def test_spontaneous_separation_b01_a2m2():
    s = spontaneous_separation(0.1, -2.0)
    assert s.separates and s.regime == "l>=2"
    assert s.l_continuous == pytest.approx((-1 + math.sqrt(41)) / 2, rel=1e-14)
    assert s.l_star_formula == 3 and s.l_star_direct == 3
    # independent: M_phiphi(l) = -l(l+1)(b l(l+1) + a2) maximised by hand
    vals = {l: -l * (l + 1) * (0.1 * l * (l + 1) - 2.0) for l in range(1, 30)}
    assert max(vals, key=vals.get) == 3
    assert s.l_max_unstable == max(l for l, x in vals.items() if x > 0) == 3
    # and it is what growth_rates gives at lambda = 0 for the impurity branch
    ls = np.arange(1, 30)
    bp, _ = growth_rates(ls, 0.1, -2.0, 0.0, 1.0)
    assert int(ls[np.argmax(bp)]) == 3


@pytest.mark.parametrize(
    "a2,separates,regime",
    [
        (-0.1, False, "stable"),
        (-0.2, False, "stable"),
        (-0.3, True, "l=1"),
        (-0.6, True, "l=1"),
        (-0.61, True, "l>=2"),
        (-5.0, True, "l>=2"),
    ],
)
def test_separation_regimes(a2, separates, regime):
    s = spontaneous_separation(0.1, a2)
    assert s.separates is separates and s.regime == regime
    if separates:
        ls = np.arange(1, 60)
        m_pp = -ls * (ls + 1.0) * (0.1 * ls * (ls + 1.0) + a2)
        assert s.l_star_direct == int(ls[np.argmax(m_pp)])
        assert s.l_max_unstable == int(ls[m_pp > 0].max())
        if regime == "l=1":
            assert s.l_star_direct == 1 and s.l_max_unstable == 1


def test_formula_and_direct_l_star_can_differ():
    # M_phiphi(1) >= M_phiphi(2) iff -a2 <= 8b, while the rounded formula switches at 7.5b
    s = spontaneous_separation(0.1, -0.78)
    assert s.l_star_formula == 2 and s.l_star_direct == 1


def test_json_table_and_format():
    t = stability_table(0.1, 1.0, 2.0, l_max=12)
    text = json.dumps(t)
    back = json.loads(text)
    for key in ("l_star", "lambda_critical", "beta_plus", "beta_minus", "l", "params"):
        assert key in back
    assert back["l"] == list(range(1, 13))
    assert len(back["beta_plus"]) == len(back["beta_minus"]) == 12
    assert back["lambda_critical"] == pytest.approx(math.sqrt(1.2), rel=1e-14)
    assert back["params"]["a4"] == 1.0
    bp, bm = growth_rates(np.arange(1, 13), 0.1, 1.0, 2.0, 1.0)
    assert back["beta_plus"] == pytest.approx(list(bp), rel=1e-15)
    assert back["beta_minus"] == pytest.approx(list(bm), rel=1e-15)
    assert back["l_star"] == most_unstable_mode(0.1, 1.0, 2.0, l_min=2).l
    out = format_table(t)
    assert isinstance(out, str) and "l*" in out and "lambda*" in out
    assert len(out.splitlines()) >= 12


def test_a4_is_accepted_and_unused():
    a = growth_rates(np.arange(1, 10), 0.1, 1.0, 2.0, 1.0, a4=1.0)
    b = growth_rates(np.arange(1, 10), 0.1, 1.0, 2.0, 1.0, a4=123.0)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


# ----------------------------------------------------------------------------- errors


@pytest.mark.parametrize(
    "kwargs,name",
    [
        ({"b": 0.0}, "b"),
        ({"b": -1.0}, "b"),
        ({"b": math.nan}, "b"),
        ({"d": 0.0}, "d"),
        ({"d": -2.0}, "d"),
        ({"a2": math.inf}, "a2"),
        ({"lam": math.nan}, "lam"),
        ({"c0": math.inf}, "c0"),
        ({"p": math.nan}, "p"),
        ({"a4": math.inf}, "a4"),
        ({"l": 0}, "l"),
        ({"l": -3}, "l"),
        ({"l": 2.5}, "l"),
        ({"l": [1, 2, 0]}, "l"),
        ({"l": [2.0, math.nan]}, "l"),
        ({"l": True}, "l"),
        ({"l": "2"}, "l"),
        ({"l": []}, "l"),
    ],
)
def test_invalid_inputs_raise_parameter_error(kwargs, name):
    args = {"l": 2, "b": 0.1, "a2": 1.0, "lam": 2.0, "d": 1.0, "c0": 0.0, "p": 0.0}
    args.update(kwargs)
    for fn in (matrix, growth_rates, eigenvectors):
        with pytest.raises(ParameterError) as exc:
            fn(**args)
        assert exc.value.name == name
        assert name in str(exc.value)


def test_invalid_search_inputs():
    with pytest.raises(ParameterError) as exc:
        most_unstable_mode(0.1, 1.0, 2.0, l_max=1, l_min=2)
    assert exc.value.name == "l_max"
    with pytest.raises(ParameterError) as exc:
        most_unstable_mode(0.1, 1.0, 2.0, l_min=0)
    assert exc.value.name == "l_min"
    with pytest.raises(ParameterError) as exc:
        critical_coupling(0.1, 1.0, l_max=1)
    assert exc.value.name == "l_max"
    with pytest.raises(ParameterError) as exc:
        critical_coupling(0.0, 1.0)
    assert exc.value.name == "b"
    with pytest.raises(ParameterError) as exc:
        critical_coupling_closed_form(0.1, -0.7)
    assert exc.value.name == "a2"
    with pytest.raises(ParameterError) as exc:
        spontaneous_separation(-0.1, 1.0)
    assert exc.value.name == "b"
    with pytest.raises(ParameterError) as exc:
        stability_table(0.1, 1.0, 2.0, a4=math.nan)
    assert exc.value.name == "a4"
    with pytest.raises(ParameterError) as exc:
        format_table({"params": {}})
    assert exc.value.name == "table"
