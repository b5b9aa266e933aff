r"""Curvature-coupled diffusing impurities on an axisymmetric vesicle (Sec. 5, Eqs. 16-26).

Model
-----
The impurity field Φ (dimensionless φ = Φ R0², Eq. 23) lives on the nodes of the meridian
as an *even* field about both poles.  In the units κ = η = R0 = 1 the free energy is

.. math::

    F = \tfrac12\int (H - c_0)^2 dA
        + \int \Big[\tfrac{b}{2} (\partial_s\phi)^2 + \tfrac{a_2}{2}\phi^2
        + \tfrac{a_4}{4}\phi^4\Big] dA - \lambda\int H\phi\, dA + \sigma A + p V

(Eqs. 1, 16-18), and the dynamics is

.. math::

    v_n = v_c + \lambda (2 C_1 C_2 \phi - \tilde\Delta\phi)
          - \Big[\tfrac{b}{2}(\partial_s\phi)^2 (C_1 - C_2)
          + \big(\tfrac{a_2}{2}\phi^2 + \tfrac{a_4}{4}\phi^4\big) H\Big] - \sigma H - p
    \qquad\text{(Eq. 19)}

.. math::

    \partial_t\phi + \phi H v_n - v_t\,\partial_s\phi
      = d\,\tilde\Delta\mu, \qquad
    \mu = -b\tilde\Delta\phi + a_2\phi + a_4\phi^3 - \lambda H
    \qquad\text{(Eq. 22)}

with v_c of Eq. 5 (:func:`vesicle.model.dynamics.bending_velocity`, which includes c0), ∂_t at a
fixed grid node and v_t the tangential velocity of the node.  The signs are those of the
exact variational derivative of F at fixed Φ per material point, and they reproduce the
linear matrix of Eq. 25 term by term: on the unit sphere with r = 1 + δP_l, φ = ζP_l
(L = l(l+1)), δH = (L − 2)δ P_l, so −Δ̃H gives −L(L−2)δ, −σδH with σ = −p/2 gives
(p/2)(L−2)δ (together M_rr), λ(2φ − Δ̃φ) gives (2 + L)λζ (M_rφ), and dΔ̃(−bΔ̃φ + a2φ − λH)
gives −dL(bL + a2)ζ + dλL(L − 2)δ (M_φφ, M_φr).  The σ, p and drift multipliers are those
of :mod:`vesicle.model.dynamics` (mode ``area_pressure``: σ fixes A = 4π, the pressure is given,
the drift pins (z_0 + z_N)/2 = 0).

Discretisation
--------------
All operators are the fourth-order pole-regular stencils of :mod:`vesicle.model.operators`
through :class:`vesicle.model.geometry.Geometry` (Δ̃ of Eq. 9 for φ and μ, ∂_s of even fields).
Eq. 22 is used in its last (grid) form.

Conservation of ∫φ dA (Eq. 20)
    The continuous flux form ∂_t(ρ g φ) = ∂_u[ρ φ v_t + d ρ ∂_uμ / g] (g = ds/du) conserves
    ∫φ dA exactly, but its discrete versions either lose the fourth order near the poles
    (where the quadrature weights of :func:`vesicle.model.operators.odd_quadrature_weights`
    differ from 1) or, built from the centred first-derivative stencil twice, leave the
    grid-scale mode of μ undamped.  The pointwise form with the same Δ̃ as the shape
    equation is used instead, and the discrete integral
    Q = ∫φ dA = 2π Σ_i w_i ρ_i g_i φ_i (:meth:`Geometry.integrate`) is restored *exactly*
    after every accepted step by the uniform shift φ ← φ − Q/A, the discrete analogue of a
    Lagrange multiplier for Eq. 20.  The shift removes the quadrature error of ∫Δ̃μ dA
    (O(Δs⁴)) and the O(Δy²) error of one linearised step, which dominates (the discrete
    ∫φ dA is bilinear in the shape and φ); its size is recorded (``max_phi_shift``: the
    largest shift of any step, in units of max|φ|; 1e-7-1e-6 in the linear stage and up
    to 2e-4 in late-stage steps of Δt ≈ 5e-3).  ∫φ dA is then zero to round-off
    (≈ 1e-16 max|φ| A).

Time integrators
----------------
``"implicit"`` (default)
    Linearly implicit (Rosenbrock) Euler steps of the coupled system with unknowns
    y = [ρ_1..ρ_{N−1}, z_0..z_N, φ_0..φ_N, σ, drift]: the shape rows are those of
    :func:`vesicle.solvers.integrators.fast` (normal rows n·(r − r_old)/Δt − v_n, gauge rows
    N(c_{i+1/2} − c_{i−1/2}) keeping the chords equal, constraint rows), and the φ rows are
    Eq. 22 with the node velocity known locally from the step,
    v_n = n·(r − r_old)/Δt and v_t = t·(r − r_old)/Δt:

        (φ − φ_old)/Δt − v_t ∂_sφ + φ H v_n − d Δ̃μ = 0.

    Every row of node i depends on unknowns of nodes i−4..i+4 only, so the Jacobian is
    banded with φ (and the gauge's W) as further per-node fields.  Its banded part, the
    stiffness K, is built by forward coloured finite differences
    (:func:`vesicle.numerics.jacobian.colour_groups` and ``banded_fd``: 3 fields × 9 colours and
    3 colours for W, 30 perturbed states evaluated in one vectorised call whatever N);
    the mass part (the 1/Δt terms), the multiplier columns and the constraint rows are
    analytic.  The matrix M/Δt + K is factorised in LAPACK band storage, rows and
    unknowns sorted by node (half-bandwidth 19), the multipliers and constraints as a
    bordered system (:mod:`vesicle.numerics.banded`).  With ``dt`` given the step is fixed (first
    order in time, L-stable).
    Otherwise the step is adaptive: one step of Δt and two of Δt/2 give an error estimate
    (their difference) and the extrapolated result 2y_{Δt/2} − y_Δt; the error per step
    is held below ``rtol`` times the amplitude of φ and of the shape deviation (plus
    ``atol``).  Each solve uses the residual, mass and border of the point it starts
    from and a stiffness K: a linearly implicit Euler step with any fixed matrix W has
    the expansion y + Δt f + Δt² G_W + O(Δt³), and the Δt² term cancels in the
    extrapolation, so the scheme is a W-method of order 2 for any K
    (``test_extrapolated_step_is_second_order_for_any_stiffness``).  K is the Jacobian
    at the point of the solve (the step's start for the two solves from there, the
    midpoint for the last) or, while no local unknown has moved by more than
    :data:`JACOBIAN_REUSE` since, at the last point where one was built; a step
    rejected with an older K at its start is retried with a new one.  (The start's K at
    the midpoint too, one Jacobian per step, is as fast but less accurate: the
    extrapolation weighs the half step from the midpoint twice, and the rtol = 1e-3
    runs of Figs. 5 and 6 at N = 64 ended 9-19 % further from an rtol = 1e-5 run in
    F(t = 1).)  With the exact K the stability function
    R(z) = 2/(1 − z/2)² − 1/(1 − z) is that of the extrapolated implicit Euler method,
    |R| ≤ 1 on the left half-plane and R(−∞) = 0 (L-stable); with K off by a relative δ in
    a stiff mode, R(−∞) ≈ −δ.  A linearised step meets the constraints to O(Δy²) only;
    after every accepted step the nodes are moved along the exact gradient of the discrete
    area until A = 4π and the centre is re-pinned (:func:`project_constraints`), so the
    area is at its target to round-off throughout a run.
``"explicit"``
    The paper's scheme: forward Euler of Eq. 11 with v_t of Eq. 10, the multipliers from the
    linear conditions dA/dt = −γ(A − 4π) and d(drift)/dt = −γ·drift (Eq. 6), the weak
    equal-chord pull of :func:`vesicle.solvers.integrators.explicit`, and forward Euler of Eq. 22
    with
    the total tangential node velocity.  Δt = 0.03 Δs⁴ min(1, 1/(d b)); for small-N
    cross-checks only.

Diagnostics
-----------
* Legendre spectra of φ and of the shape about (0, 0) against the polar angle
  (:mod:`vesicle.impurities.spectra`; meaningful while the contour is star-shaped about the origin),
  and of φ against the arclength angle π(1 − s/L) (:func:`arclength_spectrum`, defined for
  any shape; the two agree to first order near the sphere).
* Dominant mode: the l ≥ 1 of largest power of the arclength spectrum of φ
  (:func:`dominant_mode`); the dominant shape mode is the l ≥ 2 of the shape spectrum.
* Domain count (:func:`domain_count`): the number of impurity-rich (φ > 0) arcs in the
  meridional cross-section of the vesicle, as the paper's figures show it.  Nodes with
  |φ| < ``threshold`` · max|φ| (default 0.1) are ignored, and the count is the number of
  sign changes of φ along the meridian from pole to pole (for φ = P_l it is l, the
  correspondence "l* = 6 ↔ 6 domains" of the text).  The number of bands and caps on the
  surface is this number plus one.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.special import eval_legendre

from vesicle.errors import ParameterError, check_finite, check_int, check_range
from vesicle.impurities.linear_theory import growth_rates, most_unstable_mode
from vesicle.impurities.spectra import dominant_mode as _dominant_mode
from vesicle.impurities.spectra import field_spectrum, shape_spectrum
from vesicle.model.dynamics import (
    Problem,
    bending_velocity,
    constraint_gradients,
    constraint_values,
    velocity_adjoint,
)
from vesicle.model.gauge import DEFAULT as DEFAULT_GAUGE
from vesicle.model.gauge import EQUAL, Gauge
from vesicle.model.geometry import Contour, Geometry
from vesicle.model.operators import cumulative_integral, odd_quadrature_weights
from vesicle.model.shapes import check_n, sphere
from vesicle.model.units import AREA_SPHERE, ENERGY_UNIT, reduced_volume
from vesicle.numerics.banded import BandPattern, BorderedLU
from vesicle.numerics.jacobian import banded_fd, colour_groups

__all__ = [
    "METHODS",
    "ImpurityParams",
    "ImpurityRun",
    "arclength_spectrum",
    "chemical_potential",
    "constrained_velocity",
    "domain_count",
    "dominant_mode",
    "energy_rate",
    "frame_times",
    "free_energy",
    "impurity_velocity",
    "legendre_field",
    "linear_mode_rate",
    "noise_amplitudes",
    "normal_velocity",
    "phi_rate",
    "project_constraints",
    "run_from_noise",
    "simulate",
    "unit_sphere",
]

#: integrator names accepted by :func:`simulate`
METHODS = ("implicit", "explicit")

#: half-width, in nodes, of the dependence of every row on the unknowns
BAND = 4

#: default threshold of :func:`domain_count`, as a fraction of max |φ|
DOMAIN_THRESHOLD = 0.1

#: largest Legendre degree stored in the spectra (and at most N/2)
L_MAX_SPECTRUM = 40

#: adaptive steps reuse the stiffness built at an earlier point while no local unknown
#: (ρ, z in R0, φ in R0⁻², W) has moved by more than this since (:func:`simulate`):
#: at N = 64 it spares a third of the Jacobians of Fig. 6 (840 for 626 steps), without
#: extra rejections (at 3e-2 and 1e-1 rejected steps start)
JACOBIAN_REUSE = 1e-2


# ----------------------------------------------------------------------------- parameters


@dataclass(frozen=True)
class ImpurityParams:
    r"""The dimensionless parameters of Eq. 23 and the pressure.

    Parameters
    ----------
    b : gradient coefficient B/(κR0⁴) of Eq. 17, > 0.
    a2 : quadratic coefficient A2/(κR0²) of Eq. 18 (any sign; a2 < 0 separates).
    a4 : quartic coefficient A4/(κR0⁶) of Eq. 18, ≥ 0.
    lam : coupling Λ/(κR0) of Eq. 16.
    d : mobility ηDR0⁴ of Eq. 21, > 0.
    c0 : spontaneous curvature C0 R0.
    p : pressure P R0³/κ (held fixed).

    Raises
    ------
    ParameterError
        If a value is not a finite real number or outside its range.
    """

    b: float
    a2: float
    a4: float
    lam: float
    d: float
    c0: float = 0.0
    p: float = 0.0

    def __post_init__(self) -> None:
        for name in ("a2", "lam", "c0", "p"):
            object.__setattr__(self, name, check_finite(name, getattr(self, name)))
        object.__setattr__(self, "b", check_range("b", self.b, 0.0, None, lo_open=True))
        object.__setattr__(self, "d", check_range("d", self.d, 0.0, None, lo_open=True))
        object.__setattr__(self, "a4", check_range("a4", self.a4, 0.0, None))
        check_range("c0", self.c0, -50.0, 50.0)

    @property
    def problem(self) -> Problem:
        """The shape problem: area fixed at 4π by σ, pressure p given (Sec. 5)."""
        return Problem(mode="area_pressure", pressure=self.p, c0=self.c0)

    def as_dict(self) -> dict[str, float]:
        return asdict(self)

    def growth_rates(self, l: Any) -> tuple[Any, Any]:
        """β±(l) of Eq. 26 for these parameters."""
        return growth_rates(l, self.b, self.a2, self.lam, self.d, self.c0, self.p, a4=self.a4)

    def l_star(self, l_min: int = 2) -> int:
        """The most unstable mode l* of Eq. 25 (l ≥ ``l_min``)."""
        return most_unstable_mode(
            self.b, self.a2, self.lam, self.d, self.c0, self.p, l_min=l_min, a4=self.a4
        ).l


# ----------------------------------------------------------------------------- physics


def chemical_potential(geo: Geometry, phi: np.ndarray, params: ImpurityParams) -> np.ndarray:
    r"""μ = δF/δΦ/√g = −bΔ̃φ + a2 φ + a4 φ³ − λH, the bracket of Eq. 22."""
    return (
        -params.b * geo.laplace_beltrami(phi)
        + params.a2 * phi
        + params.a4 * phi**3
        - params.lam * geo.h
    )


def impurity_velocity(geo: Geometry, phi: np.ndarray, params: ImpurityParams) -> np.ndarray:
    r"""The impurity terms of Eq. 19:
    λ(2C1C2φ − Δ̃φ) − [b/2 (∂_sφ)² (C1 − C2) + (a2/2 φ² + a4/4 φ⁴) H]."""
    phi_s = geo.ds(phi, +1)
    out = params.lam * (2.0 * geo.gaussian * phi - geo.laplace_beltrami(phi))
    out = out - 0.5 * params.b * phi_s**2 * (geo.c1 - geo.c2)
    out = out - (0.5 * params.a2 * phi**2 + 0.25 * params.a4 * phi**4) * geo.h
    return out


def normal_velocity(
    geo: Geometry,
    phi: np.ndarray,
    params: ImpurityParams,
    sigma: Any = 0.0,
    drift: Any = 0.0,
) -> np.ndarray:
    r"""v_n of Eq. 19 (κ = η = 1): v_c + impurity terms − σH − p, plus the rigid drift
    ``drift``·n_z that pins the centre (see :mod:`vesicle.model.dynamics`)."""
    vn = bending_velocity(geo, params.c0) + impurity_velocity(geo, phi, params)
    return vn - sigma * geo.h - params.p + drift * geo.normal[1]


def phi_rate(
    geo: Geometry, phi: np.ndarray, vn: np.ndarray, vt: np.ndarray, params: ImpurityParams
) -> np.ndarray:
    r"""∂_tφ at a grid node moving with v_n n + v_t t (Eq. 22):
    v_t ∂_sφ − φHv_n + d Δ̃μ."""
    mu = chemical_potential(geo, phi, params)
    return vt * geo.ds(phi, +1) - phi * geo.h * vn + params.d * geo.laplace_beltrami(mu)


def free_energy(geo: Geometry, phi: np.ndarray, params: ImpurityParams) -> dict[str, float]:
    r"""The parts of F (Eqs. 1, 16-18) in units of 8πκ, and their sum ``total``.

    ``bending`` ½∫(H − c0)² dA, ``gradient`` ∫ b/2 (∂_sφ)² dA, ``bulk`` ∫ f(φ) dA,
    ``coupling`` −λ∫Hφ dA, ``pressure`` pV (the σA term is constant at fixed area).
    F is not a strict Lyapunov function of Eqs. 19 and 22: the term φHv_n of Eq. 22
    adds −∫μφHv_n dA to dF/dt, cubic in the perturbation.
    """
    phi_s = geo.ds(phi, +1)
    parts = {
        "bending": geo.energy(params.c0),
        "gradient": geo.integrate(0.5 * params.b * phi_s**2) / ENERGY_UNIT,
        "bulk": geo.integrate(0.5 * params.a2 * phi**2 + 0.25 * params.a4 * phi**4) / ENERGY_UNIT,
        "coupling": -params.lam * geo.integrate(geo.h * phi) / ENERGY_UNIT,
        "pressure": params.p * geo.volume / ENERGY_UNIT,
    }
    parts["total"] = float(sum(parts.values()))
    return parts


def conserve(geo: Geometry, phi: np.ndarray) -> tuple[np.ndarray, float]:
    """φ − Q/A with Q = ∫φ dA: the field with exactly zero discrete integral (Eq. 20), and
    the shift Q/A applied."""
    shift = geo.integrate(phi) / geo.area
    return phi - shift, shift


# ----------------------------------------------------------------------------- initial data


def node_polar_angles(contour: Contour, zc: float = 0.0) -> np.ndarray:
    """Polar angle θ ∈ [0, π] of every node about (0, zc)."""
    return np.arctan2(contour.rho, contour.z - zc)


def legendre_field(contour: Contour, amplitudes: dict[int, float] | np.ndarray) -> np.ndarray:
    r"""φ_i = Σ_l ζ_l P_l(cos θ_i) at the nodes, θ_i the polar angle about the origin, shifted
    so that ∫φ dA = 0 exactly.

    ``amplitudes`` maps l → ζ_l, or is an array with ζ_l at index l.
    """
    if not isinstance(amplitudes, dict):
        amplitudes = dict(enumerate(np.asarray(amplitudes, dtype=float)))
    x = np.cos(node_polar_angles(contour))
    phi = np.zeros_like(x)
    for l, c in amplitudes.items():
        check_int("l", l, 0, 400)
        c = check_finite(f"amplitude[{l}]", c)
        if c:
            phi = phi + c * eval_legendre(int(l), x)
    return conserve(contour.geometry(), phi)[0]


def noise_amplitudes(seed: int, l_noise: int = 32, amplitude: float = 1e-3) -> np.ndarray:
    """ζ_l, l = 0..l_noise: ζ_0 = 0 (zero mean) and ζ_l uniform in [−amplitude, amplitude]
    for 1 ≤ l ≤ l_noise, from ``np.random.default_rng(seed)`` (the start of Figs. 5-9)."""
    rng = np.random.default_rng(seed)
    out = np.zeros(l_noise + 1)
    out[1:] = rng.uniform(-amplitude, amplitude, size=l_noise)
    return out


# ----------------------------------------------------------------------------- diagnostics


def domain_count(phi: np.ndarray, threshold: float = DOMAIN_THRESHOLD) -> int:
    """Number of impurity-rich arcs in the meridional cross-section (see module docstring):
    sign changes of φ from pole to pole among the nodes with |φ| ≥ threshold·max|φ|."""
    phi = np.asarray(phi, dtype=float)
    amp = float(np.max(np.abs(phi))) if phi.size else 0.0
    if amp == 0.0:
        return 0
    signs = np.sign(phi[np.abs(phi) >= threshold * amp])
    return int(np.count_nonzero(signs[1:] != signs[:-1]))


def dominant_mode(spectrum: np.ndarray, l_min: int = 1) -> int:
    """The l ≥ ``l_min`` of largest power |c_l|²·2/(2l + 1)
    (:func:`vesicle.impurities.spectra.dominant_mode`)."""
    return _dominant_mode(spectrum, l_min=l_min)


def arclength_spectrum(phi: np.ndarray, l_max: int, contour: Contour | None = None) -> np.ndarray:
    r"""ζ_l, l = 0..l_max, of φ against the arclength angle θ_s = π(1 − s/L).

    c_l = (2l + 1)/2 ∫_0^π φ P_l(cos θ_s) sin θ_s dθ_s, with dθ_s = (π/L) g du on the nodes
    of ``contour`` (s_i the cumulative arclength, g = ds/du; equal chords if no contour is
    given) and the fourth-order weights of :func:`vesicle.model.operators.odd_quadrature_weights`
    in u (the integrand is odd about both poles).  On the sphere θ_s is the polar angle;
    near it the two spectra agree to first order, and unlike the polar-angle spectrum this
    one stays defined when the contour is no longer star-shaped about the origin (tubes,
    necks of the late stage).
    """
    phi = np.asarray(phi, dtype=float)
    n = len(phi) - 1
    if contour is None:
        theta = np.pi * (1.0 - np.arange(n + 1) / n)
        dtheta = np.full(n + 1, np.pi / n)
    else:
        geo = contour.geometry()
        s = geo.arclength
        theta = np.pi * (1.0 - s / s[-1])
        dtheta = np.pi * geo.g / s[-1]
    w = odd_quadrature_weights(n) * dtheta * np.sin(theta)
    ls = np.arange(l_max + 1)
    p = eval_legendre(ls[:, None], np.cos(theta)[None, :])
    return (2 * ls + 1) / 2.0 * (p @ (w * phi))


def project_constraints(rho: np.ndarray, z: np.ndarray, area: float = AREA_SPHERE):
    """Move the nodes along the exact gradient of the discrete area until A = ``area``
    (at most two Newton iterations, quadratic convergence; none once A is within four
    rounding units of the target), then shift z so that (z_0 + z_N)/2 = 0: the
    projection onto the constraints after a linearised step."""
    rho = rho.copy()
    z = z.copy()
    for _ in range(2):
        geo = Geometry(rho, z)
        gap = area - geo.area
        if abs(gap) <= 4.0 * np.finfo(float).eps * area:
            break
        gr, gz = geo.area_gradient()
        gr[0] = gr[-1] = 0.0
        c = gap / float(gr @ gr + gz @ gz)
        rho = rho + c * gr
        z = z + c * gz
    z = z - 0.5 * (z[0] + z[-1])
    return rho, z


def _shape_amplitude(rho: np.ndarray, z: np.ndarray) -> float:
    """max |r − mean r| of the distance r of the nodes from the origin."""
    r = np.hypot(rho, z)
    return float(np.max(np.abs(r - np.mean(r))))


# ----------------------------------------------------------------------------- implicit system


class _Layout:
    """y = [ρ_1..ρ_{N−1}, z_0..z_N, φ_0..φ_N, W, σ, drift] (W: the gauge's unknowns, none
    for equal chords); rows = [normal 0..N, gauge, φ 0..N, area, drift]."""

    names = ("sigma", "drift")

    def __init__(self, n: int, gauge: Gauge):
        self.n = n
        self.gauge = gauge
        self.n_w = gauge.extra(n)
        self.off_z = n - 1
        self.off_phi = self.off_z + n + 1
        self.off_w = self.off_phi + n + 1
        self.off_lam = self.off_w + self.n_w
        self.size = self.off_lam + 2
        self.row_gauge = n + 1
        self.row_phi = self.row_gauge + n - 1 + self.n_w
        self.n_local = self.row_phi + n + 1

    def pack(self, rho, z, phi, sigma, drift) -> np.ndarray:
        """y of a state; the gauge unknowns are those that go with the nodes."""
        w = self.gauge.smoothed(rho, z)
        return np.concatenate((rho[1:-1], z, phi, w, [sigma, drift]))

    def unpack(self, y):
        """(ρ, z, φ, σ, drift, W) of one state y, or of a batch (one state per row; σ and
        drift then of shape (k, 1), broadcasting against the node fields)."""
        n = self.n
        rho = np.zeros((*y.shape[:-1], n + 1))
        rho[..., 1:-1] = y[..., : self.off_z]
        z = y[..., self.off_z : self.off_phi]
        phi = y[..., self.off_phi : self.off_w]
        w = y[..., self.off_w : self.off_lam]
        if y.ndim == 1:
            return rho, z, phi, y[self.off_lam], y[self.off_lam + 1], w
        return rho, z, phi, y[:, self.off_lam, None], y[:, self.off_lam + 1, None], w


class _Linearisation:
    """A linearisation of the step at one state y: the right-hand side ``res`` (steady
    local rows and constraint rows), the banded stiffness ``stiff`` (band storage of
    :class:`vesicle.numerics.banded.BandPattern`, possibly from another state, see
    :meth:`_ImplicitSystem.relinearise`), and the analytic parts at y: the mass entries
    ``mass`` (the 1/Δt terms), the multiplier columns ``cols`` and the constraint rows
    ``rows``."""

    __slots__ = ("cols", "geo", "mass", "res", "rows", "stiff", "y")

    def __init__(self, y, res, geo, stiff, mass, cols, rows):
        self.y = y
        self.res = res
        self.geo = geo
        self.stiff = stiff
        self.mass = mass
        self.cols = cols
        self.rows = rows


class _ImplicitSystem:
    """Residual, Jacobian and linearly implicit steps of the coupled system.

    The matrix of a step, M/Δt + K, is the bordered banded matrix of
    :mod:`vesicle.numerics.banded`: its local block (the rows and unknowns of the nodes, sorted by
    node) has a half-bandwidth of about 4 fields × ``BAND`` nodes, its border are the two
    multiplier columns (σ, drift) and the two constraint rows (area, centre)."""

    def __init__(self, params: ImpurityParams, n: int, gauge: Gauge = DEFAULT_GAUGE):
        self.params = params
        self.problem = params.problem
        self.lay = _Layout(n, gauge)
        lay = self.lay
        row_node = np.concatenate((np.arange(n + 1), gauge.row_nodes(n), np.arange(n + 1)))
        fields = ((1, n - 1, 0), (0, n, lay.off_z), (0, n, lay.off_phi))
        self.groups = colour_groups(row_node, fields, max(BAND, gauge.band))
        if lay.n_w:
            # W_j enters only the gauge rows of nodes j, j + 1 and the smoothing rows of
            # chords j − 1..j + 1 (vesicle.model.gauge): three colours suffice
            self.groups += colour_groups(row_node, ((0, n - 1, lay.off_w),), 1)
        # the band pattern: rows and unknowns sorted by node, then by field
        n_rho, n_g = n - 1, n - 1 + lay.n_w
        row_kind = np.concatenate(
            (np.zeros(n + 1), np.ones(n - 1), np.full(lay.n_w, 2.0), np.full(n + 1, 3.0))
        )
        col_node = np.concatenate(
            (np.arange(1, n), np.arange(n + 1), np.arange(n + 1), np.arange(lay.n_w))
        )
        col_kind = np.concatenate(
            (np.zeros(n_rho), np.ones(n + 1), np.full(n + 1, 2.0), np.full(lay.n_w, 3.0))
        )
        assert len(row_kind) == len(row_node) == lay.n_local == len(col_node)
        assert n_g == lay.row_phi - lay.row_gauge
        fd_rows = np.concatenate([g[1] for g in self.groups])
        fd_cols = np.concatenate([g[2] for g in self.groups])
        inner = np.arange(1, n)
        nodes = np.arange(n + 1)
        m_rows = np.concatenate(
            (inner, nodes, lay.row_phi + nodes, lay.row_phi + inner, lay.row_phi + nodes)
        )
        m_cols = np.concatenate(
            (inner - 1, lay.off_z + nodes, lay.off_phi + nodes, inner - 1, lay.off_z + nodes)
        )
        self.pattern = BandPattern(
            row_node + row_kind / 8.0,
            col_node + col_kind / 8.0,
            np.concatenate((fd_rows, m_rows)),
            np.concatenate((fd_cols, m_cols)),
        )
        self._fd_index = self.pattern.index(fd_rows, fd_cols)
        self._mass_index = self.pattern.index(m_rows, m_cols)

    # local rows, vectorised over columns of y -------------------------------------------
    def local_steady(self, y: np.ndarray, geo: Geometry | None = None):
        """Local rows without the 1/Δt terms: [−v_n, gauge, −dΔ̃μ], for y of shape (size,)
        or (k, size) (a batch of states, one per row); ``geo``: the geometry of y's nodes
        if at hand."""
        lay = self.lay
        rho, z, phi, sigma, drift, w = lay.unpack(y)
        if geo is None:
            geo = Geometry(rho, z)
        vn = normal_velocity(geo, phi, self.params, sigma, drift)
        mu = chemical_potential(geo, phi, self.params)
        gauge = lay.gauge.rows(rho, z, w)
        lap = self.params.d * geo.laplace_beltrami(mu)
        return np.concatenate((-vn, gauge, -lap), axis=-1), geo, vn

    def residual(self, y: np.ndarray, geo: Geometry | None = None):
        """Steady local rows and the constraint rows at y (the right-hand side of a step)."""
        loc, geo, vn = self.local_steady(y, geo)
        vals = constraint_values(geo, self.problem)
        cons = [vals["sigma"] / AREA_SPHERE, vals["drift"]]
        return np.concatenate((loc, cons)), geo, vn

    def stiffness(self, y: np.ndarray, f_loc: np.ndarray, geo: Geometry) -> np.ndarray:
        """∂(steady local rows)/∂(local unknowns) in band storage: forward coloured finite
        differences of step 1e-7 Δs (:func:`vesicle.numerics.jacobian.banded_fd`, all perturbed
        states in one vectorised call; 30 with the adaptive gauge).  The multiplier
        columns and the constraint rows, analytic, are in :meth:`point`.

        Forward differences agree with central ones to 3e-7, 2e-6 and 4e-6 of the largest
        entry of each row at N = 32, 64, 120: far below what the steps need, since they
        are second order for any K (module docstring) and use K of the step's start
        also at its midpoint."""
        eps = 1e-7 * float(np.min(geo.chords))
        _, _, v = banded_fd(
            lambda yb: self.local_steady(yb)[0],
            y,
            f_loc,
            self.groups,
            eps=eps,
            central=False,
            batched=True,
        )
        ab = self.pattern.zeros()
        ab.flat[self._fd_index] = v
        return ab

    def point(self, y: np.ndarray, res: np.ndarray, geo: Geometry):
        """The analytic parts of the linearisation at y: the mass entries (∂/∂y of the 1/Δt
        terms at r = r_old: n·δr in the normal rows and δφ − (t·δr)∂_sφ + φH(n·δr) in the
        φ rows), the multiplier columns (−v_n depends on σ through +σH and on the drift
        through −drift·n_z) and the constraint rows (the exact gradients of the area and
        of the centre)."""
        lay = self.lay
        n = lay.n
        _, _, phi, _, _, _ = lay.unpack(y)
        n_r, n_z = geo.normal
        t_r, t_z = geo.tangent
        phi_s = geo.ds(phi, +1)
        ph = phi * geo.h
        mass = np.concatenate(
            (
                n_r[1:-1],
                n_z,
                np.ones(n + 1),
                (-t_r * phi_s + ph * n_r)[1:-1],
                -t_z * phi_s + ph * n_z,
            )
        )
        cols = np.zeros((lay.n_local, 2))
        cols[: n + 1, 0] = geo.h
        cols[: n + 1, 1] = -n_z
        rows = np.zeros((2, lay.n_local))
        grads = constraint_gradients(geo, self.problem)
        for a, (name, scale) in enumerate((("sigma", AREA_SPHERE), ("drift", 1.0))):
            gr, gz = grads[name]
            rows[a, : lay.off_phi] = np.concatenate((gr[1:-1], gz)) / scale
        return mass, cols, rows

    def linearisation(self, y: np.ndarray, geo: Geometry | None = None) -> _Linearisation:
        """The linearisation at y, with the stiffness at y."""
        res, geo, _ = self.residual(y, geo)
        stiff = self.stiffness(y, res[: self.lay.n_local], geo)
        return _Linearisation(y, res, geo, stiff, *self.point(y, res, geo))

    def relinearise(
        self, lin: _Linearisation, y: np.ndarray, geo: Geometry | None = None
    ) -> _Linearisation:
        """The linearisation at y with the stiffness of ``lin`` (from another state) and
        the residual and analytic parts at y."""
        res, geo, _ = self.residual(y, geo)
        return _Linearisation(y, res, geo, lin.stiff, *self.point(y, res, geo))

    def factor(self, lin: _Linearisation, dt: float) -> BorderedLU:
        """LU of the matrix M/Δt + K of a linearly implicit Euler step from ``lin``."""
        ab = lin.stiff.copy()
        ab.flat[self._mass_index] += lin.mass / dt
        return BorderedLU(self.pattern, ab, lin.cols, lin.rows)

    def solve(self, lin: _Linearisation, dt: float) -> np.ndarray:
        """The increment of one linearly implicit Euler step of size dt from the point of
        ``lin``: (M/Δt + K) Δy = −R."""
        return self.factor(lin, dt).solve(-lin.res)

    def extrapolated_step(
        self, lin: _Linearisation, dt: float, y_k: np.ndarray | None = None, reuse=math.inf
    ):
        """One adaptive step from the state of ``lin``: (2y₂ − y₁, y₁, y₂, the
        linearisation at the midpoint, the state whose stiffness it carries), y₁ one
        linearly implicit Euler step of dt and y₂ two of dt/2, each solve with the
        residual, mass and border of the point it starts from.  The two solves from y use
        the stiffness of ``lin`` (built at ``y_k``, default y); the one from the midpoint
        a new stiffness unless the midpoint is within ``reuse`` of ``y_k`` (default: the
        stiffness of ``lin`` there too).  Module docstring."""
        y = lin.y
        y1 = y + self.solve(lin, dt)
        ym = y + self.solve(lin, 0.5 * dt)
        lin_m, y_km = _linearise(self, lin, ym, y if y_k is None else y_k, reuse)
        y2 = ym + self.solve(lin_m, 0.5 * dt)
        return 2.0 * y2 - y1, y1, y2, lin_m, y_km

    def matrix(self, lin: _Linearisation, dt: float) -> sp.csc_matrix:
        """M/Δt + K of ``lin`` as a sparse matrix in the order of the unknowns (for checks)."""
        lay = self.lay
        ab = lin.stiff.copy()
        ab.flat[self._mass_index] += lin.mass / dt
        out = np.zeros((lay.size, lay.size))
        out[: lay.n_local, : lay.n_local] = self.pattern.dense(ab)
        out[: lay.n_local, lay.n_local :] = lin.cols
        out[lay.n_local :, : lay.n_local] = lin.rows
        return sp.csc_matrix(out)


def _bad_state(rho: np.ndarray, z: np.ndarray, phi: np.ndarray, gauge: Gauge = EQUAL) -> str:
    """Why a state is unusable, or ''."""
    if not (np.all(np.isfinite(rho)) and np.all(np.isfinite(z)) and np.all(np.isfinite(phi))):
        return "non-finite state"
    if gauge.collapsed(rho, z):
        return "nodes colliding"
    if np.any(rho[1:-1] <= 0.0):
        return "contour crossed the axis"
    return ""


# ----------------------------------------------------------------------------- explicit scheme


def constrained_velocity(
    geo: Geometry,
    phi: np.ndarray,
    params: ImpurityParams,
    *,
    gamma: float = 0.0,
    gauge: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, float, float]:
    """(v_n, σ, drift) of Eq. 19 with the multipliers fixed by the linear conditions of
    Eq. 6: dA/dt = −γ(A − 4π) and d/dt (z_0 + z_N)/2 = −γ (z_0 + z_N)/2, for the node
    velocity v_n n + v_t t with v_t of Eq. 10 plus an extra tangential ``gauge`` velocity
    (ρ̇, ż) of the nodes."""
    problem = params.problem
    v0 = normal_velocity(geo, phi, params)
    phis = {"sigma": -geo.h, "drift": geo.normal[1]}
    grads = constraint_gradients(geo, problem)
    vals = constraint_values(geo, problem)
    names = list(phis)
    adj = {j: velocity_adjoint(geo, grads[j]) for j in names}
    a = np.array([[adj[j] @ phis[k] for k in names] for j in names])
    rhs = []
    for j in names:
        r = -gamma * vals[j] - adj[j] @ v0
        if gauge is not None:
            r -= grads[j][0] @ gauge[0] + grads[j][1] @ gauge[1]
        rhs.append(r)
    sigma, drift = np.linalg.solve(a, np.array(rhs))
    vn = v0 + sigma * phis["sigma"] + drift * phis["drift"]
    return vn, float(sigma), float(drift)


def energy_rate(geo: Geometry, phi: np.ndarray, params: ImpurityParams) -> dict[str, float]:
    r"""The budget of dF/dt (8πκ per unit time) under Eqs. 19 and 22 at fixed area.

    With u_n = −δF/δr at fixed Φ (Eq. 19 without the multipliers) and v_n the constrained
    normal velocity (:func:`constrained_velocity`),

    .. math::

        rac{dF}{dt} = -\int u_n v_n\,dA - \int \mu\,\phi H v_n\,dA
                        + d\int \mu\,	ilde\Delta\mu\,dA ,

    the last term being −d∫(∂_sμ)² dA.  The first and last terms are dissipative; the
    middle one comes from the φHv_n term of Eq. 22, which Eq. 19 (the variation at fixed Φ)
    does not balance, so F need not decrease.  Tangential motion is a reparametrisation and
    does not enter.
    """
    un = normal_velocity(geo, phi, params)
    vn, _, _ = constrained_velocity(geo, phi, params)
    mu = chemical_potential(geo, phi, params)
    out = {
        "shape": -geo.integrate(un * vn) / ENERGY_UNIT,
        "dilution": -geo.integrate(mu * phi * geo.h * vn) / ENERGY_UNIT,
        "diffusion": params.d * geo.integrate(mu * geo.laplace_beltrami(mu)) / ENERGY_UNIT,
    }
    out["total"] = float(sum(out.values()))
    return out


def _explicit_step_fields(geo: Geometry, phi: np.ndarray, params: ImpurityParams, dt: float):
    """(ρ̇, ż, φ̇, σ, drift) of the paper's explicit scheme at one state."""
    # weak pull toward equal chords (as in vesicle.solvers.integrators.explicit)
    s = geo.arclength
    pull = (0.01 / dt) * (s[-1] * np.arange(geo.n + 1) / geo.n - s)
    pull[0] = pull[-1] = 0.0
    t_r, t_z = geo.tangent
    vn, sigma, drift = constrained_velocity(
        geo, phi, params, gamma=0.02 / dt, gauge=(pull * t_r, pull * t_z)
    )
    q = cumulative_integral(vn * geo.c2 * geo.g)
    vt = -q + (s / s[-1]) * q[-1] + pull  # Eq. 10 plus the pull
    vt[0] = vt[-1] = 0.0
    n_r, n_z = geo.normal
    rdot = vn * n_r + vt * t_r
    zdot = vn * n_z + vt * t_z
    rdot[0] = rdot[-1] = 0.0
    return rdot, zdot, phi_rate(geo, phi, vn, vt, params), sigma, drift


