r"""The coupled equations of the impurity dynamics on a contour (Sec. 5, Eqs. 16-22).

The chemical potential μ (the bracket of Eq. 22), the impurity terms of the normal
velocity and v_n itself (Eq. 19), the rate ∂_tφ at a moving grid node (Eq. 22), the free
energy F (Eqs. 1, 16-18) and the budget of dF/dt, the normal velocity with the multipliers
of Eq. 6, and the shift that restores ∫φ dA = 0 (Eq. 20).  Units κ = η = R0 = 1 (Eq. 23);
the operators are those of :class:`vesicle.model.geometry.Geometry`.  The signs, and their
check against Eq. 25 term by term, are in docs/impurities.md (Model).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from vesicle.impurities.parameters import ImpurityParams
from vesicle.model.dynamics import (
    bending_velocity,
    constraint_gradients,
    constraint_values,
    velocity_adjoint,
)
from vesicle.model.geometry import Geometry
from vesicle.model.units import ENERGY_UNIT

__all__ = [
    "chemical_potential",
    "conserve",
    "constrained_velocity",
    "energy_rate",
    "free_energy",
    "impurity_velocity",
    "normal_velocity",
    "phi_rate",
]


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

    dF/dt = −∫u_n v_n dA − ∫μ φ H v_n dA + d∫μ Δ̃μ dA (``shape``, ``dilution``,
    ``diffusion`` and their sum ``total``), with u_n = −δF/δr at fixed Φ (Eq. 19 without
    the multipliers) and v_n the constrained normal velocity (:func:`constrained_velocity`).
    The middle term, from φHv_n of Eq. 22, need not be negative (docs/impurities.md).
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
