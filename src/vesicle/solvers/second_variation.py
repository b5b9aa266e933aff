r"""The second variation of the energy on the constraint manifold, by mirror sector.

An equilibrium of the constrained problem is a critical point of the Lagrangian

.. math::  L = E + \sigma A + p V - F\,c - \mu\,(P - P_0) - \nu\cdot G - \lambda_d Z_c

on the manifold of the constraints: area A, volume V (σ, p), the filament's constraint c
with its force F (the ring: ρ = r on its node, :mod:`vesicle.model.ring_models`), the ring
model's position constraint P with μ (pinned, area), the gauge rows G that place the nodes
(ν) and the centring Z_c = (z_0 + z_N)/2 (λ_d).  Its stability is the sign of the second
variation: the Hessian of L restricted to the tangent space T of the constraints.

The unknowns are the node coordinates x, the gauge's W and the ring's grading a
(:class:`vesicle.solvers.integrators.Layout` without its multipliers).  The first variation of
E + σA + pV is the membrane's normal force, the node force n_i W_i(−v_c + σH + p)_i of
Eqs. 4–6 (W_i the node's area, :func:`vesicle.model.ring_models.node_area`; v_c the bending
velocity of Eq. 5): the force the dynamics integrates.  The second variation is its
Jacobian in x (central coloured differences), which carries the rotation of the normals
— the membrane's force at the ring turns with the membrane, the ring's radial force does
not — plus the exact second derivatives of the constraints that are not linear in x:
μ ∂²P/∂x² (central differences of the exact gradient of P) and ν·∂²G (nested
differences; ν vanishes at a mirror-symmetric state).  c = ρ_{N/2} and Z_c are linear.
The multipliers σ, p, F and μ are the state's; ν and λ_d solve the stationarity of L in
the least-squares sense (:attr:`SecondVariation.stationarity` is what is left, relative
to the force).  T is the null space of the exact constraint Jacobian (gauge rows,
position row, A, V, c, Z_c).

The eigenvalues are those of the pencil H q = −μ M q on T, M the metric of the
dynamics: Σ W_i (n_i·δx_i)² (normal displacements over the node's area) plus ζ τ_m² for
a sliding ring (its drag, :func:`vesicle.model.ring_models.sliding_drag`).  With that metric
they are the growth rates of a gradient flow of L with the mobility of the dynamics, so
they are comparable to :func:`vesicle.solvers.sectors.linear_stability` number by number; their
signs do not depend on the metric.  At a mirror-symmetric state T splits into its
symmetric and antisymmetric halves (the mirror maps of :func:`vesicle.solvers.sectors.mirror_maps`
restricted to the state unknowns).

Where the dynamics is the gradient flow of L (its multiplier fields the normal parts of
the constraints' gradients, the ring's tangential balance included), these rates are the
dynamics' rates; where a constraint or a multiplier is treated differently, they differ.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import scipy.linalg as sla

from vesicle.errors import ParameterError
from vesicle.model import ring_models
from vesicle.model.dynamics import Problem, fixed_fields
from vesicle.model.geometry import Geometry
from vesicle.model.units import ENERGY_UNIT
from vesicle.numerics.jacobian import banded_fd, colour_groups
from vesicle.solvers.integrators import BAND, FastSystem, Result
from vesicle.solvers.sectors import Stability, jacobian_step, mirror_maps, sector_basis

__all__ = ["SecondVariation", "assemble", "offset_stiffness", "second_variation"]


@dataclass(frozen=True)
class SecondVariation(Stability):
    """The spectrum of the second variation (module docstring) as rates −μ, with the
    :class:`vesicle.solvers.sectors.Stability` properties (``growth_rate``, ``stable``, ...).

    Attributes
    ----------
    stationarity : |∇L| on the state unknowns over |the membrane's force|, ν and λ_d
        fitted: how far the state is from a critical point of L.
    asymmetry : |H − Hᵀ| / |H| on T: the second variation of a discrete first variation
        is symmetric to its discretisation error.
    gauge_multiplier : max |ν|.
    """

    stationarity: float = math.nan
    asymmetry: float = math.nan
    gauge_multiplier: float = math.nan


def _state_index(lay) -> np.ndarray:
    """Indices of the state unknowns in y: nodes, gauge W, and the ring's grading."""
    idx = list(range(lay.off_lam))
    if ring_models.SHIFT in lay.names:
        idx.append(lay.off_lam + lay.names.index(ring_models.SHIFT))
    return np.array(idx, dtype=int)


