r"""How the ring of Sec. 4 holds the membrane: three models, each a geometric constraint.

A ring of radius r holds the membrane on one parallel, ρ = r there.  *Which* parallel is
part of the model, not of the node placement:

``pinned``
    the ring holds the meridian at mid-arclength, S(below) = S(above): what the paper's
    scheme does with its ring on the middle node, since Eq. 10 keeps s/L fixed at every
    node.  The default.
``area``
    the ring sits on the parallel that splits the membrane's area in halves,
    A(below) = A(above), like a ring bound to the membrane along a line.
``sliding``
    the ring sits on whatever parallel the energy prefers: its position is one more
    unknown, and at its optimum ∂L/∂s_r = −F ρ_s = 0, i.e. the meridian is vertical at
    the ring and the ring's radial force is normal to the membrane.

Discretisation.  Whatever the model, the ring is carried by the node m = N/2, which holds
ρ_m = r (multiplier F, the ring force; its field is the normal part of ∂ρ_m/∂x over the
node's area, :func:`vesicle.model.dynamics.ring_load`).  The gauge puts node m on the model's
parallel: its monitor is multiplied by the smooth grading exp(−aπ cos(π(j + ½)/N)) on chord
j (:func:`grading`), whose amplitude a (the unknown ``ring_shift``, odd under the mirror)
moves node m along the meridian without a jump in the node spacing, and the model's
*position row* fixes a:

* pinned: P = S_lo − S_hi, the lengths of the meridian polygon below and above node m;
* area: P = A_lo − A_hi, the areas of the two halves of the polyhedral surface of
  revolution (frustums π(ρ_j + ρ_{j+1}) c_j on the chords);
* sliding: the row is t_ρ(m) = ρ_u/g at node m, the radial component of the tangent.

Both position functions are sums over chords, so moving a node along the meridian
changes them only where the node is node m (the two chords at node m lie in different
halves): elsewhere the change is of the order of the curvature's variation times Δs³.
The tie's tangential force therefore acts on node m alone, as the slip row below says;
a quadrature of higher order would spread it over the nodes of its stencil, which the
gauge does not carry.  The price is the order: the polygon's halves are those of the
meridian to O(Δs²) (the ring's position in an asymmetric state converges at second
order, docs/ring.md); at a mirror-symmetric state both are exact.  On equal chords the
pinned row holds when a = 0, so the pinned ring on equal chords is the paper's
equal-chord scheme with its ring on the middle node in every state.

For pinned and area the position is a constraint with its own multiplier μ
(``ring_slip``).  The Lagrangian is L = E + σA + pV − F(ρ_m − r) − μ(P − P_0), and its
stationarity in the position of the ring along the membrane (node m moved along its
tangent t_m, the shape fixed) is the *slip row*

.. math::  -F\,t_\rho(m) - \mu\,\partial P/\partial\tau_m = 0,

the tangential balance of the ring: where the meridian is tilted at the ring, the radial
ring force has a component along the membrane, which a fluid membrane cannot carry
locally and which the tie to its position transmits.  μ enters the normal velocity with
the field φ_P = (n·∂P/∂x)/W (W the area of a node: 2πρ g w inside, the polar cap π(g/2)²
at a pole), so the multiplier fields of F and μ are the normal parts of the exact
gradients of the discrete constraints, and the dynamics stays a gradient flow of L with
the positive mobility 1/W.  At a mirror-symmetric state t_ρ(m) = 0, μ = 0 and a = 0, so
the symmetric states of the three models are one and the same; the models differ in the
mirror-antisymmetric perturbations (their linearisation is where μ and a enter) and in
the asymmetric states.

The sliding ring moves along the membrane with the mobility 1/ζ, ζ = 2π r (a drag of the
membrane's viscosity over a width R0): ζ τ̇_m = F t_ρ(m) (:data:`SLIDING_DRAG`).  The
steady equations use the row t_ρ(m) = 0 (the same solutions where F ≠ 0, and regular at
F = 0); the time-accurate steps and the linear stability use the dynamic row, and the
asymmetric branches the balance −F t_ρ(m) = 0 (:meth:`RingRows.balanced`), whose
solutions at F = 0 include the force-free shape with the ring off the equator.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from vesicle.errors import ParameterError, check_choice

#: the ring's models (module docstring)
MODELS = ("pinned", "area", "sliding")

#: the default model: the paper's equal-chord scheme with the ring on the middle node
DEFAULT = "pinned"

#: the unknown that moves node N/2 along the meridian (the gauge's grading amplitude a)
SHIFT = "ring_shift"

#: the multiplier of the position constraint (pinned, area): the tie's tangential force
SLIP = "ring_slip"

#: the ring-model unknowns, all odd under the mirror z → −z
ODD = (SHIFT, SLIP)

#: nodes around the ring over which a slip row depends on the contour (two stencils)
SLIP_BAND = 4

#: step, relative to the shortest chord, of the differences of the tie's derivative on
#: the adaptive gauge, whose gauge gradient is itself differenced (an inner step of 1e-7)
TIE_NESTED_STEP = 1e-5

#: step in the grading a of the differences of the tie's derivative
TIE_SHIFT_STEP = 1e-6


def check_model(value: object, name: str = "ring_model") -> str:
    """The ring model ``value``, or a :class:`ParameterError` naming ``name`` and the
    choices."""
    return check_choice(name, value, MODELS)


def unknowns(model: str) -> tuple[str, ...]:
    """The unknowns a model adds to the ring force: the grading a, and μ unless sliding."""
    return (SHIFT,) if model == "sliding" else (SHIFT, SLIP)


def ring_node(n: int) -> int:
    """The node that carries the ring, N/2."""
    return n // 2


# ----------------------------------------------------------------------------------------
# the gauge's grading
# ----------------------------------------------------------------------------------------
@lru_cache(maxsize=16)
def _cos(n: int) -> np.ndarray:
    out = np.cos(math.pi * (np.arange(n) + 0.5) / n)
    out.flags.writeable = False
    return out


def grading(n: int, a: float) -> np.ndarray:
    """The factor exp(−aπ cos(π(j + ½)/N)) of the monitor on each chord j: the chords
    scale as exp(+aπ cos), so a > 0 lengthens the lower half and moves node N/2 up.  The
    factor is smooth in the node index and even about each pole (cos(π(j + ½)/N) is the
    mirror image of −cos(π(N − j − ½)/N)), so the stencils keep their order; a → −a is
    the mirror."""
    return np.exp(-a * math.pi * _cos(n))


def grading_derivative(n: int, a: float) -> np.ndarray:
    """d(grading)/da on each chord."""
    c = _cos(n)
    return -math.pi * c * np.exp(-a * math.pi * c)


# ----------------------------------------------------------------------------------------
# the position rows and their exact gradients
# ----------------------------------------------------------------------------------------
@lru_cache(maxsize=16)
def _signs(n: int, m: int) -> np.ndarray:
    """+1 on the chords below node m, −1 above."""
    out = np.where(np.arange(n) < m, 1.0, -1.0)
    out.flags.writeable = False
    return out


@lru_cache(maxsize=16)
def _ring_stencils(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The rows of the first-derivative stencils (odd, even) at the ring's node."""
    from vesicle.model.operators import stencils

    ops, m = stencils(n), ring_node(n)
    out = tuple(np.asarray(d.getrow(m).todense()).ravel() for d in (ops.d1o, ops.d1e))
    for a in out:
        a.flags.writeable = False
    return out


