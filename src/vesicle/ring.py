r"""The ring filament of Sec. 4: a ring of radius :math:`r` holding the equator.

Model
-----
The equator node :math:`N/2` (mid-arclength: the gauge keeps the chords equal) is held at
:math:`\rho = r` by a Lagrange multiplier, the total radial force :math:`F` of the ring,
which enters the normal velocity as :math:`F\,n_\rho/(2\pi r\,\Delta s)` at that node
(:func:`vesicle.dynamics.ring_load`, the grid form of the force balance
:math:`\eta v_n + F\,\delta(z)/(2\pi r) = 0` of Sec. 4).  Area and volume are fixed
(:math:`v`), so σ and p are multipliers as well.  In the paper's units the force is
:math:`f = F R_0/(4\pi\kappa)`, i.e. ``F/(4π)`` of the code's κ = R0 = 1.

Three measures of the force
---------------------------
``force``
    The multiplier, :math:`f = F/(4\pi)`.
``force_energy``
    The derivative of the energy along the branch.  The multiplier of the constraint
    :math:`\rho_{N/2} = r` is :math:`F = dE_{\rm phys}/dr_{\rm phys}` (A and V being held,
    the σ and p terms do not change); with :math:`E` in :math:`8\pi\kappa` and :math:`r`
    in :math:`R_0`, :math:`F = (8\pi\kappa/R_0)\,dE/dr`, so

    .. math::  f = \frac{F R_0}{4\pi\kappa} = 2\,\frac{dE}{dr}.

``force_ring2``
    Eq. (ring2) as printed, :math:`F = 2\pi r\kappa\,(H_0 - H(z_1))/z_1`, converted to
    :math:`f`.  :math:`H(z_1)` is the mean curvature ``k`` nodes from the ring
    (:data:`RING2_OFFSET`, default 3, so :math:`z_1 = |z_{N/2\pm k} - z_{N/2}| \approx
    3\Delta s`, returned as ``z1``), averaged over the two sides.  :math:`H_0`, the
    curvature at the ring, is extrapolated to the ring from the nodes 3..8 of each side
    (quartic in s), because the node value itself is polluted by the discrete point load
    (the fourth-order stencil turns the δ into a kink plus a parasitic mode decaying as
    :math:`(7-4\sqrt3)^{|i|} \approx 0.07^{|i|}`), an error that does not vanish with N.
    The difference quotient carries an O(z1) bias from the curvature of H(z), so the
    estimate converges only at first order in 1/N.

    Integrating the force balance across the ring gives
    :math:`2\pi r\kappa\,[\partial_s H]^{0^+}_{0^-} = -F`: *both* sides of the ring carry
    the kink of Eq. (ring1), so for a mirror-symmetric shape the slope on one side is
    :math:`-F/(4\pi r\kappa)`, half of what Eq. (ring1) states.  Eq. (ring2) as printed
    therefore estimates :math:`F/2`, i.e. :math:`f_{\rm ring2} \approx f/2 = dE/dr` — the
    quantity the paper compares with :math:`dE/dr` in Fig. 3b.
``force_kink``
    The total force from the same curvature data done accurately:
    :math:`F = -2\pi r\kappa\,(\partial_s H(0^+) - \partial_s H(0^-))`, the one-sided
    slopes taken from the quartic fits above.  It agrees with the multiplier to
    ~0.1 % at N ≥ 120 (before the force extremum), which checks the factor 2.

Branches and their labels
-------------------------
A shape is labelled ``prolate`` if the principal curvature at its poles exceeds that of
the unit sphere of the same area, :math:`C_{\rm pole} = (H_0 + H_N)/4 > 1` (sharper poles),
and ``oblate`` otherwise (flattened or dimpled poles).  A branch is followed from the
force-free shape of its init (a relaxed spheroid) in both directions of :math:`r`, each
solution (with a secant predictor from the previous two) starting the next, in substeps
of at most :data:`STEP_MAX`.  A substep is accepted only if the Newton solve converged and
no node moved farther than :data:`JUMP_TOL` from the predicted position; a failed
substep is halved, down to :data:`STEP_MIN`.  Below that the branch has ended (a fold, or
the solver cannot resolve it): the point gets status ``branch_lost`` if a solve at that
radius converged elsewhere (the state stored is that one, labelled by its own shape) or
the solver's status (``not_converged``/``diverged``) otherwise, and the points beyond it
in that direction are not attempted (``branch_lost``, no state).  The other branch is
never stored in place of the followed one without that status.

Linear stability
----------------
:func:`linear_stability` linearises the constrained dynamics at a converged point.  The
unknowns are those of the steady problem, :math:`y = (\rho_1..\rho_{N-1}, z_0..z_N,
\lambda)`, and the equations are :math:`n\cdot\dot{\vec r}_i = v_{n,i}` at every node,
the gauge (equal chords) and the constraints, all algebraic but the first.  Linearising,
:math:`B\,\dot y = -J\,y` with :math:`J` the Jacobian of the steady residual
:math:`(-v_n, {\rm gauge}, {\rm constraints})` (central coloured differences) and
:math:`B` the rows :math:`(n_\rho, n_z)` of the normal displacement; the finite
eigenvalues μ of the pencil :math:`-J x = \mu B x` are the growth rates (the infinite ones
are the algebraic rows).  On the sphere at fixed area and pressure this gives Eq. 25,
:math:`\mu_l = -(l+2)(l-1)(l(l+1) - p/2)`, to the discretisation error.  At a
mirror-symmetric state the pencil commutes with the mirror z → −z and is solved in its
symmetric and antisymmetric halves, which gives each mode its parity.  ``stable`` uses
every mode, ``stable_symmetric`` only the mirror-symmetric ones (what a mirror-symmetric
simulation, like the paper's, can see).  A fold of the branch (in r) is where a symmetric
eigenvalue reaches zero.

The ring sits at mid-arclength.  A ring that could slide along the membrane has one more
degree of freedom; at a symmetric state the tie's multiplier vanishes (the tangent is
vertical at the ring), so a mode unstable here is unstable for a sliding ring as well.
Asymmetric *equilibria* of the tied ring, on the other hand, have the ring off the
equator of the shape and are not those of a sliding ring; they are not followed here.

A ring that can only push (or only pull)
----------------------------------------
The multiplier takes either sign.  A ring that can only push outward (an expanding
filament, like the rod of Sec. 3) cannot hold a state with f < 0: on such a ring a branch
ends where f returns to zero past its force-free shape, a force-free state of maximal
energy along the branch (``branch_limit(..., criterion="force_zero")``).  On the
prolate at v = 0.7 this is r = 1.137, the paper's jump at r ≈ 1.14.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import xarray as xr

from .dynamics import (
    Problem,
)
from .errors import ParameterError, check_choice, check_range
from .gauge import RING as RING_GAUGE
from .gauge import Gauge
from .geometry import Contour, Geometry
from .io import provenance, status_attrs, status_code, var
from .limits import check_ring_radius, ring_limits
from .shapes import check_n, spheroid
from .solvers import DEFAULT_TOL, METHODS, FastSystem, Result, explicit, fast
from .units import FORCE_UNIT

__all__ = [
    "BRANCHES",
    "JUMP_TOL",
    "RING2_OFFSET",
    "STEP_MAX",
    "STEP_MIN",
    "Stability",
    "analyse",
    "branch_code",
    "branch_limit",
    "crossing_radius",
    "energy_force",
    "free_shape",
    "linear_stability",
    "oblate_lower_end",
    "pole_curvature",
    "prolate_upper_end",
    "relax_ring",
    "ring2_force",
    "ring_branch",
    "shape_class",
]

#: shape branches and their integer codes in datasets
BRANCHES = ("prolate", "oblate")

#: nodes between the ring and the point z1 of Eq. (ring2)
RING2_OFFSET = 3

#: largest substep in r of the continuation (R0)
STEP_MAX = 0.02

#: smallest substep in r before a branch is declared ended (R0)
STEP_MIN = 2.5e-4

#: largest distance (R0) a node may land from its predicted position in one substep
JUMP_TOL = 0.05

#: Newton start of every continuation solve: a large pseudo-time step, so that the solve
#: does not follow the dynamics away from the branch
_DT0 = 1e3

#: Newton iterations per solve
_MAX_STEPS = 60


# ----------------------------------------------------------------------------------------
# shape labels and force estimates
# ----------------------------------------------------------------------------------------
def pole_curvature(geo: Geometry) -> float:
    """Mean principal curvature at the two poles, (H_0 + H_N)/4 (1 for the unit sphere)."""
    return 0.25 * float(geo.h[0] + geo.h[-1])


def shape_class(geo: Geometry) -> str:
    """``"prolate"`` if the poles are more curved than the unit sphere's (C_pole > 1),
    ``"oblate"`` otherwise (flattened or dimpled poles)."""
    return "prolate" if pole_curvature(geo) > 1.0 else "oblate"


def branch_code(name: str) -> int:
    """Integer code of a branch label (0 prolate, 1 oblate)."""
    return BRANCHES.index(check_choice("branch", name, BRANCHES))


def _branch_attrs() -> dict:
    return {
        "flag_values": np.array([-1, 0, 1], dtype=np.int8),
        "flag_meanings": "unknown prolate oblate",
        "units": "1",
        "long_name": "shape class: prolate if the pole curvature (H_0+H_N)/4 exceeds 1",
    }


def ring2_force(geo: Geometry, r: float, k: int = RING2_OFFSET) -> tuple[float, float, float]:
    r"""Ring forces from the curvature next to the ring (module docstring).

    Parameters
    ----------
    geo : geometry of a ring state (the ring at node N/2), N ≥ 24.
    r : ring radius.
    k : nodes between the ring and the point :math:`z_1` of Eq. (ring2), 1..3.

    Returns
    -------
    f_ring2 : Eq. (ring2) as printed, :math:`2\pi r (H_0 - H(z_1))/z_1` in units of
        4πκ/R0, averaged over the two sides; it estimates f/2 = dE/dr.
    f_kink : :math:`-2\pi r\,[\partial_s H]^{0^+}_{0^-}` in units of 4πκ/R0, the
        estimate of the total ring force f.
    z1 : the mean of :math:`|z_{N/2\pm k} - z_{N/2}|` used.
    """
    n = geo.n
    m = n // 2
    if n < 24:
        raise ParameterError("N", n, "the curvature estimates of the ring force need N >= 24")
    k = int(k)
    if not 1 <= k <= 3:
        raise ParameterError("k", k, "must be 1, 2 or 3 (nodes from the ring)")
    h, z = geo.h, geo.z
    s = geo.arclength - geo.arclength[m]
    ring2 = []
    slopes = []
    z1s = []
    for sgn in (+1, -1):
        idx = m + sgn * np.arange(3, 9)
        c = np.polyfit(np.abs(s[idx]), h[idx], 4)
        h0, slope = float(c[-1]), float(c[-2])  # H and dH/d|s| at the ring, this side
        z1 = float(abs(z[m + sgn * k] - z[m]))
        ring2.append(2.0 * math.pi * r * (h0 - h[m + sgn * k]) / z1 / FORCE_UNIT)
        slopes.append(slope)
        z1s.append(z1)
    # [H_s] across the ring = slope above + slope below (|s| grows downward there)
    f_kink = -2.0 * math.pi * r * (slopes[0] + slopes[1]) / FORCE_UNIT
    return 0.5 * (ring2[0] + ring2[1]), f_kink, 0.5 * (z1s[0] + z1s[1])


# ----------------------------------------------------------------------------------------
# linear stability of the constrained dynamics
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Stability:
    """Growth rates of the linearised constrained dynamics at an equilibrium.

    Attributes
    ----------
    rates : finite eigenvalues μ (1/time, real parts), in decreasing order.
    parity : +1 mirror-symmetric, −1 antisymmetric, 0 unknown (asymmetric base shape).
    margin : |μ| below this is undecided.
    """

    rates: np.ndarray
    parity: np.ndarray
    margin: float

    def _largest(self, sel) -> float:
        r = self.rates[sel]
        return float(r[0]) if r.size else math.nan

    @property
    def growth_rate(self) -> float:
        """Largest growth rate of all modes."""
        return self._largest(np.ones(self.rates.shape, bool))

    @property
    def growth_rate_symmetric(self) -> float:
        """Largest growth rate of the mirror-symmetric modes."""
        return self._largest(self.parity > 0)

    @property
    def growth_rate_antisymmetric(self) -> float:
        """Largest growth rate of the mirror-antisymmetric modes."""
        return self._largest(self.parity < 0)

    def _flag(self, mu: float) -> int:
        if not math.isfinite(mu):
            return -1
        if mu < -self.margin:
            return 1
        if mu > self.margin:
            return 0
        return -1

    @property
    def stable(self) -> int:
        """1 stable, 0 unstable, −1 undecided (every mode)."""
        return self._flag(self.growth_rate)

    @property
    def stable_symmetric(self) -> int:
        """1 stable, 0 unstable, −1 undecided (mirror-symmetric modes only)."""
        return self._flag(self.growth_rate_symmetric)


def _stability_attrs(long_name: str) -> dict:
    """Attributes of a stability flag variable (1 stable, 0 unstable, -1 unknown)."""
    return {
        "units": "1",
        "long_name": long_name,
        "flag_values": np.array([-1, 0, 1], np.int8),
        "flag_meanings": "unknown unstable stable",
    }


def _pencil(problem: Problem, contour: Contour, lam: dict, eps: float):
    """(J, B) of the linearised constrained dynamics B ẏ = −J y (module docstring), with
    the unknowns and rows of :class:`vesicle.solvers.FastSystem` (the gauge's included)."""
    sysm = FastSystem(problem, contour.n)
    lay = sysm.lay
    y = lay.pack(contour.rho, contour.z, lam)
    r, geo, _ = sysm.residual(y, y, 0.0)
    jac = sysm.jacobian(y, y, 0.0, r[: lay.n_local], geo, eps=eps).toarray()
    n = contour.n
    b = np.zeros_like(jac)
    n_r, n_z = geo.normal
    i = np.arange(1, n)
    b[i, i - 1] = n_r[1:-1]
    b[np.arange(n + 1), lay.n_rho + np.arange(n + 1)] = n_z
    return jac, b, geo


def _mirror_maps(problem: Problem, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The mirror z → −z as signed permutations of the unknowns and of the equations.

    Unknowns: ρ_i ↔ ρ_{N−i} (+), z_i ↔ z_{N−i} (−), the gauge's W_j ↔ W_{N−1−j} (+), the
    multipliers (+) but the rigid drift (−).  Equations: the normal rows i ↔ N−i (+), the
    gauge rows i ↔ N−i (−; a difference of chord terms changes sign), the smoothing rows
    j ↔ N−1−j (+), the constraints (+) but the drift's (−).
    Returns (target, sign) of each unknown and of each equation.
    """
    names = problem.multipliers()
    m = len(names)
    n_w = problem.gauge.extra(n)
    lam_sign = np.array([-1.0 if k == "drift" else 1.0 for k in names])
    i = np.arange(1, n)
    k = np.arange(n + 1)
    j = np.arange(n_w)
    off_w = 2 * n
    off_lam = off_w + n_w
    y_to = np.concatenate(
        (n - i - 1, n - 1 + (n - k), off_w + (n_w - 1 - j), off_lam + np.arange(m))
    )
    y_sign = np.concatenate((np.ones(n - 1), -np.ones(n + 1), np.ones(n_w), lam_sign))
    e_to = np.concatenate(
        (n - k, n + 1 + (n - i - 1), off_w + (n_w - 1 - j), off_lam + np.arange(m))
    )
    e_sign = np.concatenate((np.ones(n + 1), -np.ones(n - 1), np.ones(n_w), lam_sign))
    return y_to, y_sign, e_to, e_sign


def _sector_basis(to: np.ndarray, sign: np.ndarray, parity: int) -> np.ndarray:
    """Orthonormal basis (columns) of the vectors x with x[to] * sign = parity * x."""
    size = to.size
    cols = []
    for a in range(size):
        b = int(to[a])
        if b < a:
            continue
        col = np.zeros(size)
        if b == a:
            if sign[a] == parity:
                col[a] = 1.0
                cols.append(col)
            continue
        col[a] = 1.0 / math.sqrt(2.0)
        col[b] = parity * sign[a] / math.sqrt(2.0)
        cols.append(col)
    return np.array(cols).T


def _finite_eigenvalues(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    alpha, beta = sla.eig(a, b, right=False, homogeneous_eigvals=True)
    finite = np.abs(beta) > 1e-9 * np.abs(alpha)
    return (alpha[finite] / beta[finite]).real


def _jacobian_step(n: int) -> float:
    """Step of the central differences.  v_n is a fourth difference, so the relative
    truncation error of a quotient grows like (ε/Δs²)² and its round-off like
    ε_mach/(ε Δs⁴); 1e-8 (240/N)² keeps both small (tested against other steps for
    40 ≤ N ≤ 240)."""
    return min(max(1e-8 * (240.0 / n) ** 2, 1e-9), 1e-6)


def linear_stability(result: Result, eps: float | None = None) -> Stability:
    """Eigenvalues of the linearised constrained dynamics at ``result`` (module docstring).

    At a mirror-symmetric state the pencil commutes with the mirror, so it is split into
    its symmetric and antisymmetric halves (the parity of each eigenvalue is that of its
    half, and the cost is a quarter); otherwise the whole pencil is solved and the parity
    left unknown (0).

    Parameters
    ----------
    result : a converged state (any problem: free, rod or ring).
    eps : step of the central differences of the Jacobian (default
        :func:`_jacobian_step`).
    """
    problem = result.problem
    if eps is None:
        eps = _jacobian_step(result.contour.n)
    jac, b, geo = _pencil(problem, result.contour, result.multipliers, eps)
    n = geo.n
    y_to, y_sign, e_to, e_sign = _mirror_maps(problem, n)
    # equivariance: J P_y = P_e J (and B), checked on the computed matrices
    p_y = np.zeros_like(jac)
    p_y[y_to, np.arange(y_to.size)] = y_sign
    p_e = np.zeros_like(jac)
    p_e[e_to, np.arange(e_to.size)] = e_sign
    scale = float(np.max(np.abs(jac)))
    symmetric = (
        np.max(np.abs(jac @ p_y - p_e @ jac)) <= 1e-6 * scale
        and np.max(np.abs(b @ p_y - p_e @ b)) <= 1e-9
    )
    rates, parity = [], []
    if symmetric:
        for par in (1, -1):
            qy = _sector_basis(y_to, y_sign, par)
            qe = _sector_basis(e_to, e_sign, par)
            if qy.shape[1] != qe.shape[1]:
                symmetric = False
                break
            mu = _finite_eigenvalues(qe.T @ (-jac) @ qy, qe.T @ b @ qy)
            rates.append(mu)
            parity.append(np.full(mu.size, par))
    if not symmetric:
        rates = [_finite_eigenvalues(-jac, b)]
        parity = [np.zeros(rates[0].size, dtype=int)]
    mu = np.concatenate(rates)
    par = np.concatenate(parity).astype(int)
    order = np.argsort(-mu)
    mu, par = mu[order], par[order]
    margin = 1e-8 * float(np.max(np.abs(mu))) if mu.size else 0.0
    return Stability(rates=mu, parity=par, margin=max(margin, 1e-6))


# ----------------------------------------------------------------------------------------
# continuation
# ----------------------------------------------------------------------------------------
def _check_init(init: str) -> str:
    return check_choice("init", init, BRANCHES)


def free_shape(
    v: float,
    init: str = "prolate",
    n: int = 120,
    *,
    init_v: float | None = None,
    tol: float = DEFAULT_TOL,
    max_wall: float = 600.0,
    gauge: Gauge = RING_GAUGE,
) -> Result:
    """The force-free shape of a branch: a spheroid of ``init`` (reduced volume ``init_v``,
    default ``v``) relaxed at fixed area and volume ``v`` by the fast solver."""
    init = _check_init(init)
    n = check_n(n)
    start = spheroid(n, v if init_v is None else init_v, init)
    problem = Problem(mode="area_volume", v=v, gauge=gauge)
    return fast(problem, start, tol=tol, max_wall=max_wall)


@dataclass
class _Node:
    """An accepted state of the continuation."""

    r: float
    result: Result


def _predict(path: list[_Node], r: float) -> tuple[np.ndarray, np.ndarray, dict]:
    """Secant predictor from the last two states (the last one alone at the start)."""
    last = path[-1]
    rho = last.result.contour.rho.copy()
    z = last.result.contour.z.copy()
    lam = dict(last.result.multipliers)
    lam.setdefault("ring_force", 0.0)
    if len(path) >= 2 and path[-1].r != path[-2].r:
        prev = path[-2]
        a = (r - last.r) / (last.r - prev.r)
        rho = rho + a * (rho - prev.result.contour.rho)
        z = z + a * (z - prev.result.contour.z)
        lam = {k: val + a * (val - prev.result.multipliers.get(k, 0.0)) for k, val in lam.items()}
    rho[0] = rho[-1] = 0.0
    return rho, z, lam


def _solve(v: float, r: float, rho, z, lam, tol: float, max_wall: float, gauge: Gauge) -> Result:
    """One Newton-like solve at ring radius r from the predicted state; an arithmetic
    failure inside the solver is returned as a ``diverged`` result, never raised."""
    problem = Problem(mode="area_volume", v=v, ring=float(r), gauge=gauge)
    t0 = time.perf_counter()
    try:
        return fast(
            problem,
            Contour(rho, z),
            tol=tol,
            multipliers=lam,
            dt0=_DT0,
            max_steps=_MAX_STEPS,
            max_wall=max(max_wall, 0.1),
        )
    except (ArithmeticError, ValueError, np.linalg.LinAlgError) as exc:
        return Result(
            contour=Contour(rho, z),
            problem=problem,
            multipliers=dict(lam),
            method="fast",
            status="diverged",
            residual=math.inf,
            steps=0,
            sim_time=0.0,
            wall_time=time.perf_counter() - t0,
            tol=tol,
            message=f"{type(exc).__name__}: {exc}",
        )


def _deviation(res: Result, rho: np.ndarray, z: np.ndarray) -> float:
    c = res.contour
    return float(np.max(np.hypot(c.rho - rho, c.z - z)))


@dataclass
class _Outcome:
    """How an attempt to reach a target radius ended."""

    status: str
    result: Result | None
    message: str
    substeps: int


def _advance(
    path: list[_Node], r_target: float, v: float, tol: float, deadline: float, gauge: Gauge
):
    """Follow the branch from ``path[-1]`` to ``r_target`` by adaptive substeps.

    Appends the accepted states to ``path``; returns an :class:`_Outcome` whose result is
    the state at ``r_target`` (converged) or the last state tried there (failure).
    """
    h = STEP_MAX
    substeps = 0
    last_failure = None
    while True:
        r0 = path[-1].r
        gap = r_target - r0
        if abs(gap) <= 1e-12:
            return _Outcome("converged", path[-1].result, "", substeps)
        step = math.copysign(min(h, abs(gap)), gap)
        # do not leave a sliver to the target
        if abs(gap - step) < 0.25 * h:
            step = gap
        r = r_target if step == gap else r0 + step
        remaining = deadline - time.perf_counter()
        if remaining <= 0.0:
            return _Outcome(
                "not_converged",
                last_failure,
                f"wall-time budget reached at r={r0:.6g} on the way",
                substeps,
            )
        rho, z, lam = _predict(path, r)
        res = _solve(v, r, rho, z, lam, tol, remaining, gauge)
        substeps += 1
        ok = res.status == "converged"
        dev = _deviation(res, rho, z) if ok else math.inf
        if ok and dev <= JUMP_TOL:
            path.append(_Node(r, res))
            if r == r_target:
                return _Outcome("converged", res, "", substeps)
            h = min(1.5 * h, STEP_MAX)
            continue
        last_failure = res
        h *= 0.5
        if h < STEP_MIN:
            # the branch ends near r0: one attempt straight at the target, for the record
            remaining = deadline - time.perf_counter()
            rho, z, lam = _predict(path[-1:], r_target)
            final = _solve(v, r_target, rho, z, lam, tol, max(remaining, 1.0), gauge)
            if final.status == "converged":
                status = "branch_lost"
                why = (
                    f"branch ends near r={r0:.6g}: past it the solve converged only to "
                    f"another shape ({shape_class(final.geometry)}, node jump "
                    f"{_deviation(final, rho, z):.3g} R0)"
                )
            else:
                status = final.status if final.status != "failed" else "not_converged"
                why = f"branch ends near r={r0:.6g}: no converged continuation ({final.message})"
            final.status = status
            final.message = why
            return _Outcome(status, final, why, substeps)


def _path_history(path: list[_Node]) -> dict[str, np.ndarray]:
    return {
        "ring_path_r": np.array([p.r for p in path]),
        "ring_path_energy": np.array([p.result.energy for p in path]),
        "ring_path_force": np.array(
            [p.result.multipliers.get("ring_force", 0.0) / (4 * math.pi) for p in path]
        ),
    }


def relax_ring(
    problem: Problem,
    init: str = "prolate",
    n: int = 120,
    method: str = "fast",
    init_v: float | None = None,
    tol: float = 1e-8,
    max_wall: float = 600.0,
) -> Result:
    """One ring state: the branch of ``init`` followed from its force-free shape to
    ``problem.ring`` (module docstring).

    Parameters
    ----------
    problem : ``area_volume`` problem with ``ring`` set; r must lie within the geometric
        limits :func:`vesicle.limits.ring_limits` (two spherical caps, Sec. 4).
    init : ``"prolate"`` or ``"oblate"``: the branch.
    n : grid intervals.
    method : ``"fast"``; or ``"explicit"``: the path is followed with the fast solver and
        the final point relaxed by the paper's explicit scheme (which cannot follow a
        branch in reasonable time), whose result is returned.
    init_v : reduced volume of the start spheroid (default ``problem.v``).
    tol : steady-state tolerance on max |v_n|.
    max_wall : wall-time budget in seconds.

    Returns
    -------
    Result
        status ``converged``, ``branch_lost`` (the branch ended before r; the state stored
        is where a solve at r went, labelled by :func:`analyse`), ``not_converged`` or
        ``diverged``.  ``history`` holds the path (``ring_path_r``, ``ring_path_energy``,
        ``ring_path_force``).

    Raises
    ------
    ParameterError
        For a missing ring, a mode other than ``area_volume``, an unknown init or method,
        or r outside the geometric limits (the message gives them).
    """
    t0 = time.perf_counter()
    if problem.ring is None:
        raise ParameterError("ring", None, "relax_ring needs a ring radius r")
    if problem.mode != "area_volume":
        raise ParameterError("mode", problem.mode, "the ring is solved at fixed area and volume")
    init = _check_init(init)
    check_choice("method", method, METHODS)
    check_range("tol", tol, 0.0, 1.0, lo_open=True)
    n = check_n(n)
    v = float(problem.v)
    r = check_ring_radius(v, problem.ring)
    deadline = t0 + max_wall
    free = free_shape(v, init, n, init_v=init_v, tol=tol, max_wall=max_wall, gauge=problem.gauge)
    if free.status != "converged" or shape_class(free.geometry) != init:
        free.problem = problem
        free.status = "branch_lost" if free.status == "converged" else free.status
        free.message = (
            f"no force-free {init} at v={v:g} (the start relaxed to a "
            f"{shape_class(free.geometry)}, status {free.status})"
        )
        return free
    path = [_Node(free.geometry.equator_radius, free)]
    out = _advance(path, r, v, tol, deadline, problem.gauge)
    res = out.result if out.result is not None else path[-1].result
    if method == "explicit" and out.status == "converged":
        res = explicit(
            problem,
            res.contour,
            tol=tol,
            max_wall=max(deadline - time.perf_counter(), 1.0),
        )
    res.history = {**res.history, **_path_history(path)}
    res.wall_time = time.perf_counter() - t0
    if out.status != "converged":
        res.status = out.status
        res.message = out.message
    return res


def analyse(result: Result, k: int = RING2_OFFSET, stability: bool = True) -> dict:
    """Ring quantities of a state: the three force measures but dE/dr, the branch label
    and, for a converged state, the linear stability.

    Returns
    -------
    dict with ``force`` (multiplier f), ``force_ring2`` (Eq. (ring2) as printed, ≈ f/2),
    ``force_kink`` (jump of ∂_sH across the ring, ≈ f), ``z1``, ``branch``, ``equator_radius``,
    ``pole_curvature``, ``c2_equator`` and, if ``stability``, ``stable``,
    ``stable_symmetric``, ``growth_rate``, ``growth_rate_symmetric`` (NaN/−1 for a state
    that did not converge).
    """
    geo = result.geometry
    n = geo.n
    r = result.problem.ring if result.problem.ring is not None else geo.rho[n // 2]
    if n >= 24:
        f2, f_kink, z1 = ring2_force(geo, float(r), k)
    else:  # too few nodes beside the ring for the curvature estimates
        f2 = f_kink = z1 = math.nan
    out = {
        "ring": float(r),
        "force": result.multipliers.get("ring_force", 0.0) / (4.0 * math.pi),
        "force_ring2": float(f2),
        "force_kink": float(f_kink),
        "z1": float(z1),
        "ring2_offset": int(k),
        "branch": shape_class(geo),
        "equator_radius": geo.equator_radius,
        "pole_curvature": pole_curvature(geo),
        "c2_equator": float(geo.c2[n // 2]),
    }
    if stability:
        if result.status == "converged":
            st = linear_stability(result)
            out.update(
                stable=st.stable,
                stable_symmetric=st.stable_symmetric,
                growth_rate=st.growth_rate,
                growth_rate_symmetric=st.growth_rate_symmetric,
            )
        else:
            out.update(stable=-1, stable_symmetric=-1, growth_rate=math.nan)
            out["growth_rate_symmetric"] = math.nan
    return out


# ----------------------------------------------------------------------------------------
# a branch over a grid of radii
# ----------------------------------------------------------------------------------------
def energy_force(r: np.ndarray, energy: np.ndarray, segment: np.ndarray) -> np.ndarray:
    r"""f = 2 dE/dr along a branch (module docstring), by three-point (second-order)
    differences on the non-uniform grid, centred inside and one-sided at the ends; only
    points of the same ``segment`` (a run of consecutive converged points) are combined;
    NaN for a lone point, first order for a pair.
    """
    r = np.asarray(r, float)
    e = np.asarray(energy, float)
    out = np.full(r.shape, np.nan)
    for seg in np.unique(segment[segment >= 0]):
        idx = np.flatnonzero(segment == seg)
        idx = idx[np.argsort(r[idx])]
        if idx.size < 2:
            continue
        x, y = r[idx], e[idx]
        d = np.empty(idx.size)
        if idx.size == 2:
            d[:] = (y[1] - y[0]) / (x[1] - x[0])
            out[idx] = 2.0 * d
            continue
        # second-order one-sided differences at the two ends
        a, b = x[1] - x[0], x[2] - x[1]
        d[0] = (
            -(2 * a + b) / (a * (a + b)) * y[0]
            + (a + b) / (a * b) * y[1]
            - a / (b * (a + b)) * y[2]
        )
        a, b = x[-1] - x[-2], x[-2] - x[-3]
        d[-1] = (
            (2 * a + b) / (a * (a + b)) * y[-1]
            - (a + b) / (a * b) * y[-2]
            + a / (b * (a + b)) * y[-3]
        )
        h1 = x[1:-1] - x[:-2]
        h2 = x[2:] - x[1:-1]
        d[1:-1] = (
            -h2 / (h1 * (h1 + h2)) * y[:-2]
            + (h2 - h1) / (h1 * h2) * y[1:-1]
            + h1 / (h2 * (h1 + h2)) * y[2:]
        )
        out[idx] = 2.0 * d
    return out


def ring_branch(
    v: float,
    rs: Sequence[float] | np.ndarray,
    init: str = "prolate",
    n: int = 120,
    tol: float = 1e-8,
    max_wall_per_point: float = 60.0,
    gauge: Gauge = RING_GAUGE,
) -> xr.Dataset:
    """The branch of ``init`` at reduced volume ``v`` over the ring radii ``rs``, its nodes
    placed by ``gauge`` (equal chords by default: the ring is tied to node N/2, which they
    keep at mid-arclength for every shape, the mirror-asymmetric perturbations of the
    stability analysis included).

    The branch is followed up and down in r from its force-free shape (module docstring);
    radii outside the geometric limits get status ``infeasible``, a point that fails keeps
    its status and its last state, and no point raises.

    Returns
    -------
    xarray.Dataset
        dims ``r`` and ``s`` (s = node index / N, the relative arclength held fixed by
        the gauge): ``energy``, ``force`` (multiplier), ``force_ring2`` (Eq. (ring2) as
        printed, ≈ f/2), ``force_kink`` (≈ f), ``z1``, ``force_energy`` (2 dE/dr along
        the branch), ``branch`` (0 prolate, 1 oblate), ``stable``, ``stable_symmetric``,
        ``growth_rate``, ``growth_rate_symmetric``, ``status``, ``pole_distance``,
        ``equator_radius``, ``pole_curvature``, ``c2_equator``, ``residual``, ``steps``,
        ``substeps``, ``wall_time``, ``sigma``, ``pressure``, ``rho(r, s)``, ``z(r, s)``;
        attrs: provenance, the force-free shape, the ends of the branch.
    """
    t_start = time.perf_counter()
    v = check_range("v", v, 0.0, 1.0, lo_open=True)
    init = _check_init(init)
    n = check_n(n)
    rs = np.unique(np.asarray(rs, dtype=float))
    if rs.size == 0 or not np.all(np.isfinite(rs)):
        raise ParameterError("rs", rs.tolist(), "must be a non-empty list of finite radii")
    r_min, r_max = ring_limits(v)
    npt = rs.size
    status = np.full(npt, "branch_lost", dtype=object)
    results: list[Result | None] = [None] * npt
    substeps = np.zeros(npt, dtype=int)
    walls = np.full(npt, np.nan)
    segment = np.full(npt, -1)
    feasible = (rs > 0.0) & (rs >= r_min) & (rs <= r_max)
    status[~feasible] = "infeasible"
    messages: dict[str, str] = {}

    free = free_shape(v, init, n, tol=tol, max_wall=max_wall_per_point, gauge=gauge)
    free_ok = free.status == "converged" and shape_class(free.geometry) == init
    r0 = free.geometry.equator_radius if free_ok else math.nan
    ends = {"upper": (math.nan, "not followed"), "lower": (math.nan, "not followed")}
    if free_ok:
        up = [i for i in np.flatnonzero(feasible) if rs[i] > r0]
        down = [i for i in np.flatnonzero(feasible)[::-1] if rs[i] <= r0]
        for side, order in (("upper", up), ("lower", down)):
            path = [_Node(r0, free)]
            lost = False
            reason = "grid end reached"
            for i in order:
                if lost:
                    continue
                t0 = time.perf_counter()
                out = _advance(path, float(rs[i]), v, tol, t0 + max_wall_per_point, gauge)
                walls[i] = time.perf_counter() - t0
                substeps[i] = out.substeps
                status[i] = out.status
                results[i] = out.result
                if out.status == "converged":
                    segment[i] = 0
                else:
                    lost = True
                    reason = out.message
                    messages[f"{rs[i]:.10g}"] = out.message
            ends[side] = (path[-1].r, reason)
    else:
        messages["free"] = (
            f"no force-free {init} at v={v:g}: the start relaxed to a "
            f"{shape_class(free.geometry)} (status {free.status})"
        )

    # per-point quantities
    nn = n + 1
    names = [
        "energy",
        "force",
        "force_ring2",
        "force_kink",
        "z1",
        "pole_distance",
        "equator_radius",
        "pole_curvature",
        "c2_equator",
        "residual",
        "sigma",
        "pressure",
        "growth_rate",
        "growth_rate_symmetric",
        "sim_time",
    ]
    num = {k: np.full(npt, np.nan) for k in names}
    ints = {k: np.full(npt, -1, dtype=np.int8) for k in ("branch", "stable", "stable_symmetric")}
    steps = np.full(npt, -1, dtype=np.int32)
    rho = np.full((npt, nn), np.nan)
    zz = np.full((npt, nn), np.nan)
    for i, res in enumerate(results):
        if res is None:
            continue
        rho[i] = res.contour.rho
        zz[i] = res.contour.z
        num["residual"][i] = res.residual
        num["sim_time"][i] = res.sim_time
        steps[i] = res.steps
        try:
            geo = res.geometry
            info = analyse(res, stability=status[i] == "converged")
            num["energy"][i] = res.energy
            num["pole_distance"][i] = geo.pole_distance
            num["sigma"][i] = res.sigma
            num["pressure"][i] = res.pressure
        except (ArithmeticError, ValueError, np.linalg.LinAlgError) as exc:
            # a garbage state of a failed solve: keep it, without derived quantities
            messages[f"{rs[i]:.10g} analysis"] = f"{type(exc).__name__}: {exc}"
            continue
        for key in (
            "force",
            "force_ring2",
            "force_kink",
            "z1",
            "equator_radius",
            "pole_curvature",
            "c2_equator",
            "growth_rate",
            "growth_rate_symmetric",
        ):
            num[key][i] = info.get(key, math.nan)
        ints["branch"][i] = branch_code(info["branch"])
        ints["stable"][i] = info.get("stable", -1)
        ints["stable_symmetric"][i] = info.get("stable_symmetric", -1)
    # 2 dE/dr along the branch, the force-free point included
    good = segment >= 0
    r_all = np.concatenate((rs[good], [r0])) if free_ok else rs[good]
    e_all = np.concatenate((num["energy"][good], [free.energy])) if free_ok else num["energy"][good]
    # one segment: the converged points are consecutive through the force-free shape (a
    # side is not attempted past its first failure)
    fe = energy_force(r_all, e_all, np.zeros(r_all.size, dtype=int))
    force_energy = np.full(npt, np.nan)
    force_energy[good] = fe[: int(good.sum())]

    codes = np.array([status_code(s) for s in status], dtype=np.int8)
    dims = ("r",)
    ds = xr.Dataset(
        {
            "energy": var(num["energy"], dims, "energy", "bending energy (Eq. 1)"),
            "force": var(
                num["force"], dims, "force", "ring force f = F R0/(4 pi kappa), multiplier"
            ),
            "force_ring2": var(
                num["force_ring2"],
                dims,
                "force",
                "ring force of Eq. (ring2) as printed (one side; estimates f/2 = dE/dr)",
                ring2_offset=RING2_OFFSET,
            ),
            "force_kink": var(
                num["force_kink"],
                dims,
                "force",
                "ring force from the jump of dH/ds across the ring (estimates f)",
            ),
            "z1": var(num["z1"], dims, "length", "z1 of Eq. (ring2): |z| of the node k away"),
            "force_energy": var(
                force_energy, dims, "force", "ring force from the energy, f = 2 dE/dr"
            ),
            "branch": xr.Variable(dims, ints["branch"], _branch_attrs()),
            "stable": xr.Variable(
                dims,
                ints["stable"],
                _stability_attrs("linear stability, every mode (1 stable, 0 unstable, -1 unknown)"),
            ),
            "stable_symmetric": xr.Variable(
                dims,
                ints["stable_symmetric"],
                _stability_attrs("linear stability, mirror-symmetric modes only"),
            ),
            "growth_rate": var(
                num["growth_rate"], dims, "1/time", "largest growth rate of all modes"
            ),
            "growth_rate_symmetric": var(
                num["growth_rate_symmetric"],
                dims,
                "1/time",
                "largest growth rate of the mirror-symmetric modes",
            ),
            "status": xr.Variable(dims, codes, status_attrs()),
            "pole_distance": var(num["pole_distance"], dims, "length", "z_N - z_0"),
            "equator_radius": var(
                num["equator_radius"], dims, "length", "radius at mid-height (the ring)"
            ),
            "pole_curvature": var(
                num["pole_curvature"], dims, "curvature", "(H_0 + H_N)/4 at the poles"
            ),
            "c2_equator": var(
                num["c2_equator"], dims, "curvature", "meridional curvature C2 at the ring"
            ),
            "residual": var(num["residual"], dims, "R0 kappa/(eta R0^4)", "final max |v_n|"),
            "steps": var(steps, dims, "1", "Newton iterations of the last solve"),
            "substeps": var(substeps, dims, "1", "continuation solves to reach the point"),
            "wall_time": var(walls, dims, "seconds", "wall-clock time of the point"),
            "sim_time": var(num["sim_time"], dims, "time", "pseudo-time of the last solve"),
            "sigma": var(num["sigma"], dims, "tension", "surface tension (multiplier)"),
            "pressure": var(num["pressure"], dims, "pressure", "pressure (multiplier)"),
            "rho": var(rho, ("r", "s"), "length", "distance from the symmetry axis"),
            "z": var(zz, ("r", "s"), "length", "height along the symmetry axis"),
        },
        coords={
            "r": var(rs, "r", "length", "ring radius (equator radius imposed by the ring)"),
            "s": var(np.arange(nn) / n, "s", "1", "relative arclength s/L (node index / N)"),
        },
    )
    ds["growth_rate"].attrs["units"] = "kappa/(eta R0^4)"
    ds["growth_rate_symmetric"].attrs["units"] = "kappa/(eta R0^4)"
    ds.attrs.update(
        provenance(
            N=n,
            tol=tol,
            v=v,
            init=init,
            method="fast",
            max_wall_per_point=max_wall_per_point,
            free_status=free.status,
            free_branch=shape_class(free.geometry),
            free_energy=free.energy,
            free_equator_radius=free.geometry.equator_radius,
            free_pole_distance=free.geometry.pole_distance,
            r_min_geom=r_min,
            r_max_geom=r_max,
            upper_end_r=ends["upper"][0],
            upper_end_reason=ends["upper"][1],
            lower_end_r=ends["lower"][0],
            lower_end_reason=ends["lower"][1],
            branch_criterion="prolate if (H_0 + H_N)/4 > 1 (poles sharper than the unit sphere)",
            jump_criterion=(
                f"substep accepted if converged and max node distance from the secant "
                f"prediction <= {JUMP_TOL} R0; halved down to {STEP_MIN} R0 "
                f"(largest substep {STEP_MAX} R0)"
            ),
            stability_method=(
                "finite eigenvalues of -J x = mu B x, J the central-difference Jacobian of "
                "the steady residual (normal velocity, gauge, constraints), B the normal "
                "rows; stable if every mu < 0"
            ),
            ring2_offset=RING2_OFFSET,
            point_messages=messages or None,
            wall_time_total=time.perf_counter() - t_start,
        )
    )
    return ds


# ----------------------------------------------------------------------------------------
# reading branches
# ----------------------------------------------------------------------------------------
def _good(ds: xr.Dataset, code: int | None = None) -> np.ndarray:
    ok = ds["status"].values == status_code("converged")
    if code is not None:
        ok &= ds["branch"].values == code
    return ok


def crossing_radius(ds_prolate: xr.Dataset, ds_oblate: xr.Dataset) -> float:
    """Ring radius r_c where the prolate and oblate energies cross (first-order transition).

    E_prolate − E_oblate is interpolated linearly on the union of the two grids, using the
    converged points of each branch that carry its own label; r_c is the first sign change
    from negative (prolate lower) to positive.  NaN if the curves do not cross where both
    exist.
    """
    rp = ds_prolate["r"].values[_good(ds_prolate, 0)]
    ep = ds_prolate["energy"].values[_good(ds_prolate, 0)]
    ro = ds_oblate["r"].values[_good(ds_oblate, 1)]
    eo = ds_oblate["energy"].values[_good(ds_oblate, 1)]
    if rp.size < 2 or ro.size < 2:
        return math.nan
    lo, hi = max(rp.min(), ro.min()), min(rp.max(), ro.max())
    x = np.unique(np.concatenate((rp, ro)))
    x = x[(x >= lo) & (x <= hi)]
    if x.size < 2:
        return math.nan
    d = np.interp(x, rp, ep) - np.interp(x, ro, eo)
    for i in range(x.size - 1):
        if d[i] < 0.0 <= d[i + 1]:
            return float(x[i] - d[i] * (x[i + 1] - x[i]) / (d[i + 1] - d[i]))
    return math.nan


def _zero_crossing(x: np.ndarray, y: np.ndarray, rising: bool) -> float:
    for i in range(x.size - 1):
        a, b = y[i], y[i + 1]
        if not (np.isfinite(a) and np.isfinite(b)):
            continue
        if (rising and a < 0.0 <= b) or (not rising and a > 0.0 >= b):
            return float(x[i] - a * (x[i + 1] - x[i]) / (b - a))
    return math.nan


#: criteria of :func:`branch_limit`
LIMIT_CRITERIA = ("exists", "stable", "stable_symmetric", "force_zero")


def branch_limit(ds: xr.Dataset, side: str = "upper", criterion: str = "exists") -> float:
    """Where a branch ends on one side of its force-free shape.

    Parameters
    ----------
    ds : a dataset of :func:`ring_branch`.
    side : ``"upper"`` (growing r) or ``"lower"``.
    criterion :
        ``"exists"``: the last radius the continuation reached on its own branch (attr
        ``upper_end_r``/``lower_end_r``, accurate to the smallest substep);
        ``"stable"`` / ``"stable_symmetric"``: where the largest growth rate (of every
        mode / of the mirror-symmetric modes) first becomes positive, interpolated
        linearly between grid points (the last radius reached if it never does);
        ``"force_zero"``: where the ring force f changes sign past the force-free shape
        (the unstable force-free shape: for a ring that can only push, or only pull, the
        branch ends there).
    """
    side = check_choice("side", side, ("upper", "lower"))
    criterion = check_choice("criterion", criterion, LIMIT_CRITERIA)
    end = float(ds.attrs.get(f"{side}_end_r", math.nan))
    r0 = float(ds.attrs.get("free_equator_radius", math.nan))
    ok = _good(ds)
    r = ds["r"].values
    sel = ok & ((r > r0) if side == "upper" else (r <= r0))
    x = r[sel]
    if criterion == "exists":
        return end
    order = np.argsort(x) if side == "upper" else np.argsort(-x)
    x = x[order]
    if criterion in ("stable", "stable_symmetric"):
        key = "growth_rate" if criterion == "stable" else "growth_rate_symmetric"
        y = ds[key].values[sel][order]
        # start from the force-free shape, stable by assumption of the branch's label
        r_cross = _zero_crossing(x, y, rising=True)
        if math.isfinite(r_cross):
            return r_cross
        if y.size and y[0] > 0.0:
            return r0
        return end
    y = ds["force"].values[sel][order]
    # past the force-free shape the force has the sign of the step; find its return to 0
    sgn = 1.0 if side == "upper" else -1.0
    return _zero_crossing(x, sgn * y, rising=False)


def prolate_upper_end(ds_prolate: xr.Dataset, criterion: str = "exists") -> float:
    """The largest r of the prolate branch (where it jumps): :func:`branch_limit` on the
    upper side; ``"exists"`` gives the fold of the mirror-symmetric branch,
    ``"stable"`` the onset of the antisymmetric instability, ``"force_zero"`` the
    force-free (energy-maximum) prolate."""
    return branch_limit(ds_prolate, "upper", criterion)


def oblate_lower_end(ds_oblate: xr.Dataset, criterion: str = "exists") -> float:
    """The smallest r of the oblate branch: :func:`branch_limit` on the lower side."""
    return branch_limit(ds_oblate, "lower", criterion)
