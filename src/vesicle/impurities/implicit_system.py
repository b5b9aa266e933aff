r"""The residual and Jacobian of a linearly implicit step of Eqs. 19 and 22 (Sec. 5).

The unknowns y = [ρ_1..ρ_{N−1}, z_0..z_N, φ_0..φ_N, W, σ, drift] (W: the gauge's unknowns)
and the rows: the normal rows n·(r − r_old)/Δt − v_n (Eq. 19), the gauge rows, the φ rows
of Eq. 22 with the node velocity of the step,

    (φ − φ_old)/Δt − v_t ∂_sφ + φ H v_n − d Δ̃μ = 0,

and the constraint rows (area, centre).  Every row of node i depends on the unknowns of
nodes i−4..i+4 only: the stiffness K is built by coloured finite differences, the mass
part (the 1/Δt terms), the multiplier columns and the constraint rows are analytic, and
M/Δt + K is factorised as a bordered banded matrix (:mod:`vesicle.numerics.banded`).  One
step of Δt and two of Δt/2 give the extrapolated step of the adaptive scheme.  The method
and its accuracy are in docs/impurities.md (Numerics).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp

from vesicle.impurities.equations import chemical_potential, normal_velocity
from vesicle.impurities.parameters import ImpurityParams
from vesicle.model.dynamics import constraint_gradients, constraint_values
from vesicle.model.gauge import DEFAULT as DEFAULT_GAUGE
from vesicle.model.gauge import Gauge
from vesicle.model.geometry import Geometry
from vesicle.model.units import AREA_SPHERE
from vesicle.numerics.banded import BandPattern, BorderedLU
from vesicle.numerics.jacobian import banded_fd, colour_groups

__all__ = ["BAND"]

#: half-width, in nodes, of the dependence of every row on the unknowns
BAND = 4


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
        columns and the constraint rows, analytic, are in :meth:`point`; the accuracy of
        forward differences is in docs/impurities.md."""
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
        stiffness of ``lin`` there too); docs/impurities.md."""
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