def _chords(geo):
    """Chord lengths c_j and unit chord vectors (d_ρ, d_z) of a contour (or a batch)."""
    return _chords_of(geo.rho, geo.z)


def _chords_of(rho, z):
    """:func:`_chords` of node coordinates."""
    dr = np.diff(rho, axis=-1)
    dz = np.diff(z, axis=-1)
    c = np.hypot(dr, dz)
    return c, dr / c, dz / c


def _chord_gradient(coef, d_r, d_z):
    """(∂/∂ρ, ∂/∂z) of Σ_j coef_j c_j: ∂c_j/∂x_j = −d_j, ∂c_j/∂x_{j+1} = +d_j."""
    shape = (*d_r.shape[:-1], d_r.shape[-1] + 1)
    gr = np.zeros(shape)
    gz = np.zeros(shape)
    gr[..., :-1] -= coef * d_r
    gr[..., 1:] += coef * d_r
    gz[..., :-1] -= coef * d_z
    gz[..., 1:] += coef * d_z
    return gr, gz


def position(geo, model: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(value, ∂/∂ρ, ∂/∂z) of the position row of ``model`` (module docstring), exact for
    its discrete definition; ``geo`` may hold a batch of contours (rows)."""
    n = geo.n
    m = ring_node(n)
    if model == "sliding":
        d1o, d1e = _ring_stencils(n)
        a, b, g = geo.rho_u[..., m], geo.z_u[..., m], geo.g[..., m]
        g3 = g**3
        coef_r, coef_z = np.asarray(b * b / g3), np.asarray(-a * b / g3)
        gr = coef_r[..., None] * d1o if coef_r.ndim else coef_r * d1o
        gz = coef_z[..., None] * d1e if coef_z.ndim else coef_z * d1e
        return (
            a / g,
            np.broadcast_to(gr, geo.rho.shape).copy(),
            np.broadcast_to(gz, geo.z.shape).copy(),
        )
    sign = _signs(n, m)
    c, d_r, d_z = _chords(geo)
    if model == "pinned":
        val = np.sum(sign * c, axis=-1)
        gr, gz = _chord_gradient(sign, d_r, d_z)
        return val, gr, gz
    # area: frustums π(ρ_j + ρ_{j+1}) c_j
    rsum = geo.rho[..., :-1] + geo.rho[..., 1:]
    val = math.pi * np.sum(sign * rsum * c, axis=-1)
    gr, gz = _chord_gradient(math.pi * sign * rsum, d_r, d_z)
    gr[..., :-1] += math.pi * sign * c
    gr[..., 1:] += math.pi * sign * c
    return val, gr, gz


def node_area(geo) -> np.ndarray:
    """W, the area a node represents: 2πρ g w inside, the polar cap π(g/2)² at a pole."""
    w = 2.0 * math.pi * geo.rho * geo.g * geo.ops.w
    w[..., 0] = math.pi * (0.5 * geo.g[..., 0]) ** 2
    w[..., -1] = math.pi * (0.5 * geo.g[..., -1]) ** 2
    return w


def position_field(geo, model: str) -> np.ndarray:
    """φ_P = (n·∂P/∂x)/W of the position constraint (the field of μ, ``ring_slip``)."""
    _, gr, gz = position(geo, model)
    n_r, n_z = geo.normal
    gr = gr.copy()
    gr[..., 0] = 0.0  # ρ is not an unknown at a pole
    gr[..., -1] = 0.0
    return (gr * n_r + gz * n_z) / node_area(geo)


def ring_tangent(geo) -> np.ndarray:
    """t_ρ at the ring node: ∂ρ_m/∂τ_m, zero at a mirror-symmetric state."""
    return geo.tangent[0][..., ring_node(geo.n)]


def check_offset(model: str, offset: float) -> float:
    """The ring held off its model's position by ``offset`` (the target of the position
    row: arclength or area below minus above); only a position constraint can be held
    off."""
    offset = float(offset)
    if not math.isfinite(offset):
        raise ParameterError("ring_offset", offset, "must be finite")
    if offset and model == "sliding":
        raise ParameterError(
            "ring_offset", offset, "a sliding ring has no position constraint to hold off (0)"
        )
    return offset


#: the drag ζ/(2πr) of the sliding ring, in η R0 (module docstring)
SLIDING_DRAG = 1.0


def sliding_drag(r: float) -> float:
    """ζ = 2π r × :data:`SLIDING_DRAG`: force per unit velocity of the sliding ring."""
    return 2.0 * math.pi * float(r) * SLIDING_DRAG


# ----------------------------------------------------------------------------------------
# the ring model's rows of the steady and implicit systems
# ----------------------------------------------------------------------------------------
class RingRows:
    """The rows a ring model adds to :class:`vesicle.solvers.integrators.FastSystem` (module
    docstring): the gauge's grading, the exact tie (the slip row and the field of μ with
    the gauge's reaction) and, in time-accurate steps, the sliding ring's drag.

    The tie.  The Lagrangian's stationarity in the node positions along the meridian (the
    gauge's directions: the tangential component at each inner node, the gauge's W and
    the grading a) is a linear system for the multipliers of the gauge rows β and μ:

    .. math::  \\sum_i \\beta_i\\,t_k\\cdot\\partial G_i/\\partial x_k
               + \\mu\\,t_k\\cdot\\partial P/\\partial x_k = -F\\,t_\\rho(m)\\,\\delta_{km},
       \\qquad \\sum_i \\beta_i\\,\\partial G_i/\\partial W_j = 0,
       \\qquad \\sum_i \\beta_i\\,\\partial G_i/\\partial a = 0,

    whose solution is (β, μ) = F t_ρ(m) (β₁, μ₁).  So the slip row is
    −F t_ρ(m) − μ P_τ = 0 with P_τ = −1/μ₁ (≈ ∂P/∂τ_m: the position rows are sums over
    chords, whose sensitivity to the other nodes' tangential positions is of order Δs³),
    and μ's field is (n·∂P/∂x + n·Gᵀβ₁/μ₁)/W, the normal part of the tie's force with the
    gauge's reaction.  (β₁, μ₁) are computed once per state (a dense LU of the small
    system) and held fixed in the differences of the Jacobian, which is exact where
    μ = 0 (at a mirror-symmetric state); elsewhere :meth:`tie_derivative` adds μ × their
    derivative (the Jacobians of the whole space, :mod:`vesicle.filaments.ring.asymmetric`).
    """

    def __init__(self, problem, lay, time_accurate: bool = False):
        self.problem = problem
        self.lay = lay
        self.model = problem.ring_model
        self.tied = SLIP in lay.names
        self.sliding_dynamic = bool(time_accurate) and self.model == "sliding"
        #: a sliding ring's steady row as its tangential balance −F t_ρ(m) = 0 instead of
        #: t_ρ(m) = 0 (:meth:`balanced`)
        self.balance = False
        self._tie_cache: tuple | None = None
        gauge = problem.gauge
        from vesicle.numerics.jacobian import colour_groups

        n = lay.n
        fields = [(1, n - 1, 0), (0, n, lay.n_rho)]
        if lay.n_w:
            fields.append((0, n - 1, lay.off_w))
        self._gauge_groups = colour_groups(gauge.row_nodes(n), fields, gauge.band)
        # the tie's partial derivatives at fixed (β, μ₁): tangential rows of the inner
        # nodes, W rows of the chords, normal rows of all nodes
        tie_rows = np.concatenate((np.arange(1, n), np.arange(lay.n_w), np.arange(n + 1)))
        self._tie_groups = colour_groups(tie_rows, fields, SLIP_BAND + gauge.band)

    def grading(self, lam: dict) -> np.ndarray:
        return grading(self.lay.n, float(lam[SHIFT]))

    # --- the tie ------------------------------------------------------------------------
    def gauge_jacobian(self, y: np.ndarray) -> np.ndarray:
        """∂G/∂(x, W, a) of the gauge rows at y (dense, rows × state unknowns): exact on
        equal chords (:meth:`_equal_jacobian`), else by coloured central differences."""
        from vesicle.numerics.jacobian import banded_fd

        lay = self.lay
        n = lay.n
        gauge = self.problem.gauge
        if not gauge.adaptive:
            return self._equal_jacobian(y)
        rho, z, w, lam = lay.unpack(y)
        a = float(lam[SHIFT])
        grade = grading(n, a)
        k = lay.off_lam

        def rows(ys):
            rr = np.zeros((*ys.shape[:-1], n + 1))
            rr[..., 1:-1] = ys[..., : lay.n_rho]
            return gauge.rows(rr, ys[..., lay.n_rho : lay.off_w], ys[..., lay.off_w : k], grade)

        ys = y[:k]
        g0 = rows(ys)
        chord_min = float(np.min(np.hypot(np.diff(rho), np.diff(z))))
        eps = 1e-7 * chord_min
        r, c, v = banded_fd(rows, ys, g0, self._gauge_groups, eps=eps, batched=True)
        out = np.zeros((g0.size, k + 1))
        np.add.at(out, (r, c), v)
        step = 1e-7
        out[:, k] = (
            gauge.rows(rho, z, w, grading(n, a + step))
            - gauge.rows(rho, z, w, grading(n, a - step))
        ) / (2.0 * step)
        return out

    def _equal_jacobian(self, y: np.ndarray) -> np.ndarray:
        """∂G/∂(x, a) of the equal-chord rows G_i = N (g_i c_i − g_{i−1} c_{i−1}) (c_j the
        chord from node j to node j + 1, g_j its grading), exact: ∂c_j/∂x_{j+1} =
        −∂c_j/∂x_j = d_j, the unit chord vector."""
        lay = self.lay
        n = lay.n
        rho, z, _, lam = lay.unpack(y)
        a = float(lam[SHIFT])
        grade, dgrade = grading(n, a), grading_derivative(n, a)
        c, d_r, d_z = _chords_of(rho, z)
        i = np.arange(1, n)  # row i − 1 is node i's
        out = np.zeros((n - 1, lay.off_lam + 1))
        up, lo = n * grade[i], n * grade[i - 1]  # chord i above node i, chord i − 1 below
        for node, c_r, c_z in (
            (i + 1, up * d_r[i], up * d_z[i]),
            (i, -up * d_r[i] - lo * d_r[i - 1], -up * d_z[i] - lo * d_z[i - 1]),
            (i - 1, lo * d_r[i - 1], lo * d_z[i - 1]),
        ):
            inner = (node >= 1) & (node <= n - 1)  # ρ is not an unknown at a pole
            out[i[inner] - 1, node[inner] - 1] = c_r[inner]
            out[i - 1, lay.n_rho + node] = c_z
        out[:, lay.off_lam] = n * (c[i] * dgrade[i] - c[i - 1] * dgrade[i - 1])
        return out

    def gauge_gradient(self, ys: np.ndarray, beta: np.ndarray) -> np.ndarray:
        """∇(β·G), the gradient of the gauge rows weighted by β, in the state unknowns
        ys = (ρ_1..ρ_{N−1}, z_0..z_N, W, a) of a batch of states (rows): exact on equal
        chords, where β·G = Σ_j N g_j (β_j − β_{j+1}) c_j is a weighted sum of chords (β_0 =
        β_N = 0; :func:`_chord_gradient`), else Gᵀβ of :meth:`gauge_jacobian`."""
        lay = self.lay
        n = lay.n
        ys = np.atleast_2d(ys)
        k = lay.off_lam
        if self.problem.gauge.adaptive:
            out = np.empty(ys.shape)
            y = np.zeros(lay.size)
            for j, row in enumerate(ys):
                y[:k] = row[:k]
                y[k + lay.names.index(SHIFT)] = row[k]
                out[j] = self.gauge_jacobian(y).T @ beta
            return out
        rho = np.zeros((ys.shape[0], n + 1))
        rho[:, 1:-1] = ys[:, : lay.n_rho]
        z = ys[:, lay.n_rho : lay.off_w]
        cosine = _cos(n)
        grade = np.exp(-np.multiply.outer(ys[:, k], math.pi * cosine))
        c, d_r, d_z = _chords_of(rho, z)
        b = np.zeros(n + 1)
        b[1:n] = beta
        diff = b[:-1] - b[1:]
        gr, gz = _chord_gradient(n * grade * diff, d_r, d_z)
        ga = np.sum(-math.pi * n * cosine * grade * diff * c, axis=-1)
        return np.concatenate((gr[:, 1:-1], gz, ga[:, None]), axis=-1)

    def _solve(self, y: np.ndarray, geo) -> dict:
        """The tie's linear system at y (class docstring) and its solution: the gauge
        Jacobian, the LU of the matrix, β, μ₁, and (c_n, P_τ); cached."""
        key = y[: self.lay.off_lam + self.lay.m].tobytes()
        if self._tie_cache is not None and self._tie_cache[0] == key:
            return self._tie_cache[1]
        import scipy.linalg as sla

        lay = self.lay
        n = lay.n
        m = ring_node(n)
        jg = self.gauge_jacobian(y)  # gauge rows × (ρ_1..ρ_{N-1}, z_0..z_N, W, a)
        t_r, t_z = geo.tangent
        n_r, n_z = geo.normal
        inner = np.arange(1, n)
        _, gr, gz = position(geo, self.model)
        grad_p = np.concatenate((gr[1:-1], gz, np.zeros(lay.n_w + 1)))
        # the tangential components at the inner nodes, then the W and a components, of
        # the gauge rows' gradients and of P's
        both = np.vstack((jg, grad_p[None, :]))
        tangential = t_r[inner] * both[:, : lay.n_rho] + t_z[inner] * both[:, lay.n_rho + inner]
        mat = np.vstack((tangential.T, both[:, lay.off_w :].T))
        lu = sla.lu_factor(mat)
        rhs = np.zeros(mat.shape[0])
        rhs[m - 1] = -1.0
        sol = sla.lu_solve(lu, rhs)
        beta, mu1 = sol[:-1], float(sol[-1])
        react = jg.T @ beta  # node-space gauge reaction per unit (F t_ρ)
        normal = react[lay.n_rho : lay.off_w] * n_z
        normal[1:-1] += react[: lay.n_rho] * n_r[1:-1]
        c_n = normal / (mu1 * node_area(geo))
        out = {"jg": jg, "lu": lu, "beta": beta, "mu1": mu1, "tie": (c_n, -1.0 / mu1)}
        self._tie_cache = (key, out)
        return out

    def tie(self, y: np.ndarray, geo):
        """(c_n, P_τ) of the state y: the gauge's reaction per unit μ on each node's
        normal over its area, and the slip row's −1/μ₁ (class docstring); cached."""
        return self._solve(y, geo)["tie"]

    def tie_derivative(self, y: np.ndarray, eps: float) -> np.ndarray:
        r"""The Jacobian entries :meth:`entries` leaves out where μ ≠ 0: μ times the
        derivative of the tie with respect to the state unknowns, c_n's in the normal rows
        and, in the slip row, P_τ's beyond its local part (node m alone, which
        :meth:`entries` has); dense.

        The tie solves M(y) s = −e_m for s = (β, μ₁), M s = T(y) ∇Λ(y) with Λ = β·G +
        μ₁ P at fixed s and T the tangential, W and a components (class docstring).  So
        ds/dy = −M⁻¹ ∂(T ∇Λ)/∂y|_s, and c_n = N(y)(Gᵀβ)/(μ₁ W(y)) (N the normal
        components, W the node areas) has dc_n/dy = ∂c_n/∂y|_s + N Gᵀ(dβ/dy)/(μ₁ W) −
        c_n (dμ₁/dy)/μ₁, dP_τ/dy = (dμ₁/dy)/μ₁².  Both partial derivatives at fixed s are
        local in the nodes: they are taken by coloured central differences of step
        ``eps`` (of exact gradients on equal chords, :meth:`gauge_gradient`; on the
        adaptive gauge of its differenced one, with the step of nested differences) over
        the nodes and W, and apart in the grading a, whose row of ∂(T∇Λ)/∂y is the column
        a of the symmetric ∇²(β·G) (P does not depend on a).  One solve with M's LU for
        all the columns."""
        import scipy.linalg as sla

        from vesicle.model.geometry import Geometry
        from vesicle.numerics.jacobian import banded_fd

        lay = self.lay
        n = lay.n
        names = lay.names
        lam = lay.unpack(y)[3]
        mu = float(lam[SLIP])
        out = np.zeros((lay.size, lay.size))
        if not (self.tied and mu):
            return out
        k = lay.off_lam
        i_shift = k + names.index(SHIFT)
        cols = np.array([*range(k), i_shift])
        rho, z, _, _ = lay.unpack(y)
        geo = Geometry(rho, z)
        tie = self._solve(y, geo)
        beta, mu1, jg = tie["beta"], tie["mu1"], tie["jg"]
        c_n = tie["tie"][0]
        ys = y[cols]
        model = self.model
        n_rho, off_w = lay.n_rho, lay.off_w

        def partial(ysb):
            """(T ∇Λ without its a row, c_n) at fixed s, for a batch of states."""
            rr = np.zeros((ysb.shape[0], n + 1))
            rr[:, 1:-1] = ysb[:, :n_rho]
            zz = ysb[:, n_rho:off_w]
            g = Geometry(rr, zz)
            gl = self.gauge_gradient(ysb, beta)
            _, pr, pz = position(g, model)
            t_r, t_z = g.tangent
            n_r, n_z = g.normal
            top = t_r[:, 1:-1] * (gl[:, :n_rho] + mu1 * pr[:, 1:-1])
            gl_z = gl[:, n_rho:off_w]
            top += t_z[:, 1:-1] * (gl_z[:, 1:-1] + mu1 * pz[:, 1:-1])
            normal = gl_z * n_z
            normal[:, 1:-1] += gl[:, :n_rho] * n_r[:, 1:-1]
            return np.concatenate((top, gl[:, off_w:k], normal / (mu1 * node_area(g))), axis=-1)

        step = eps
        if self.problem.gauge.adaptive:  # differences of a differenced gradient
            step = max(eps, TIE_NESTED_STEP * float(np.min(geo.chords)))
        f0 = partial(ys[None, :])[0]
        r, c, v = banded_fd(partial, ys, f0, self._tie_groups, eps=step, batched=True)
        jac = np.zeros((f0.size, ys.size))
        np.add.at(jac, (r, c), v)
        h = TIE_SHIFT_STEP
        ya = np.repeat(ys[None, :], 2, axis=0)
        ya[0, -1] += h
        ya[1, -1] -= h
        jac[:, -1] = (partial(ya[:1])[0] - partial(ya[1:])[0]) / (2.0 * h)
        gla = self.gauge_gradient(ya, beta)
        n_top = n - 1 + lay.n_w
        d_top = np.vstack((jac[:n_top], (gla[0] - gla[1])[None, :] / (2.0 * h)))
        ds = -sla.lu_solve(tie["lu"], d_top)  # (β, μ₁) by state unknown
        d_beta, d_mu1 = ds[:-1], ds[-1]
        react = jg.T @ d_beta
        n_r, n_z = geo.normal
        normal = react[n_rho:off_w] * n_z[:, None]
        normal[1:-1] += react[:n_rho] * n_r[1:-1, None]
        d_cn = jac[n_top:] + normal / (mu1 * node_area(geo))[:, None]
        d_cn -= np.outer(c_n, d_mu1) / mu1
        out[np.ix_(np.arange(n + 1), cols)] = -mu * d_cn  # the normal rows are −v_n
        row_slip = lay.n_local + names.index(SLIP)
        out[row_slip, cols] = -mu * d_mu1 / mu1**2
        local = self._local_slip_gradient(geo)
        out[row_slip, : local.size] += mu * local
        return out

    def _local_slip_gradient(self, geo) -> np.ndarray:
        """∂(∂P/∂τ_m)/∂(state unknowns) of the position row's derivative when node m moves
        alone along its tangent, by central differences over the nodes m ± 4 it depends
        on: the part of the slip row's derivative that is local (the gauge's share of
        P_τ, of the order of the position row's sensitivity to the other nodes' tangential
        positions, is held fixed)."""
        from vesicle.model.geometry import Geometry

        lay = self.lay
        n = lay.n
        m = ring_node(n)
        nodes = np.arange(max(m - SLIP_BAND, 1), min(m + SLIP_BAND, n - 1) + 1)
        k = nodes.size
        eps = 1e-6 * float(np.min(geo.chords))
        rho = np.repeat(geo.rho[None, :], 4 * k, axis=0)
        z = np.repeat(geo.z[None, :], 4 * k, axis=0)
        i = np.arange(k)
        rho[i, nodes] += eps
        rho[k + i, nodes] -= eps
        z[2 * k + i, nodes] += eps
        z[3 * k + i, nodes] -= eps
        batch = Geometry(rho, z)
        _, gr, gz = position(batch, self.model)
        t_r, t_z = batch.tangent
        d = gr[:, m] * t_r[:, m] + gz[:, m] * t_z[:, m]
        out = np.zeros(lay.n_rho + lay.n_z)
        out[nodes - 1] = (d[:k] - d[k : 2 * k]) / (2.0 * eps)
        out[lay.n_rho + nodes] = (d[2 * k : 3 * k] - d[3 * k :]) / (2.0 * eps)
        return out

    # --- rows ---------------------------------------------------------------------------
    def normal_extra(self, lam: dict, tie) -> float | np.ndarray:
        """μ times the gauge's share of μ's field (added to v_n)."""
        return lam[SLIP] * tie[0] if self.tied else 0.0

    def slip(self, geo, lam: dict, tie) -> float:
        """The slip row −F t_ρ(m) − μ P_τ (``tie`` is not needed where μ = 0)."""
        held = lam[SLIP] * tie[1] if lam[SLIP] else 0.0
        return float(-lam["ring_force"] * ring_tangent(geo) - held)

    def sliding_row(self, y, y_old, inv_dt, geo, lam) -> float:
        """The time-accurate row of a sliding ring: ζ (τ̇_m − λ_d t_z) − F t_ρ(m), τ̇_m the
        velocity of the ring's node along its tangent and λ_d t_z the part of it that is
        the rigid drift of the vesicle (a translation does not slide the ring)."""
        lay = self.lay
        m = ring_node(lay.n)
        rho, z, _, _ = lay.unpack(y)
        rho_o, z_o, _, _ = lay.unpack(y_old)
        t_r, t_z = geo.tangent
        drag = sliding_drag(self.problem.ring)
        move = (rho[m] - rho_o[m]) * t_r[m] + (z[m] - z_o[m]) * t_z[m]
        drift = lam.get("drift", 0.0) * t_z[m]
        return drag * (inv_dt * move - drift) - lam["ring_force"] * t_r[m]

    def balanced(self) -> None:
        """Make a sliding ring's steady row its tangential balance −F t_ρ(m) = 0, the
        stationarity of L in the ring's position (module docstring).  Its solutions are
        those of t_ρ(m) = 0 and, where F = 0, the force-free shape with the ring on any
        of its parallels: the two families cross where the force of a symmetric branch
        vanishes, and there the row's derivative vanishes, so that the crossing is a
        singular point of the steady equations with an antisymmetric null vector (the
        asymmetric branches of a sliding ring, :mod:`vesicle.filaments.ring.asymmetric`)."""
        if self.model != "sliding" or self.sliding_dynamic:
            raise ValueError("the balance row is a sliding ring's steady row")
        self.balance = True

    @property
    def own_shift_row(self) -> bool:
        """Whether the row of ``ring_shift`` is the ring's (dynamic or balance) rather
        than the position row of :func:`vesicle.model.dynamics.constraint_values`."""
        return self.sliding_dynamic or self.balance

    def values(self, vals: dict, y, y_old, inv_dt, geo, lam) -> None:
        """The ring model's rows in ``vals`` (by multiplier name)."""
        if self.tied:
            vals[SLIP] = self.slip(geo, lam, self.tie(y, geo) if lam[SLIP] else None)
        if self.sliding_dynamic:
            vals[SHIFT] = self.sliding_row(y, y_old, inv_dt, geo, lam)
        elif self.balance:
            vals[SHIFT] = -float(lam["ring_force"] * ring_tangent(geo))

    def entries(self, y, geo, lam, inv_dt):
        """Jacobian entries (rows, cols, values) of the ring model beyond the local
        differences, the fields and the geometric constraint rows: the gauge rows' column
        of a, the gauge's share of μ's column, and the slip or sliding row."""
        lay = self.lay
        names = lay.names
        n = lay.n
        m = ring_node(n)
        rho, z, w, _ = lay.unpack(y)
        a = float(lam[SHIFT])
        step = 1e-7
        gauge = self.problem.gauge
        col = (
            gauge.rows(rho, z, w, grading(n, a + step))
            - gauge.rows(rho, z, w, grading(n, a - step))
        ) / (2.0 * step)
        nz = np.nonzero(col)[0]
        i_shift = lay.off_lam + names.index(SHIFT)
        yield n + 1 + nz, np.full(nz.size, i_shift), col[nz]
        i_force = lay.off_lam + names.index("ring_force")
        _, tr, tz = position(geo, "sliding")  # ∂t_ρ(m)/∂x
        grad_t = np.concatenate((tr[1:-1], tz))
        if self.tied:
            c_n, ptau = self.tie(y, geo)
            i_slip = lay.off_lam + names.index(SLIP)
            nz = np.nonzero(c_n)[0]
            yield nz, np.full(nz.size, i_slip), -c_n[nz]
            row = lay.n_local + names.index(SLIP)
            gx = -lam["ring_force"] * grad_t
            if lam[SLIP]:
                gx = gx - lam[SLIP] * self._local_slip_gradient(geo)
            nzx = np.nonzero(gx)[0]
            yield (
                np.full(nzx.size + 2, row),
                np.concatenate((nzx, [i_force, i_slip])),
                np.concatenate((gx[nzx], [-float(ring_tangent(geo)), -ptau])),
            )
        elif self.balance:
            row = lay.n_local + names.index(SHIFT)
            gx = -lam["ring_force"] * grad_t
            nzx = np.nonzero(gx)[0]
            yield (
                np.full(nzx.size + 1, row),
                np.concatenate((nzx, [i_force])),
                np.concatenate((gx[nzx], [-float(ring_tangent(geo))])),
            )
        elif self.sliding_dynamic:
            row = lay.n_local + names.index(SHIFT)
            t_r, t_z = geo.tangent
            drag = sliding_drag(self.problem.ring)
            gx = -lam["ring_force"] * grad_t
            gx[m - 1] += inv_dt * drag * t_r[m]
            gx[lay.n_rho + m] += inv_dt * drag * t_z[m]
            nzx = np.nonzero(gx)[0]
            i_drift = lay.off_lam + names.index("drift")
            yield (
                np.full(nzx.size + 2, row),
                np.concatenate((nzx, [i_force, i_drift])),
                np.concatenate((gx[nzx], [-float(ring_tangent(geo)), -drag * float(t_z[m])])),
            )