def _constraint_rows(lay, problem: Problem) -> np.ndarray:
    """Rows of the FastSystem Jacobian that are constraints of the manifold: the gauge
    rows and the constraint rows but the slip row and a sliding ring's row (those are
    stationarity conditions, not constraints)."""
    rows = list(range(lay.n + 1, lay.n_local))
    for a, k in enumerate(lay.names):
        if k == ring_models.SLIP:
            continue
        if k == ring_models.SHIFT and problem.ring_model == "sliding":
            continue
        rows.append(lay.n_local + a)
    return np.array(rows, dtype=int)


class _Forces:
    """The node-space force of E + σA + pV, B(x)ᵀ W(x) (−v_c + σH + p − λ_d n_z), as a
    function of the state unknowns (batched; λ_d the drift, zero at a mirror-symmetric
    state)."""

    def __init__(self, sysm: FastSystem, y0: np.ndarray, lam: dict, sel: np.ndarray):
        self.sysm = sysm
        self.lay = sysm.lay
        self.y0 = y0
        self.sel = sel
        self.sigma = float(lam.get("sigma", sysm.problem.tension))
        self.pressure = float(lam.get("pressure", sysm.problem.pressure))
        # the rigid drift of a state without mirror symmetry: the uniform body force that
        # balances the discrete forces' net axial part (vesicle.model.dynamics, CENTRE)
        self.drift = float(lam.get("drift", 0.0))

    def __call__(self, ys: np.ndarray) -> np.ndarray:
        lay = self.lay
        y = np.repeat(self.y0[None, :], ys.shape[0], axis=0) if ys.ndim == 2 else self.y0.copy()
        y[..., self.sel] = ys
        rho, z, _, _ = lay.unpack(y)
        geo = Geometry(rho, z)
        problem = self.sysm.problem
        vc = fixed_fields(geo, problem)
        if problem.mode in ("area_volume", "area_pressure"):
            vc = vc - self.sigma * geo.h
        if problem.mode == "area_volume":
            vc = vc - self.pressure
        n_r, n_z = geo.normal
        if self.drift:
            vc = vc + self.drift * n_z
        f = -vc * ring_models.node_area(geo)
        out = np.zeros(ys.shape)
        out[..., : lay.n_rho] = (f * n_r)[..., 1:-1]
        out[..., lay.n_rho : lay.off_w] = f * n_z
        return out


def _local_groups(lay, size: int, band: int):
    """Colour groups of the state unknowns (nodes and W; the grading a, a scalar, is done
    on its own) for a function whose entries are attached to the unknowns' nodes."""
    return _groups(lay.n, lay.n_w, size, band)