def explicit_dt(n: int, params: ImpurityParams) -> float:
    """Forward-Euler step of the explicit scheme: 0.03 Δs⁴ min(1, 1/(d b)), Δs = π/N."""
    ds = math.pi / n
    return 0.03 * ds**4 * min(1.0, 1.0 / (params.d * params.b))


# ----------------------------------------------------------------------------- runs


@dataclass
class ImpurityRun:
    """A simulation of Eqs. 19 and 22 recorded at ``times``.

    Attributes
    ----------
    params, n, method, seed : what was run (``seed`` None for a non-random start).
    times : (T,) frame times; rho, z, phi : (T, N+1) node values; sigma : (T,) tension.
    status : ``"completed"``, ``"diverged"`` (a step failed even at the smallest Δt: the
        frames stop there) or ``"stopped"`` (step or wall-time budget).
    stats : steps, rejected steps, smallest and largest Δt, wall time, largest conservation
        shift relative to max|φ|.
    init : the start (``noise`` amplitudes ζ_l, l_noise, amplitude) for the provenance.
    """

    params: ImpurityParams
    n: int
    method: str
    times: np.ndarray
    rho: np.ndarray
    z: np.ndarray
    phi: np.ndarray
    sigma: np.ndarray
    status: str = "completed"
    message: str = ""
    seed: int | None = None
    t_end: float = 0.0
    stats: dict[str, Any] = field(default_factory=dict)
    init: dict[str, Any] = field(default_factory=dict)
    l_max: int = L_MAX_SPECTRUM
    _diag: dict[str, np.ndarray] | None = field(default=None, repr=False)

    # ---------------------------------------------------------------- diagnostics
    @property
    def diagnostics(self) -> dict[str, np.ndarray]:
        """Per-frame spectra, modes, domain counts, area, volume, ∫φ dA, the bending energy
        (``energy``), F (``free_energy``, Eqs. 1 and 16-18) and each node's s/L."""
        if self._diag is None:
            keys = (
                "shape_spectrum",
                "phi_spectrum",
                "phi_spectrum_s",
                "dominant_mode",
                "shape_dominant_mode",
                "domain_count",
                "area",
                "volume",
                "phi_integral",
                "energy",
                "free_energy",
                "arclength_fraction",
                "phi_max",
                "shape_amplitude",
            )
            out: dict[str, list] = {k: [] for k in keys}
            for rho, z, phi in zip(self.rho, self.z, self.phi):
                geo = Geometry(rho, z)
                ps = field_spectrum(rho, z, phi, self.l_max)
                ss = shape_spectrum(rho, z, self.l_max)
                pa = arclength_spectrum(phi, self.l_max, Contour(rho, z))
                out["phi_spectrum"].append(ps)
                out["phi_spectrum_s"].append(pa)
                out["shape_spectrum"].append(ss)
                out["dominant_mode"].append(dominant_mode(pa, 1))
                out["shape_dominant_mode"].append(dominant_mode(ss, 2))
                out["domain_count"].append(domain_count(phi))
                out["area"].append(geo.area)
                out["volume"].append(geo.volume)
                out["phi_integral"].append(geo.integrate(phi))
                parts = free_energy(geo, phi, self.params)
                out["energy"].append(parts["bending"])
                out["free_energy"].append(parts["total"])
                out["arclength_fraction"].append(geo.arclength / geo.arclength[-1])
                out["phi_max"].append(float(np.max(np.abs(phi))))
                out["shape_amplitude"].append(_shape_amplitude(rho, z))
            self._diag = {k: np.asarray(v) for k, v in out.items()}
        return self._diag

    def early_index(self, fraction: float = 0.5) -> int:
        """The early stage: the first frame where max|φ| reaches ``fraction`` of its largest
        value over the run (the end of the linear growth, the pattern just formed)."""
        amp = self.diagnostics["phi_max"]
        return int(np.argmax(amp >= fraction * np.max(amp)))

    def early_window(self) -> tuple[int, int, int]:
        """(i50, i90, i_dom): the frames where max|φ| first reaches 50 % and 90 % of its
        largest value, and the first frame of [i50, i90] with the largest domain count.

        The linear instability has formed its pattern by i50 and saturated by i90; domains
        only merge afterwards.  Near the poles a P_l mode is larger than near the equator, so
        at i50 the equatorial domains can still be below the 10 % threshold of
        :func:`domain_count`: the early domain count is the largest count in the window.
        """
        i50 = self.early_index(0.5)
        i90 = max(self.early_index(0.9), i50)
        dc = self.diagnostics["domain_count"][i50 : i90 + 1]
        return i50, i90, i50 + int(np.argmax(dc))

    def summary(self) -> dict[str, Any]:
        """A JSON-able digest: l* of Eq. 25, early and late dominant modes and domain counts
        (early: see :meth:`early_window`; the modes at i50, the domain count the largest in
        the window), conservation of ∫φ dA and of the area, t_end and the wall time."""
        dg = self.diagnostics
        ie, i90, idom = self.early_window()
        early_dc = int(dg["domain_count"][idom])
        # a pattern formed if max|φ| grew well above its start (else "early" is meaningless)
        formed = bool(np.max(dg["phi_max"]) > 2.0 * dg["phi_max"][0])
        lstar = most_unstable_mode(
            self.params.b,
            self.params.a2,
            self.params.lam,
            self.params.d,
            self.params.c0,
            self.params.p,
            l_min=2,
        )
        return {
            "params": self.params.as_dict(),
            "n": self.n,
            "method": self.method,
            "seed": self.seed,
            "status": self.status,
            "message": self.message,
            "l_star_linear": lstar.l,
            "beta_star_linear": lstar.beta_plus,
            "t_early": float(self.times[ie]),
            "t_saturated": float(self.times[i90]),
            "t_early_domains": float(self.times[idom]),
            "early_dominant_mode": int(dg["dominant_mode"][ie]),
            "late_dominant_mode": int(dg["dominant_mode"][-1]),
            "early_shape_dominant_mode": int(dg["shape_dominant_mode"][ie]),
            "late_shape_dominant_mode": int(dg["shape_dominant_mode"][-1]),
            "early_domain_count": early_dc,
            "late_domain_count": int(dg["domain_count"][-1]),
            "pattern_formed": formed,
            "coarsened": formed and bool(dg["domain_count"][-1] < early_dc),
            "max_domain_count": int(np.max(dg["domain_count"])),
            "max_abs_phi_integral": float(np.max(np.abs(dg["phi_integral"]))),
            "max_rel_area_error": float(np.max(np.abs(dg["area"] / AREA_SPHERE - 1.0))),
            "late_phi_max": float(dg["phi_max"][-1]),
            "late_reduced_volume": reduced_volume(float(dg["area"][-1]), float(dg["volume"][-1])),
            "t_end": float(self.times[-1]),
            "t_end_requested": float(self.t_end),
            "frames": len(self.times),
            **self.stats,
        }

    def to_dataset(self):
        """The run as an :class:`xarray.Dataset` with dimensions ``time``, ``s`` and ``l``."""
        import xarray as xr

        from vesicle.model.datasets import provenance, var
        from vesicle.model.variables import var as named

        dg = self.diagnostics
        geo_len = [Geometry(r, z).arclength[-1] for r, z in zip(self.rho, self.z)]
        ls = np.arange(self.l_max + 1)
        t = ("time",)
        ts = ("time", "s")
        tl = ("time", "l")
        ds = xr.Dataset(
            {
                "rho": named("rho", self.rho, ts),
                "z": named("z", self.z, ts),
                "phi": named("phi", self.phi, ts),
                "arclength_fraction": named("arclength_fraction", dg["arclength_fraction"], ts),
                "shape_spectrum": var(
                    dg["shape_spectrum"],
                    tl,
                    "dimensionless",
                    "Legendre coefficient delta_l of r(theta)/R - 1 about the origin",
                ),
                "phi_spectrum": var(
                    dg["phi_spectrum"],
                    tl,
                    "concentration",
                    "Legendre coefficient zeta_l of phi(theta) about the origin",
                ),
                "dominant_mode": var(
                    dg["dominant_mode"].astype(np.int32),
                    t,
                    "dimensionless",
                    "l >= 1 of largest power zeta_l^2 2/(2l+1) of the phi spectrum",
                ),
                "shape_dominant_mode": var(
                    dg["shape_dominant_mode"].astype(np.int32),
                    t,
                    "dimensionless",
                    "l >= 2 of largest power of the shape spectrum",
                ),
                "domain_count": var(
                    dg["domain_count"].astype(np.int32),
                    t,
                    "dimensionless",
                    "impurity-rich arcs in the meridional cross-section: sign changes of phi "
                    f"pole to pole among nodes with |phi| >= {DOMAIN_THRESHOLD} max|phi|",
                ),
                "area": var(dg["area"], t, "area", "membrane area (held at 4 pi)"),
                "volume": var(dg["volume"], t, "volume", "enclosed volume"),
                "phi_integral": var(
                    dg["phi_integral"], t, "dimensionless", "integral of phi dA (Eq. 20)"
                ),
                "energy": named("energy", dg["energy"], t, comment="with c0: (H - c0)^2"),
                "free_energy": named(
                    "free_energy",
                    dg["free_energy"],
                    t,
                    comment="bending + impurity (Eqs. 17-18) + coupling (Eq. 16) + pV",
                ),
                "phi_max": var(dg["phi_max"], t, "concentration", "max |phi| over the nodes"),
                "shape_amplitude": var(
                    dg["shape_amplitude"],
                    t,
                    "length",
                    "max |r - mean r| of the node distance r from the origin",
                ),
                "sigma": named("sigma", self.sigma, t),
                "contour_length": var(
                    np.asarray(geo_len), t, "length", "arclength L of the meridian"
                ),
            },
            coords={
                "time": var(self.times, "time", "time", "simulated time"),
                "s": named("s", np.arange(self.n + 1), "s"),
                "l": var(ls, "l", "dimensionless", "Legendre degree"),
            },
        )
        if "noise" in self.init:
            amp = np.zeros(self.l_max + 1)
            noise = np.asarray(self.init["noise"])
            k = min(len(noise), self.l_max + 1)
            amp[:k] = noise[:k]
            ds["initial_phi_amplitude"] = var(
                amp, ("l",), "concentration", "Legendre amplitudes zeta_l of phi at t = 0"
            )
        ds.attrs.update(
            provenance(
                model="curvature-coupled impurities, Eqs. 19 and 22 (Sec. 5)",
                method=self.method,
                N=self.n,
                seed=self.seed,
                status=self.status,
                message=self.message,
                t_end=self.t_end,
                params=self.params.as_dict(),
                init={k: v for k, v in self.init.items() if k != "noise"},
                stats=self.stats,
                domain_threshold=DOMAIN_THRESHOLD,
                summary=self.summary(),
                **{f"param_{k}": v for k, v in self.params.as_dict().items()},
            )
        )
        return ds


