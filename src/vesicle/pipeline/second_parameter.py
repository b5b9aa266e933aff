r"""A filament system with a second parameter, as a two-parameter family in (λ, μ).

:class:`_VolumeFamily` makes a :class:`vesicle.filaments.system.FilamentSystem` (the ring's
``_RingSystem``, the rod's ``_RodSystem``) a :class:`~vesicle.numerics.two_parameter.Family`
of :mod:`vesicle.numerics.two_parameter`, with λ the filament's parameter (ℓ or r) and μ the
second parameter: the reduced volume v (the volume row V/(v V_sphere) − 1 is the only one
that depends on v, so ∂F/∂v = −V/(v² V_sphere) in that row is exact,
:meth:`~vesicle.filaments.system.FilamentSystem.volume_derivative`, and so is the parameter
derivative of the Jacobian, the volume row of J u times −1/v) or the spontaneous curvature
c0 of Eq. 1 (c0 enters the residual only through the normal velocity's
2 c0 C1 C2 − ½ c0² H, a quadratic, so ∂F/∂c0 by a central difference is exact,
:meth:`~vesicle.filaments.system.FilamentSystem.c0_residual_derivative`).

It also gives the scalars a boundary is a condition on: the filament's multiplier f
(Eq. 15 of the rod, Eq. (ring2) of the ring), the pole distance z_N − z_0, C2 at a node
(Eq. 8), the energy of Eq. 1, with their gradients; the blocks of the Jacobian whose
singularity a fold or a symmetry-breaking branch point is; and the shape check of a traced
point.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import scipy.sparse as sp

from vesicle.errors import check_choice
from vesicle.model.geometry import Geometry
from vesicle.model.units import FORCE_UNIT
from vesicle.numerics.two_parameter import Condition, Family, JacobianBlock

__all__ = ["SECOND_PARAMETERS"]

#: the second parameters a boundary is traced in: the reduced volume (Figs. 2b, 3c) or the
#: spontaneous curvature at one v (the (c0, ℓ) and (c0, r) diagrams)
SECOND_PARAMETERS = ("v", "c0")

#: the step of the central differences in c0 (exact at any step: the residual and the
#: energy are quadratic in c0)
C0_STEP = 0.5
#: |f| ≤ FORCE_TOL, |z_N − z_0| ≤ CONTACT_TOL, |C2_k| ≤ CURVATURE_TOL at a traced point
FORCE_TOL = 1e-11
CONTACT_TOL = 1e-11
CURVATURE_TOL = 1e-10
#: step of the central differences of the energy and of C2 in the node coordinates
NODE_STEP = 1e-6


class _VolumeFamily:
    """A :class:`vesicle.filaments.system.FilamentSystem` as a
    :class:`~vesicle.numerics.two_parameter.Family`
    in (λ, μ), with a small cache of whole-space Jacobians shared with its blocks.

    ``second``: the second parameter μ, ``v`` (the reduced volume: ∂F/∂v exact, in the
    volume row) or ``c0`` (the spontaneous curvature of Eq. 1: ∂F/∂c0 exact, the residual
    being quadratic in c0, :meth:`~vesicle.filaments.system.FilamentSystem.c0_residual_derivative`;
    J_c0 u by a central directional difference of it)."""

    def __init__(self, fs, second: str = "v"):
        self.fs = fs
        self.second = check_choice("second", second, SECOND_PARAMETERS)
        self._jac: dict = {}
        n_nodes = fs.lay.n_rho + fs.lay.n_z
        self.n_nodes = n_nodes
        self.family = Family(self.residual, self.jacobian, fs.norm)

    def hold(self, mu: float) -> None:
        """Hold the second parameter at μ."""
        if self.second == "v":
            self.fs.set_volume(mu)
        else:
            self.fs.set_c0(mu)

    def whole_jacobian(self, y: np.ndarray, lam: float, v: float) -> sp.csc_matrix:
        self.hold(v)
        key = (float(v), y.tobytes())
        if key not in self._jac:
            if len(self._jac) >= 3:
                self._jac.pop(next(iter(self._jac)))
            self._jac[key] = self.fs.jacobian_at(y)
        return self._jac[key]

    def residual(self, x: np.ndarray, lam: float, v: float) -> np.ndarray:
        self.hold(v)
        return self.fs.residual(x, lam)

    def jacobian(self, x: np.ndarray, lam: float, v: float):
        fs = self.fs
        jac = self.whole_jacobian(fs.lift(x), lam, v)
        f_x = sp.csc_matrix(fs.qe_t @ jac @ fs.qy)
        if self.second == "c0":
            return f_x, fs.f_lam, fs.c0_derivative(x, lam)
        return f_x, fs.f_lam, fs.volume_derivative(x, lam)

    def parameter_derivative(self, y, lam, v, u):
        """(J_λ u, J_μ u): J does not depend on λ; in v only its volume row does
        (∇V/(v V_sphere): its derivative is that row over −v), exactly; in c0 the
        directional derivative of ∂F/∂c0 along u, by a central difference."""
        if self.second == "c0":
            self.hold(v)
            size = float(np.max(np.abs(u)))
            eps = NODE_STEP * max(1.0, float(np.max(np.abs(y)))) / max(size, 1e-300)
            fs = self.fs
            d = fs.c0_residual_derivative(y + eps * u) - fs.c0_residual_derivative(y - eps * u)
            return np.zeros(y.size), d / (2.0 * eps)
        ju = self.whole_jacobian(y, lam, v) @ u
        d = np.zeros(y.size)
        i = self.fs.i_volume
        d[i] = -ju[i] / v
        return np.zeros(y.size), d

    def block(self, sector: str, central: bool = False) -> JacobianBlock:
        """The block of the whole Jacobian at the symmetric state whose singularity a curve
        follows: the system's own sector (a fold) or the antisymmetric one (a
        symmetry-breaking branch point)."""
        fs = self.fs
        if sector == "antisymmetric":
            left, right = fs.qe_anti, fs.qy_anti
        else:
            left, right = fs.qe, fs.qy
        return JacobianBlock(
            jacobian=self.whole_jacobian,
            lift=fs.qy,
            left=left,
            right=right,
            parameter_derivative=self.parameter_derivative,
            central=central,
        )

    # --- scalars of a state -------------------------------------------------------------
    def geometry(self, x: np.ndarray) -> Geometry:
        rho, z, _ = self.fs.unpack(x)
        return Geometry(rho, z)

    def force(self, x: np.ndarray) -> float:
        return float(self.fs.unpack(x)[2][self.fs.load]) / FORCE_UNIT

    def force_condition(self) -> Condition:
        """f = 0: the filament's multiplier, exact gradient."""
        fs = self.fs
        row = np.asarray(fs.qy[fs.i_load].todense()).ravel() / FORCE_UNIT
        return Condition(
            lambda x, lam, v: self.force(x), lambda x, lam, v: (row, 0.0, 0.0), FORCE_TOL
        )

    def contact_condition(self) -> Condition:
        """z_N − z_0 = 0 (the poles touch), exact gradient."""
        fs = self.fs
        i0 = fs.lay.n_rho
        i1 = i0 + fs.n
        row = np.asarray((fs.qy[i1] - fs.qy[i0]).todense()).ravel()
        return Condition(
            lambda x, lam, v: float(fs.lift(x)[i1] - fs.lift(x)[i0]),
            lambda x, lam, v: (row, 0.0, 0.0),
            CONTACT_TOL,
        )

    def node_gradient(self, x: np.ndarray, fn) -> np.ndarray:
        """∇_x of a scalar of the contour, ``fn(Geometry of a batch) -> (batch,)``, by
        central differences in every node coordinate at once (one batch of contours)."""
        fs = self.fs
        y = fs.lift(x)
        k = self.n_nodes
        batch = np.repeat(y[None, :], 2 * k, axis=0)
        idx = np.arange(k)
        batch[idx, idx] += NODE_STEP
        batch[k + idx, idx] -= NODE_STEP
        rho, z, _, _ = fs.lay.unpack(batch)
        vals = np.asarray(fn(Geometry(rho, z)), dtype=float)
        gy = np.zeros(y.size)
        gy[:k] = (vals[:k] - vals[k:]) / (2.0 * NODE_STEP)
        return np.asarray(fs.qy.T @ gy).ravel()

    def energy_scalar(self) -> Condition:
        """The energy of Eq. 1; in c0 (the second parameter) with its derivative in c0,
        exact by a central difference (E is quadratic in c0)."""
        if self.second == "c0":

            def grad(x, lam, mu):
                geo = self.geometry(x)
                d_mu = (geo.energy(mu + C0_STEP) - geo.energy(mu - C0_STEP)) / (2.0 * C0_STEP)
                return self.node_gradient(x, lambda g: g.energy(mu)), 0.0, float(d_mu)

            return Condition(lambda x, lam, mu: self.geometry(x).energy(mu), grad)
        c0 = self.fs.problem.c0
        return Condition(
            lambda x, lam, v: self.geometry(x).energy(c0),
            lambda x, lam, v: (self.node_gradient(x, lambda g: g.energy(c0)), 0.0, 0.0),
        )

    def curvature_condition(self, node: int) -> Condition:
        """C2 at ``node`` = 0."""
        return Condition(
            lambda x, lam, v: float(self.geometry(x).c2[node]),
            lambda x, lam, v: (self.node_gradient(x, lambda g: g.c2[:, node]), 0.0, 0.0),
            CURVATURE_TOL,
        )

    # --- the shape check of a traced point --------------------------------------------------
    def state_check(self, new_x, new_s, prev_x, prev_tx, prev_s, contact: bool = False):
        """The system's check (bad shape, poles in contact, a jump) on the state part of
        two points of an extended system; with ``contact`` touching poles are allowed."""
        fs = self.fs
        new = SimpleNamespace(x=new_x, s=new_s)
        prev = SimpleNamespace(y=np.append(prev_x, 0.0), tangent=np.append(prev_tx, 0.0), s=prev_s)
        reason = fs.check(new, prev)
        if reason == "poles in contact" and contact:
            pd = self.geometry(new_x).pole_distance
            if abs(pd) <= 1e-8:
                return None
        return reason