@lru_cache(maxsize=32)
def _groups(n: int, n_w: int, size: int, band: int):
    """:func:`_local_groups` of N intervals and ``n_w`` gauge unknowns (cached)."""
    nodes = np.concatenate((np.arange(1, n), np.arange(n + 1), np.arange(n_w), [n // 2]))[:size]
    fields = [(1, n - 1, 0), (0, n, n - 1)]
    if n_w:
        fields.append((0, n - 1, 2 * n))
    return colour_groups(nodes, fields, band)


def _jacobian(fun, y: np.ndarray, groups, eps: float, scalar_col: int | None) -> np.ndarray:
    """Dense Jacobian of a banded ``fun`` of the state unknowns (coloured central
    differences) with the column of the scalar unknown ``scalar_col`` done apart."""
    f0 = fun(y)
    r, c, v = banded_fd(fun, y, f0, groups, eps=eps, batched=True)
    jac = np.zeros((f0.size, y.size))
    np.add.at(jac, (r, c), v)
    if scalar_col is not None:
        yp, ym = y.copy(), y.copy()
        yp[scalar_col] += eps
        ym[scalar_col] -= eps
        jac[:, scalar_col] = (fun(yp) - fun(ym)) / (2.0 * eps)
    return jac


@dataclass
class _Assembly:
    """The pieces of the second variation at one state (:func:`assemble`)."""

    hess: np.ndarray  # Jacobian of ∇L in the state unknowns
    mass: np.ndarray  # the dynamics' metric
    constraints: np.ndarray  # rows: the constraints' gradients (tangent space ⊥ them)
    to: np.ndarray  # the mirror as a signed permutation of the state unknowns
    sign: np.ndarray
    sel: np.ndarray  # the state unknowns' indices in the FastSystem unknowns
    lay: object
    stationarity: float
    gauge_multiplier: float


def assemble(result: Result, eps: float | None = None, jac=None) -> _Assembly:
    """The Hessian of L, the metric and the constraints at ``result`` (module
    docstring); ``jac``, if given, is the Jacobian of
    :class:`vesicle.solvers.integrators.FastSystem`
    at this state (a continuation point's), whose constraint rows are used."""
    problem = result.problem
    if problem.rod is not None:
        raise ParameterError("problem", "rod", "the second variation covers free and ring states")
    contour = result.contour
    n = contour.n
    sysm = FastSystem(problem, n)
    lay = sysm.lay
    lam = {k: float(result.multipliers.get(k, 0.0)) for k in lay.names}
    y = lay.pack(contour.rho, contour.z, lam)
    res, geo, _ = sysm.residual(y, y, 0.0)
    if eps is None:
        eps = jacobian_step(n, float(np.min(geo.chords)))
    if jac is None:
        jac = sysm.jacobian(y, y, 0.0, res[: lay.n_local], geo, eps=eps)
    sel = _state_index(lay)
    ns = sel.size
    i_shift = (
        int(np.flatnonzero(sel == lay.off_lam + lay.names.index(ring_models.SHIFT))[0])
        if ring_models.SHIFT in lay.names
        else None
    )
    ys = y[sel]
    groups = _local_groups(lay, ns, max(BAND, problem.gauge.band))

    # the first variation and its Jacobian
    forces = _Forces(sysm, y, lam, sel)
    f = forces(ys)
    hess = _jacobian(forces, ys, groups, eps, None)
    grad = f.copy()
    force_scale = float(np.max(np.abs(f)))
    m = n // 2
    if problem.ring is not None:
        grad[m - 1] -= lam["ring_force"]  # −F ∂(ρ_m)/∂x
    slip = lam.get(ring_models.SLIP, 0.0)
    if ring_models.SLIP in lay.names:
        grad_p = _position_gradient(problem, lay, sel)
        grad -= slip * grad_p(ys)
        if slip:
            hess -= slip * _jacobian(grad_p, ys, groups, eps, i_shift)

    # constraints, and the gauge multipliers by least squares
    rows = _constraint_rows(lay, problem)
    if hasattr(jac, "tocsr"):
        c_all = jac.tocsr()[rows][:, sel].toarray()
    else:
        c_all = np.asarray(jac)[np.ix_(rows, sel)]
    n_gauge = lay.n_local - (lay.n + 1)
    g_rows = c_all[:n_gauge]
    cen = np.zeros(ns)
    cen[lay.n_rho] = cen[lay.n_rho + n] = 0.5
    basis = np.column_stack((g_rows.T, cen))
    coef, *_ = np.linalg.lstsq(basis, grad, rcond=None)
    nu = coef[:n_gauge]
    stationarity = float(np.max(np.abs(grad - basis @ coef))) / max(force_scale, 1e-300)
    nu_max = float(np.max(np.abs(nu))) if nu.size else 0.0
    if nu_max > 1e-12 * max(force_scale, 1.0):
        if sysm.ring is not None and not problem.gauge.adaptive:
            # the exact gradient of ν·G on equal chords, differenced once
            exact = sysm.ring.gauge_gradient
            h_g = _jacobian(
                lambda u: exact(u, nu) if u.ndim == 2 else exact(u, nu)[0],
                ys,
                groups,
                eps,
                i_shift,
            )
        else:
            h_g = _jacobian(_gauge_gradient(sysm, y, sel, nu), ys, groups, NESTED_STEP, i_shift)
        if i_shift is not None:  # the grading's row is dense: the Hessian is symmetric
            h_g[i_shift] = h_g[:, i_shift]
        hess -= h_g

    # the metric of the dynamics
    n_r, n_z = geo.normal
    bmat = np.zeros((n + 1, ns))
    i = np.arange(1, n)
    bmat[i, i - 1] = n_r[1:-1]
    bmat[np.arange(n + 1), lay.n_rho + np.arange(n + 1)] = n_z
    mass = bmat.T @ (ring_models.node_area(geo)[:, None] * bmat)
    if problem.ring is not None and problem.ring_model == "sliding":
        t_r, t_z = geo.tangent
        t = np.zeros(ns)
        t[m - 1], t[lay.n_rho + m] = t_r[m], t_z[m]
        mass += ring_models.sliding_drag(problem.ring) * np.outer(t, t)

    # the centring fixes the rigid translation, an exact zero mode of L: on the manifold
    # it is imposed as W-orthogonality to the translation (the quotient by translations,
    # as the dynamics' drift does: same signs and zeros as (z_0 + z_N)/2 = 0, and the
    # dynamics' metric on what is left)
    t_x = np.zeros(ns)
    t_x[lay.n_rho : lay.off_w] = 1.0
    i_cen = lay.n_local + lay.names.index("drift") if "drift" in lay.names else None
    keep = np.array([rw != i_cen for rw in rows])
    c_all = np.vstack((c_all[keep], mass @ t_x))
    y_to, y_sign, _, _ = mirror_maps(problem, n)
    pos = np.full(lay.size, -1)
    pos[sel] = np.arange(ns)
    return _Assembly(
        hess=hess,
        mass=mass,
        constraints=c_all,
        to=pos[y_to[sel]],
        sign=y_sign[sel],
        sel=sel,
        lay=lay,
        stationarity=stationarity,
        gauge_multiplier=nu_max,
    )


def second_variation(
    result: Result, eps: float | None = None, sectors: bool = True, jac=None
) -> SecondVariation:
    """The second variation of the energy at the converged state ``result`` on the
    manifold of its problem's constraints (module docstring), split by mirror sector at
    a mirror-symmetric state (``sectors``).

    Parameters
    ----------
    result : a converged state (a free vesicle, or one held by a ring of any model).
    eps : step of the central differences (default :func:`vesicle.solvers.sectors.jacobian_step`).
    jac : the Jacobian of :class:`vesicle.solvers.integrators.FastSystem` at this state, if
    computed.
    """
    asm = assemble(result, eps, jac)
    hess, mass = asm.hess, asm.mass
    ns = hess.shape[0]
    symmetric = sectors and bool(np.all(asm.to >= 0)) and _is_symmetric(hess, asm.to, asm.sign)
    if symmetric:
        parts = [(p, sector_basis(asm.to, asm.sign, p)) for p in (1, -1)]
    else:
        parts = [(0, np.eye(ns))]
    rates, parity, asym = [], [], 0.0
    for par, q in parts:
        z = _null_space(asm.constraints @ q)
        zq = q @ z
        h_r = zq.T @ hess @ zq
        m_r = zq.T @ mass @ zq
        scale = float(np.max(np.abs(h_r))) if h_r.size else 1.0
        asym = max(asym, float(np.max(np.abs(h_r - h_r.T))) / max(scale, 1e-300))
        mu = sla.eigvals(h_r, m_r)
        mu = mu[np.isfinite(mu)].real
        rates.append(-mu)
        parity.append(np.full(mu.size, par))
    mu_all = np.concatenate(rates)
    par_all = np.concatenate(parity).astype(int)
    order = np.argsort(-mu_all)
    mu_all, par_all = mu_all[order], par_all[order]
    margin = 1e-8 * float(np.max(np.abs(mu_all))) if mu_all.size else 0.0
    return SecondVariation(
        rates=mu_all,
        parity=par_all,
        margin=max(margin, 1e-6),
        stationarity=asm.stationarity,
        asymmetry=asym,
        gauge_multiplier=asm.gauge_multiplier,
    )


def offset_stiffness(result: Result, model: str, eps: float | None = None) -> float:
    """d²E/dδ² [8πκ] at δ = 0 of the state held off ``model``'s position by δ (the
    position row P = δ: arclength, or area, below the ring minus above), predicted by the
    second variation: at a mirror-symmetric state ``result`` (μ = 0), the stationary
    value of ½ qᵀHq on the tangent space of the problem with the ring's position free
    (the sliding model's) under ∂P·q = δ is ½ δ²/(cᵀ H⁻¹ c), c the projection of ∂P (H⁻¹ c
    the linear response of the steady equations to the held position).
    Its sign is the sign of the position's stiffness: where the ring held at the model's
    position is stable, negative means that a ring free to slide is not."""
    from dataclasses import replace as _replace

    ring_models.check_model(model)
    if model == "sliding":
        raise ParameterError("model", model, "needs a position constraint: pinned or area")
    free = _replace(result, problem=_replace(result.problem, ring_model="sliding"))
    free.multipliers = {k: result.multipliers.get(k, 0.0) for k in free.problem.multipliers()}
    asm = assemble(free, eps)
    lay = asm.lay
    rho, z, _, _ = lay.unpack(lay.pack(result.contour.rho, result.contour.z, {}))
    _, gr, gz = ring_models.position(Geometry(rho, z), model)
    c = np.zeros(asm.sel.size)
    c[: lay.n_rho] = gr[1:-1]
    c[lay.n_rho : lay.off_w] = gz
    q = sector_basis(asm.to, asm.sign, -1)
    zq = q @ _null_space(asm.constraints @ q)
    h_r = zq.T @ asm.hess @ zq
    c_r = zq.T @ c
    # H as it is (the linear response of the steady equations), not its symmetric part:
    # the discrete H is symmetric only to the discretisation error, and the position is a
    # soft direction (its stiffness −F ρ_ss vanishes with the ring force)
    k = 1.0 / float(c_r @ np.linalg.solve(h_r, c_r))
    return k / ENERGY_UNIT


def _is_symmetric(hess: np.ndarray, to: np.ndarray, sign: np.ndarray) -> bool:
    """True if the Hessian commutes with the mirror (a mirror-symmetric state)."""
    right = hess[:, to] * sign
    left = np.empty_like(hess)
    left[to] = sign[:, None] * hess
    return float(np.max(np.abs(right - left))) <= 1e-6 * float(np.max(np.abs(hess)))


def _null_space(c: np.ndarray) -> np.ndarray:
    """Orthonormal basis of the null space of c (rows: constraint gradients)."""
    if c.shape[0] == 0:
        return np.eye(c.shape[1])
    _, s, vt = np.linalg.svd(c, full_matrices=True)
    tol = 1e-10 * (float(s[0]) if s.size else 1.0)
    rank = int(np.sum(s > tol))
    return vt[rank:].T


def _position_gradient(problem: Problem, lay, sel: np.ndarray):
    """The exact gradient of the ring's position row P in the state unknowns (batched)."""

    def fun(ys: np.ndarray) -> np.ndarray:
        y = np.zeros((*ys.shape[:-1], lay.size))
        y[..., sel] = ys
        rho, z, _, _ = lay.unpack(y)
        _, gr, gz = ring_models.position(Geometry(rho, z), problem.ring_model)
        out = np.zeros(ys.shape)
        out[..., : lay.n_rho] = gr[..., 1:-1]
        out[..., lay.n_rho : lay.off_w] = gz
        return out

    return fun


#: steps of the nested differences of ν·∂²G (inner, outer), relative to the shortest chord
NESTED_STEP = 1e-5
_INNER_STEP = 1e-7


def _gauge_gradient(sysm: FastSystem, y0: np.ndarray, sel: np.ndarray, nu):
    """ys ↦ (∂G/∂ys)ᵀ ν, the gradient of ν·G in the state unknowns, by central
    differences of the gauge rows (one state at a time)."""
    lay = sysm.lay
    gauge = sysm.problem.gauge
    gsel = np.arange(lay.n + 1, lay.n_local)
    ns = sel.size
    groups = _local_groups(lay, ns, gauge.band)

    def rows(ys: np.ndarray) -> np.ndarray:
        y = np.repeat(y0[None, :], ys.shape[0], axis=0) if ys.ndim == 2 else y0.copy()
        y[..., sel] = ys
        rho, z, w, lam = lay.unpack(y)
        if ys.ndim == 2:
            lam = {k: y[:, lay.off_lam + i] for i, k in enumerate(lay.names)}
        grading = None
        if sysm.graded:
            a = np.asarray(lam[ring_models.SHIFT])
            grading = np.exp(-np.multiply.outer(a, math.pi * ring_models._cos(lay.n)))
        out = np.zeros(ys.shape)
        g = gauge.rows(rho, z, w, grading)
        out[..., : gsel.size] = g
        return out

    i_shift = None
    if sysm.graded:
        i_shift = int(np.flatnonzero(sel == lay.off_lam + lay.names.index(ring_models.SHIFT))[0])

    def fun(ys: np.ndarray) -> np.ndarray:
        if ys.ndim == 2:
            return np.stack([fun(row) for row in ys])
        jac = _jacobian(rows, ys, groups, _INNER_STEP, i_shift)
        return jac[: gsel.size].T @ nu

    return fun


def stability_matrix_note() -> str:
    """How the second variation is computed, for provenance attributes."""
    return (
        "eigenvalues of H q = -mu M q on the tangent space of the constraints (gauge, "
        "ring position, area, volume, ring, centring): H the Jacobian of the membrane's "
        "normal force W(-v_c + sigma H + p) in the node coordinates plus the exact second "
        "derivatives of the ring's position constraint and of the gauge rows times their "
        "multipliers, M the metric of the dynamics"
    )