def frame_times(t_end: float, n_frames: int, spacing: str = "log") -> np.ndarray:
    """Frame times in [0, t_end]: t = 0 and ``n_frames − 1`` times, geometric from
    1e-3 t_end (``"log"``, resolving both the fast early growth and the slow coarsening) or
    equally spaced (``"linear"``)."""
    t_end = check_range("t_end", t_end, 0.0, None, lo_open=True)
    n_frames = check_int("n_frames", n_frames, 2, 100000)
    if spacing == "log":
        rest = np.geomspace(1e-3 * t_end, t_end, n_frames - 1)
    elif spacing == "linear":
        rest = np.linspace(0.0, t_end, n_frames)[1:]
    else:
        raise ParameterError("spacing", spacing, "must be 'log' or 'linear'")
    return np.concatenate(([0.0], rest))


def simulate(
    params: ImpurityParams,
    contour: Contour,
    phi: np.ndarray,
    times: np.ndarray,
    *,
    method: str = "implicit",
    dt: float | None = None,
    dt0: float = 1e-6,
    dt_max: float = 1e-2,
    rtol: float = 1e-3,
    atol: float = 1e-7,
    max_steps: int = 1_000_000,
    max_wall: float = math.inf,
    seed: int | None = None,
    init: dict[str, Any] | None = None,
    gauge: Gauge = DEFAULT_GAUGE,
    frozen: bool = False,
    reuse: float = JACOBIAN_REUSE,
) -> ImpurityRun:
    r"""Integrate Eqs. 19 and 22 from (``contour``, ``phi``) and record the state at ``times``.

    Parameters
    ----------
    params : the parameters of Eq. 23 and the pressure.
    contour : the start (area 4π for the area constraint to be met from the outset).
    phi : φ at the nodes at t = 0 (shifted to ∫φ dA = 0 before the first step).
    times : increasing frame times, the first ≥ 0 (frames are hit exactly).
    method : ``"implicit"`` (linearly implicit, see module docstring) or ``"explicit"``.
    dt : fixed step (implicit: plain linearly implicit Euler; explicit: default
        :func:`explicit_dt`).  ``None`` with ``"implicit"``: adaptive extrapolated steps.
    dt0, dt_max, rtol, atol : first step, largest step and the error tolerances of the
        adaptive scheme (error of a step ≤ rtol · amplitude + atol for φ and the shape).
    max_steps, max_wall : budgets; on exhaustion the run stops with status ``"stopped"``.
    seed, init : stored with the run for its provenance.
    gauge : the node placement of the implicit scheme (:mod:`vesicle.model.gauge`); an adaptive
        gauge first places the start's nodes (:meth:`vesicle.model.gauge.Gauge.place`, φ
        interpolated along the meridian), so that the first step carries no tangential
        redistribution (the explicit scheme keeps Eq. 10 and equal chords).
    frozen : with ``dt`` (implicit): every step of size ``dt`` solves with the LU of the
        first step's matrix M/Δt + K, the Jacobian frozen at the start (a residual and a
        back-substitution per step).  Still first order in time; about a steady state,
        e.g. the small perturbations of the sphere in :func:`linear_mode_rate`, it changes
        the linearised dynamics only by the drift of the Jacobian, of the order of the
        perturbation.
    reuse : adaptive steps (``dt`` None): the stiffness K built at an earlier point is
        used again while no local unknown (ρ, z, φ, W) has moved by more than ``reuse``
        since (0: a new K at the start and at the midpoint of every step); a step
        rejected with an older K at its start is retried with a new one at the same Δt
        (module docstring).

    Returns
    -------
    ImpurityRun
    """
    if method not in METHODS:
        raise ParameterError("method", method, f"must be one of {', '.join(METHODS)}")
    times = np.asarray(times, dtype=float)
    if times.ndim != 1 or len(times) < 1 or times[0] < 0 or np.any(np.diff(times) <= 0):
        raise ParameterError("times", times, "must be increasing times >= 0")
    if dt is not None:
        check_range("dt", dt, 0.0, None, lo_open=True)
    n = check_n(contour.n)
    t_wall = time.perf_counter()
    rho = contour.rho.copy()
    z = contour.z.copy()
    phi = np.asarray(phi, dtype=float).copy()
    if method == "implicit" and gauge.adaptive:
        rho, z, phi = gauge.place(rho, z, fields=(phi,))
    phi, _ = conserve(Geometry(rho, z), phi)
    frames: dict[str, list] = {"t": [], "rho": [], "z": [], "phi": [], "sigma": []}
    sigma = -0.5 * params.p  # the sphere's tension; refined by the first step
    drift = 0.0
    stats = {"steps": 0, "rejected": 0, "dt_min": math.inf, "dt_max": 0.0, "max_phi_shift": 0.0}
    status, message = "completed", ""
    t = 0.0
    k_next = 0

    def record():
        frames["t"].append(t)
        frames["rho"].append(rho.copy())
        frames["z"].append(z.copy())
        frames["phi"].append(phi.copy())
        frames["sigma"].append(float(sigma))

    while k_next < len(times) and times[k_next] <= t + 1e-14:
        record()
        k_next += 1

    if method == "explicit":
        step_dt = dt if dt is not None else explicit_dt(n, params)
        geo = Geometry(rho, z)
        while k_next < len(times):
            h = min(step_dt, times[k_next] - t)
            rdot, zdot, phidot, sigma, drift = _explicit_step_fields(geo, phi, params, step_dt)
            rho = rho + h * rdot
            z = z + h * zdot
            phi = phi + h * phidot
            geo = Geometry(rho, z)
            phi, shift = conserve(geo, phi)
            stats["max_phi_shift"] = max(
                stats["max_phi_shift"], abs(shift) / max(np.abs(phi).max(), 1e-300)
            )
            t += h
            stats["steps"] += 1
            stats["dt_min"] = min(stats["dt_min"], h)
            stats["dt_max"] = max(stats["dt_max"], h)
            if t >= times[k_next] - 1e-12 * step_dt:
                t = float(times[k_next])
                record()
                k_next += 1
                bad = _bad_state(rho, z, phi)
                if bad:
                    status, message = "diverged", bad
                    break
            if stats["steps"] >= max_steps or time.perf_counter() - t_wall > max_wall:
                status, message = "stopped", "step or wall-time budget reached"
                break
    else:
        sysm = _ImplicitSystem(params, n, gauge)
        lay = sysm.lay
        y = lay.pack(rho, z, phi, sigma, drift)
        # least-squares multipliers for the first linearisation
        geo = Geometry(rho, z)
        v0 = normal_velocity(geo, phi, params)
        a = np.stack([-geo.h, geo.normal[1]], axis=1)
        w = np.sqrt(np.maximum(geo.ops.w * geo.rho * geo.g, 1e-12))
        lam0, *_ = np.linalg.lstsq(a * w[:, None], -v0 * w, rcond=None)
        y[lay.off_lam :] = lam0
        h = dt if dt is not None else dt0
        frozen_lu = None  # the first step's LU, with ``frozen``
        lin = None  # the linearisation at the start of the adaptive step
        y_k = None  # the state whose stiffness ``lin`` carries
        retry = False  # the step is retried with a new stiffness
        geo_y = geo  # the geometry of y's nodes
        stats["jacobians"] = 0
        while k_next < len(times):
            if stats["steps"] >= max_steps or time.perf_counter() - t_wall > max_wall:
                status, message = "stopped", "step or wall-time budget reached"
                break
            target = times[k_next]
            step = min(h, target - t)
            hit = step >= target - t - 1e-14 * max(1.0, target)
            try:
                if dt is not None:
                    if frozen and abs(step - dt) <= 1e-9 * dt:
                        if frozen_lu is None:
                            lin = sysm.linearisation(y, geo_y)
                            stats["jacobians"] += 1
                            frozen_lu, res = sysm.factor(lin, dt), lin.res
                        else:
                            res = sysm.residual(y, geo_y)[0]
                        y_new = y + frozen_lu.solve(-res)
                    else:
                        y_new = y + sysm.solve(sysm.linearisation(y, geo_y), step)
                        stats["jacobians"] += 1
                    err = 0.0
                else:
                    # a rejected step keeps its start, and its stiffness unless retried
                    if lin is None or lin.y is not y or (retry and y_k is not y):
                        lin, y_k = _linearise(sysm, None if retry else lin, y, y_k, reuse, geo_y)
                        stats["jacobians"] += y_k is y
                    retry = False
                    y_new, y1, y2, lin_m, y_km = sysm.extrapolated_step(lin, step, y_k, reuse)
                    stats["jacobians"] += y_km is lin_m.y
                    err = _error_norm(lay, y1, y2, y, rtol, atol, lin.geo)
            except (RuntimeError, ValueError) as exc:  # singular matrix
                y_new, err = None, math.inf
                failure = f"linear solve failed: {exc}"
            else:
                failure = "" if y_new is None else _bad_state(*lay.unpack(y_new)[:3], lay.gauge)
            bad = failure or ("step error not finite" if not math.isfinite(err) else "")
            if bad or err > 1.0:
                stats["rejected"] += 1
                if dt is None and y_k is not y:  # retried with the stiffness of its start
                    retry = True
                    continue
                if dt is not None or step < 1e-14:
                    status, message = "diverged", bad or "step error above tolerance"
                    break
                h = step * (0.2 if bad else max(0.2, 0.9 / err**0.5))
                continue
            rho_n, z_n, phi_n, s_n, d_n, _ = lay.unpack(y_new)
            rho_n, z_n = project_constraints(rho_n, z_n)
            geo = Geometry(rho_n, z_n)
            phi_n, shift = conserve(geo, phi_n)
            amp = max(float(np.max(np.abs(phi_n))), 1e-300)
            stats["max_phi_shift"] = max(stats["max_phi_shift"], abs(shift) / amp)
            y = lay.pack(rho_n, z_n, phi_n, s_n, d_n)
            geo_y = geo
            if dt is None:  # the latest stiffness goes on to the next step
                lin, y_k = lin_m, y_km
            rho, z, phi, sigma = rho_n, z_n, phi_n, float(s_n)
            t = float(target) if hit else t + step
            stats["steps"] += 1
            stats["dt_min"] = min(stats["dt_min"], step)
            stats["dt_max"] = max(stats["dt_max"], step)
            if hit:
                record()
                k_next += 1
            if dt is None:
                grow = 3.0 if err == 0.0 else min(3.0, max(0.2, 0.9 / err**0.5))
                # a step cut short to hit a frame does not limit the next one
                h = min(dt_max, max(h, step) * grow if not hit else max(h, step * grow))
    stats["wall_time"] = time.perf_counter() - t_wall
    if not math.isfinite(stats["dt_min"]):
        stats["dt_min"] = 0.0
    return ImpurityRun(
        params=params,
        n=n,
        method=method,
        times=np.asarray(frames["t"]),
        rho=np.asarray(frames["rho"]),
        z=np.asarray(frames["z"]),
        phi=np.asarray(frames["phi"]),
        sigma=np.asarray(frames["sigma"]),
        status=status,
        message=message,
        seed=seed,
        t_end=float(times[-1]),
        stats=stats,
        init=dict(init or {}),
        l_max=min(L_MAX_SPECTRUM, n // 2),
    )


def _moved(lay: _Layout, y: np.ndarray, y_k: np.ndarray) -> float:
    """The largest change of a local unknown (ρ, z, φ, W) between two states."""
    return float(np.max(np.abs(y[: lay.off_lam] - y_k[: lay.off_lam])))


def _linearise(
    sysm: _ImplicitSystem,
    lin: _Linearisation | None,
    y: np.ndarray,
    y_k: np.ndarray | None,
    reuse: float,
    geo: Geometry | None = None,
):
    """(the linearisation at y, the state whose stiffness it carries): with the stiffness
    of ``lin`` (built at ``y_k``) while no local unknown of y is more than ``reuse`` away
    from y_k, else with a new one."""
    if lin is not None and y_k is not None and _moved(sysm.lay, y, y_k) <= reuse:
        return sysm.relinearise(lin, y, geo), y_k
    return sysm.linearisation(y, geo), y


def _error_norm(
    lay: _Layout,
    y1: np.ndarray,
    y2: np.ndarray,
    y0: np.ndarray,
    rtol,
    atol,
    geo: Geometry | None = None,
):
    """max over φ and the shape of |y2 − y1| / (rtol · amplitude + atol), gauge-invariant:
    the shape by the normal component of the node difference, φ after removing the change
    that a tangential shift of the nodes alone makes (∂_sφ t·δr), both in the frame of the
    step's start (node motion along the curve is the gauge's, not the dynamics'); ``geo``
    is the geometry of y0 if at hand."""
    r1, z1, p1, *_ = lay.unpack(y1)
    r2, z2, p2, *_ = lay.unpack(y2)
    r0, z0, p0, *_ = lay.unpack(y0)
    if geo is None:
        geo = Geometry(r0, z0)
    (n_r, n_z), (t_r, t_z) = geo.normal, geo.tangent
    d_r, d_z = r2 - r1, z2 - z1
    amp_phi = float(np.max(np.abs(p0)))
    amp_r = _shape_amplitude(r0, z0)
    slide = geo.ds(p0, +1) * (t_r * d_r + t_z * d_z)
    e_phi = float(np.max(np.abs(p2 - p1 - slide))) / (rtol * amp_phi + atol)
    e_r = float(np.max(np.abs(n_r * d_r + n_z * d_z))) / (rtol * amp_r + atol)
    return max(e_phi, e_r)


def linear_mode_rate(
    params: ImpurityParams,
    l: int,
    n: int = 32,
    *,
    amplitude: float = 1e-4,
    steps: int = 150,
    dt_beta: float = 0.005,
    fit_from: float = 1.0 / 3.0,
    frozen: bool = True,
) -> dict[str, float]:
    r"""Growth rate of the β+ mode l of Eq. 26, measured in the simulation.

    The run starts on the eigenvector (δ+, ζ+) of Eq. 26 (r = 1 + δ+P_l, φ = ζ+P_l, the
    larger component = ``amplitude``) and takes ``steps`` fixed steps
    Δt = dt_beta/max(|β+|, 1).
    An unperturbed run (the discrete sphere, φ = 0) is subtracted mode by mode, since the
    discrete sphere is steady only to O(Δs⁴); the difference (δ_l, ζ_l) is projected on the
    left eigenvector of β+ and log|a+(t)| fitted over the steps after ``fit_from``·steps.
    With ``frozen`` both runs solve every step with the LU of their first step
    (:func:`simulate`): a perturbation of 1e-4 changes the Jacobian by that order; with
    the Fig. 4 parameters (N = 32, l = 2-6) the measured rates stay within 3e-6 of
    max(|β+|, 1) of those with a new Jacobian every step, at a quarter of the cost.

    Returns
    -------
    dict with ``beta_plus`` (Eq. 26), ``measured`` (the fitted slope), ``measured_corrected``
    (the step's own bias removed: a linear mode is multiplied by 1/(1 − βΔt) per linearly
    implicit Euler step, so β = (1 − e^{−sΔt})/Δt for the fitted slope s), the relative
    errors of both (relative to max(|β+|, 1)), ``dt``, ``n``, ``l``.
    """
    from vesicle.impurities.linear_theory import matrix
    from vesicle.model.shapes import legendre

    l = check_int("l", l, 2, 200)
    n = check_n(n)
    m = matrix(l, params.b, params.a2, params.lam, params.d, params.c0, params.p)
    w, v = np.linalg.eig(m)
    vp = v[:, np.argmax(w.real)].real
    vp = vp / np.max(np.abs(vp))
    wl, u = np.linalg.eig(m.T)
    up = u[:, np.argmax(wl.real)].real
    beta = float(np.max(w.real))
    scale = max(abs(beta), 1.0)  # a neutral mode (β+ = 0) is timed in units of 1
    dt = dt_beta / scale
    times = dt * np.arange(steps + 1)
    ref = unit_sphere(n)
    start = legendre(n, {l: amplitude * vp[0]}) if abs(vp[0]) > 1e-12 else ref
    runs = (
        simulate(
            params,
            start,
            legendre_field(start, {l: amplitude * vp[1]}),
            times,
            dt=dt,
            frozen=frozen,
        ),
        simulate(params, ref, np.zeros(n + 1), times, dt=dt, frozen=frozen),
    )
    k = int(fit_from * steps)
    amps = []
    for run in runs:  # the frames of the fit
        d = [shape_spectrum(r, z, l)[l] for r, z in zip(run.rho[k:], run.z[k:])]
        q = [field_spectrum(*f, l)[l] for f in zip(run.rho[k:], run.z[k:], run.phi[k:])]
        amps.append(up[0] * np.asarray(d) + up[1] * np.asarray(q))
    a = amps[0] - amps[1]
    slope = float(np.polyfit(times[k:], np.log(np.abs(a)), 1)[0])
    corrected = (1.0 - math.exp(-slope * dt)) / dt
    return {
        "l": l,
        "n": n,
        "dt": dt,
        "beta_plus": beta,
        "measured": slope,
        "measured_corrected": corrected,
        "rel_error": (slope - beta) / scale,
        "rel_error_corrected": (corrected - beta) / scale,
    }


def unit_sphere(n: int) -> Contour:
    """The sphere of :func:`vesicle.model.shapes.sphere`, scaled to discrete area 4π exactly."""
    c = sphere(n)
    k = math.sqrt(AREA_SPHERE / c.geometry().area)
    return Contour(c.rho * k, c.z * k)


def run_from_noise(
    params: ImpurityParams,
    n: int = 120,
    t_end: float = 0.05,
    seed: int = 0,
    l_noise: int = 32,
    amplitude: float = 1e-3,
    n_frames: int = 201,
    *,
    method: str = "implicit",
    spacing: str = "log",
    **kwargs: Any,
) -> ImpurityRun:
    """The runs of Figs. 5-9: the unit sphere at N = ``n`` with φ = Σ_{l=1}^{l_noise} ζ_l P_l,
    ζ_l uniform in [−amplitude, amplitude] from ``np.random.default_rng(seed)``, evolved
    at fixed area and pressure to ``t_end`` with ``n_frames`` frames (see
    :func:`frame_times`); further keywords go to :func:`simulate`."""
    n = check_n(n)
    seed = check_int("seed", seed, 0)
    l_noise = check_int("l_noise", l_noise, 1, 400)
    amplitude = check_range("amplitude", amplitude, 0.0, 0.5)
    contour = unit_sphere(n)
    noise = noise_amplitudes(seed, l_noise, amplitude)
    phi = legendre_field(contour, noise)
    return simulate(
        params,
        contour,
        phi,
        frame_times(t_end, n_frames, spacing),
        method=method,
        seed=seed,
        init={"kind": "noise", "l_noise": l_noise, "amplitude": amplitude, "noise": noise},
        **kwargs,
    )
