"""The purely dissipative membrane dynamics of Sec. 2 (Eqs. 4-6, 10, 11) and the problem
it is solved for: constraint mode, targets and filaments.

In the units of :mod:`vesicle.model.units` (κ = η = R0 = 1) the normal velocity of Eq. 4 is

    v_n = Δ̃H + ½ H (C1 − C2)² + 2 c0 C1 C2 − ½ c0² H − σ H − p  [+ filament loads]

The first three terms are η v_c of Eq. 5.  The term −½ c0² H is the part of the exact
variational derivative of Eq. 1 that Eq. 5 leaves out; it is a shift of the tension, so
with the area fixed it changes nothing but the reported σ, which is therefore the σ of
Eq. 1 (the paper's Eq.-5 tension is σ + c0²/2).

The multipliers (σ, p, filament forces and one that pins the centre, (z_0 + z_N)/2 = 0)
enter v_n linearly: v_n = v_c + Σ_k λ_k φ_k with φ_σ = −H, φ_p = −1 and the filament
loads of :func:`rod_load` and :func:`ring_load`.  The centre is pinned by one of two
multipliers (:data:`CENTRE`):

``drift``
    a rigid drift velocity along z, φ = n_z: the paper's explicit scheme, every free or
    ring-held vesicle and the impurity integrator.  At a steady state it is a uniform body
    force, O(Δs⁴) where nothing is singular.
``pole_imbalance``
    in the steady (Newton, continuation and stability) system of a rod, half the
    difference of the two pole forces, φ = (−1 at pole 0, +1 at pole N) × the rod load:
    the poles are pushed with F − d and F + d.  The discrete point load is spread over
    the polar chord (:func:`rod_load`) and its effective force depends on the cap it
    loads, so the net force on a mirror-asymmetric state (a tube tip at one pole, a wide
    bulb at the other) is not exactly zero.  A drift would balance it by a body force
    over the whole surface, which bends the axial first integral along the meridian
    (v = 0.7, ℓ = 6, one tube: drift 0.11 and 0.068 at N = 120 and 240, the axial force
    spread 8.6e-3 and 5.3e-3 and σ converging at first order); the imbalance balances it
    at the poles, where the error sits (spread 5.7e-4, 1.0e-4, 3.5e-5 at N = 120, 240,
    480; σ at order 2.8).  On a mirror-symmetric state both vanish.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from vesicle.errors import ParameterError, check_finite, check_range
from vesicle.model import ring_models
from vesicle.model.gauge import DEFAULT as DEFAULT_GAUGE
from vesicle.model.gauge import POINT_LOAD as POINT_LOAD_GAUGE
from vesicle.model.gauge import RING as RING_GAUGE
from vesicle.model.gauge import Gauge
from vesicle.model.geometry import Geometry
from vesicle.model.operators import cumulative_integral
from vesicle.model.units import AREA_SPHERE, VOLUME_SPHERE

#: the multipliers that pin the centre (module docstring); odd under the mirror z → −z
CENTRE = ("drift", "pole_imbalance")

#: every unknown multiplier that is odd under the mirror z → −z: the centring and the ring
#: model's position unknowns (:mod:`vesicle.model.ring_models`)
ODD_MULTIPLIERS = CENTRE + ring_models.ODD

#: constraint modes: which of σ and p are multipliers
MODES = ("area_volume", "area_pressure", "tension_pressure")


@dataclass(frozen=True)
class Problem:
    """What is being solved.

    Parameters
    ----------
    mode : ``"area_volume"`` (σ and p are multipliers, A = 4π and v fixed),
        ``"area_pressure"`` (σ a multiplier, A = 4π at the given pressure) or
        ``"tension_pressure"`` (σ and p given).
    v : reduced volume for ``area_volume``, in (0, 1].
    pressure : p = P R0³/κ, given in the modes that do not fix the volume.
    tension : σ R0²/κ, given in ``tension_pressure``.
    c0 : spontaneous curvature C0 R0.
    rod : rod length ℓ (pole separation held at ℓ by forces that only push), or None.
    ring : ring radius r, or None.
    ring_model : how the ring holds the membrane (:mod:`vesicle.model.ring_models`):
        ``"pinned"`` (at mid-arclength, the default), ``"area"`` (on the parallel that
        halves the area) or ``"sliding"`` (on the parallel the energy prefers).
    ring_offset : the ring held off its model's position: the target of the position row
        (arclength, or area, below the ring minus above; 0 for the model itself).
    gauge : the node placement of the fast, ring and impurity solvers
        (:class:`vesicle.model.gauge.Gauge`); by default the adaptive gauge, graded toward the
        poles when a rod loads them (:data:`vesicle.model.gauge.POINT_LOAD`), and equal chords
        with a ring (:data:`vesicle.model.gauge.RING`).
    """

    mode: str = "area_volume"
    v: float | None = None
    pressure: float = 0.0
    tension: float = 0.0
    c0: float = 0.0
    rod: float | None = None
    ring: float | None = None
    area: float = field(default=AREA_SPHERE)
    gauge: Gauge | None = None
    ring_model: str = ring_models.DEFAULT
    ring_offset: float = 0.0

    def __post_init__(self):
        if self.mode not in MODES:
            raise ParameterError("mode", self.mode, f"must be one of {', '.join(MODES)}")
        if self.mode == "area_volume":
            if self.v is None:
                raise ParameterError("v", None, "mode area_volume needs v in (0, 1]")
            check_range("v", self.v, 0.0, 1.0, lo_open=True)
        check_finite("pressure", self.pressure)
        check_finite("tension", self.tension)
        check_range("c0", self.c0, -50.0, 50.0)
        if self.rod is not None:
            check_range("ell", self.rod, 0.0, 100.0, lo_open=True)
        if self.ring is not None:
            check_range("r", self.ring, 0.0, math.sqrt(2.0), lo_open=True)
        if self.gauge is None:
            default = DEFAULT_GAUGE
            if self.rod is not None:
                default = POINT_LOAD_GAUGE
            elif self.ring is not None:
                default = RING_GAUGE
            object.__setattr__(self, "gauge", default)
        if not isinstance(self.gauge, Gauge):
            raise ParameterError("gauge", self.gauge, "must be a vesicle.model.gauge.Gauge")
        if self.rod is not None and self.ring is not None:
            raise ParameterError("rod", self.rod, "a rod and a ring cannot be combined")
        ring_models.check_model(self.ring_model)
        object.__setattr__(
            self, "ring_offset", ring_models.check_offset(self.ring_model, self.ring_offset)
        )

    @property
    def volume(self) -> float | None:
        return None if self.v is None else self.v * VOLUME_SPHERE

    def multipliers(self, explicit: bool = False) -> tuple[str, ...]:
        """Names of the unknown multipliers, in order; the last pins the centre
        (:data:`CENTRE`): ``pole_imbalance`` in the steady system of a rod, ``drift`` in
        the ``explicit`` scheme and everywhere else.  A ring adds its force and, but in
        the ``explicit`` scheme (whose Eq. 10 keeps the ring's node at mid-arclength),
        its model's unknowns (:func:`vesicle.model.ring_models.unknowns`)."""
        names = []
        if self.mode in ("area_volume", "area_pressure"):
            names.append("sigma")
        if self.mode == "area_volume":
            names.append("pressure")
        if self.rod is not None:
            names.append("rod_force")
        if self.ring is not None:
            names.append("ring_force")
            if not explicit:
                names.extend(ring_models.unknowns(self.ring_model))
        names.append("pole_imbalance" if self.rod is not None and not explicit else "drift")
        return tuple(names)


def bending_velocity(geo: Geometry, c0: float = 0.0) -> np.ndarray:
    """η v_c of Eq. 5 plus the −½c0²H tension shift: Δ̃H + ½H(C1−C2)² + 2c0 C1C2 − ½c0²H."""
    h = geo.h
    vc = geo.laplace_beltrami(h) + 0.5 * h * (geo.c1 - geo.c2) ** 2
    if c0 != 0.0:
        vc = vc + 2.0 * c0 * geo.gaussian - 0.5 * c0**2 * h
    return vc


def rod_load(geo: Geometry) -> np.ndarray:
    """Normal velocity per unit force F of a point force pushing each pole outward.

    F δ0(s) with δ0 = δ/√g (Eq. 12) loads the pole node through the area π(Δs/2)² of the
    polar cap that the node represents.
    """
    load = np.zeros_like(geo.rho)
    load[..., 0] = 1.0 / (math.pi * (0.5 * geo.g[..., 0]) ** 2)
    load[..., -1] = 1.0 / (math.pi * (0.5 * geo.g[..., -1]) ** 2)
    return load


def rod_imbalance_load(geo: Geometry) -> np.ndarray:
    """Normal velocity per unit force d of pushing pole N harder and pole 0 less hard
    (F + d and F − d): :func:`rod_load` with its sign flipped at pole 0.  The field of
    the ``pole_imbalance`` multiplier and of the explicit scheme's asymmetric start."""
    load = rod_load(geo)
    load[..., 0] = -load[..., 0]
    return load


def ring_load(geo: Geometry) -> np.ndarray:
    """Normal velocity per unit total radial force F of a ring on the node N/2.

    The ring pushes with F/(2πr) per unit length along its circle, δ(s) in arclength:
    on the grid 1/Δs at the node, projected on the normal (n_ρ): the normal part of
    ∂ρ_{N/2}/∂x over the node's area 2πρΔs (:mod:`vesicle.model.ring_models`).
    """
    m = geo.n // 2
    load = np.zeros_like(geo.rho)
    load[..., m] = geo.normal[0][..., m] / (2.0 * math.pi * geo.rho[..., m] * geo.g[..., m])
    return load


def multiplier_fields(
    geo: Geometry, problem: Problem, explicit: bool = False
) -> dict[str, np.ndarray]:
    """φ_k of every multiplier (:meth:`Problem.multipliers`): v_n = v_c + Σ λ_k φ_k."""
    out = {}
    for name in problem.multipliers(explicit):
        if name == "sigma":
            out[name] = -geo.h
        elif name == "pressure":
            out[name] = -np.ones_like(geo.rho)
        elif name == "rod_force":
            out[name] = rod_load(geo)
        elif name == "ring_force":
            out[name] = ring_load(geo)
        elif name == ring_models.SHIFT:
            out[name] = np.zeros_like(geo.rho)
        elif name == ring_models.SLIP:
            out[name] = ring_models.position_field(geo, problem.ring_model)
        elif name == "drift":
            out[name] = geo.normal[1]
        elif name == "pole_imbalance":
            out[name] = rod_imbalance_load(geo)
    return out


def fixed_fields(geo: Geometry, problem: Problem) -> np.ndarray:
    """The part of v_n that is given, not a multiplier: v_c − σH − p where given."""
    vn = bending_velocity(geo, problem.c0)
    if problem.mode == "tension_pressure":
        vn = vn - problem.tension * geo.h
    if problem.mode in ("tension_pressure", "area_pressure"):
        vn = vn - problem.pressure
    return vn


def tangential_velocity(geo: Geometry, vn: np.ndarray) -> np.ndarray:
    """v_t of Eq. 10, keeping s/L fixed at every node: −∫_0^s v_n C2 ds + (s/L)∫_0^L v_n C2 ds."""
    q = cumulative_integral(vn * geo.c2 * geo.g)
    s = geo.arclength
    return -q + (s / s[-1]) * q[-1]


def node_velocity(geo: Geometry, vn: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """ṙ = v_n n + v_t t of Eq. 11, as (ρ̇, ż); the poles move along the axis only."""
    vt = tangential_velocity(geo, vn)
    n_r, n_z = geo.normal
    t_r, t_z = geo.tangent
    rdot = vn * n_r + vt * t_r
    zdot = vn * n_z + vt * t_z
    rdot[0] = rdot[-1] = 0.0
    return rdot, zdot


def velocity_adjoint(geo: Geometry, grad: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """The field a with Σ_i grad_i · ṙ_i(w) = Σ_i a_i w_i for ṙ(w) of :func:`node_velocity`.

    The map w → ṙ is linear (normal motion plus the gauge velocity of Eq. 10), so the rate
    of change of any constraint under any normal velocity is one dot product with a.
    """
    gr, gz = grad
    gr = gr.copy()
    gr[0] = gr[-1] = 0.0
    n_r, n_z = geo.normal
    t_r, t_z = geo.tangent
    b = gr * t_r + gz * t_z  # weight of v_t at each node
    s = geo.arclength
    # v_t = −Q w + (s/L) Q_N w with (Q w)_i = ∫_0^i w C2 g du (cumulative trapezoid)
    coef = -b.copy()
    coef[-1] += float(b @ (s / s[-1]))
    # adjoint of the cumulative trapezoid, (Q f)_i = Σ_{j<i} (f_j + f_{j+1})/2:
    # (Qᵀ c)_0 = ½ Σ_{i>0} c_i and (Qᵀ c)_j = ½ c_j + Σ_{i>j} c_i for j ≥ 1
    tail = np.concatenate((np.cumsum(coef[::-1])[::-1][1:], [0.0]))
    qt = tail + 0.5 * coef
    qt[0] = 0.5 * tail[0]
    return gr * n_r + gz * n_z + qt * geo.c2 * geo.g


def constraint_values(geo: Geometry, problem: Problem, explicit: bool = False) -> dict[str, float]:
    """Value minus target of the constraint paired with each multiplier (the ring's slip
    row, an equation of the multipliers, is not a constraint: it is
    :class:`vesicle.model.ring_models.RingRows`')."""
    out = {}
    for name in problem.multipliers(explicit):
        if name == "sigma":
            out[name] = geo.area - problem.area
        elif name == "pressure":
            out[name] = geo.volume - problem.volume
        elif name == "rod_force":
            out[name] = geo.pole_distance - problem.rod
        elif name == "ring_force":
            out[name] = geo.rho[geo.n // 2] - problem.ring
        elif name == ring_models.SHIFT:
            val = ring_models.position(geo, problem.ring_model)[0]
            out[name] = float(val) - problem.ring_offset
        elif name in CENTRE:
            out[name] = 0.5 * (geo.z[0] + geo.z[-1])
    return out


def constraint_gradients(
    geo: Geometry, problem: Problem, explicit: bool = False
) -> dict[str, tuple]:
    """(∂C/∂ρ, ∂C/∂z) of every constraint, exact for the discrete definitions (zero for
    the ring's slip row, :class:`vesicle.model.ring_models.RingRows`)."""
    n = geo.n
    out = {}
    for name in problem.multipliers(explicit):
        gr = np.zeros(n + 1)
        gz = np.zeros(n + 1)
        if name == "sigma":
            gr, gz = geo.area_gradient()
        elif name == "pressure":
            gr, gz = geo.volume_gradient()
        elif name == "rod_force":
            gz[0], gz[-1] = -1.0, 1.0
        elif name == "ring_force":
            gr[n // 2] = 1.0
        elif name == ring_models.SHIFT:
            _, gr, gz = ring_models.position(geo, problem.ring_model)
        elif name in CENTRE:
            gz[0] = gz[-1] = 0.5
        out[name] = (gr, gz)
    return out
