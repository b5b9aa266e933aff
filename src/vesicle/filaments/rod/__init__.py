r"""A rigid rod inside the vesicle (Sec. 3): the poles pushed apart to a separation ℓ.

Protocol (the paper's)
    The rod pushes the two poles outward with equal point forces F δ0 (Eq. 12) until their
    separation z_N − z_0 reaches ℓ; a vesicle longer than the rod feels no force (f ≥ 0).
    In :class:`vesicle.model.dynamics.Problem` the separation is held by the multiplier
    ``rod_force`` (F in κ/R0); a rod shorter than the free vesicle is released (f = 0,
    the free shape).  Equilibria are found by pseudo-arclength continuation in ℓ
    (:mod:`vesicle.numerics.continuation`, the only code that steps a parameter) on
    :class:`_RodSystem`, a :class:`vesicle.filaments.system.FilamentSystem`.

Branches (:func:`symmetric_run`, :func:`one_tube_run`)
    The symmetric branch is followed on the mirror-symmetric states from just below the
    free pole distance (the rod pulling, :data:`PULL_START`) to the longest rod asked
    for, with the test functions :data:`TESTS` located; the one-tube branch is switched
    onto at the branch point (the zero of the antisymmetric growth rate) along the
    antisymmetric null vector.  :mod:`vesicle.filaments.rod.branches` writes both into the rod's
    branch file of a v, from which the grid datasets, the boundaries and the figures are
    read (:mod:`vesicle.filaments.special_points` defines the special points).

The force (all as f = F R0/(4πκ))
    ``force``
        the estimate that converges: ``force_energy`` where the rod pushes
        (``force_axial`` where that is not computed), exactly 0 where it is released
        (:func:`converging_force`).
    ``force_multiplier``
        the Lagrange multiplier, f = F/(4π).  It carries a bias from spreading the point
        force over the polar cap of the pole node that shrinks only slowly as the grading
        of the gauge refines that cap (+7 % at N = 120, +8 % at 480 at v = 0.7, ℓ = 4.6).
    ``force_eq15``
        Eq. 15 from the logarithmic divergence of H at the poles (Eq. 14),
        f = [H(ρ2) − H(ρ1)] / [2 log(ρ1/ρ2)], with ρ1, ρ2 the radii of the nodes
        (1, 2) next to each pole (:data:`EQ15_NODES`), averaged over the two poles; the
        same at any spontaneous curvature (:func:`eq15_force` says why).
    ``force_energy``
        f = 2 dG/dℓ (G in 8πκ) along the branch, from the branch's unit tangent
        t = (t_x, t_ℓ) at the state: [G(x + δ t_x) − G(x − δ t_x)]/(δ t_ℓ), δ =
        :data:`TANGENT_DELTA` (:func:`tangent_force_energy`; the tangent is the one the
        engine computes at every point, so this costs two energy evaluations).  G is the
        bending energy E at fixed area and volume, and E + pV/(8π) at fixed area and
        imposed pressure (:func:`free_energy`; the work of the rod goes into both).
    ``force_axial``
        the axial force carried by the membrane across any parallel, a first integral of
        the shape equation.  With ρ_s = cos ψ, z_s = sin ψ, the Euler–Lagrange equations of
        E + σA + pV (E of Eq. 1, spontaneous curvature C0) for an axisymmetric surface
        have the conserved quantity

        .. math::

            \frac{F}{2\pi} = \rho\Big[\kappa\big(\tfrac12 (H - C_0)(C_1 - C_2 - C_0)
                \sin\psi - \cos\psi\, \partial_s H\big) + \sigma \sin\psi
                + \tfrac12 P\rho\Big],

        the momentum conjugate to z of the Lagrangian in s (z is cyclic; the Hamiltonian
        vanishes because the length of the meridian is free).  σ is the multiplier of
        E + σA + pV, the σ that :mod:`vesicle.model.dynamics` reports; in the paper's Eq.-5
        tension σ′ = σ + C0²/2 the bracket reads ½H(C1 − C2) sin ψ + σ′ sin ψ and the
        spontaneous curvature adds −κC0 sin²ψ/ρ.  The quantity equals zero on a free
        vesicle and F between two poles loaded by ±F; near a pole it reduces to
        −ρ ∂_s H = F/(2πκ), the content of Eqs. 13–14 (the C0 terms vanish there as
        ρ² log ρ), and on a long tube of radius R at P = 0 (where σ + C0²/2 = 1/(2R²)) to
        the tether force 2πκ(1/R − C0).  It is evaluated on the smooth
        body of the vesicle (median over the nodes with ρ ≥ ρ_max/2), far from the singular
        poles (see ``docs/rod.md``).

Shape measures
    ``asymmetry``: the rms distance between node i and the mirror image of node N − i
    about the mid-plane z_m = (z_0 + z_N)/2, divided by ℓ (the gauge's node placement is
    mirror-symmetric, so a mirror-symmetric shape maps node i to node N − i and gives 0).
    ``centroid_offset``: (z̄ − z_m)/ℓ with z̄ the area centroid, signed (negative: the bulb
    sits at the bottom).

Morphology (:data:`MORPHOLOGIES`)
    A *neck* seen from a pole is the first run, scanning from the pole (nodes 3 on), of at
    least two consecutive nodes with C2 < −:data:`NECK_C2` (a concave meridian; a single
    node below is the kink of a badly resolved junction, e.g. where a tube's cap meets its
    wall).  It sits where C2 falls below −NECK_C2, linearly between the nodes, so that its
    radius and height vary continuously with the shape and converge with N.  The pole
    carries a *protrusion* when everything between the pole and that neck is thin, max ρ <
    :data:`TUBE_FRACTION` ρ_max, and long, axial extent ≥ :data:`TUBE_ASPECT` times the
    radius at the neck: a tube ending in a neck before the body.  (The waist of a free
    prolate at v = 0.7 is also concave, but the lobe before it is as wide as the vesicle;
    the conical tip that the point force raises on the bulb of a one-tube shape is concave
    at its foot, but about as long as it is wide.)  Then: ``free`` if the rod carries no
    force, ``elongated`` without protrusions, ``symmetric_protrusions`` with a tube at
    both poles and ``asymmetric_protrusion`` with one.  The morphology labels a state;
    the critical length ℓ_c is the special point ``ell_protrusion`` of the symmetric
    branch (:data:`PROTRUSION_CRITERION`).

One state (:func:`relax_rod`)
    The symmetric branch from the free shape to ℓ; for the asymmetric start, the one-tube
    branch switched onto at the branch point below ℓ, or, where there is none, a
    one-tube start (:func:`bulb_tube_start`: a bulb holding the volume joined smoothly to
    a capped tube of radius 2(1 − v^{2/3})/ℓ′, Sec. 3) solved at ℓ.  ``method="explicit"``
    instead runs the paper's explicit scheme, pushing the poles out in steps of
    :data:`EXPLICIT_RAMP` in ℓ and, for the asymmetric start, with pole forces
    (1 ± :data:`EXPLICIT_KICK`) F during that push; a start longer than the rod is first
    relaxed with free poles.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from vesicle.errors import ParameterError, check_choice, check_finite, check_range
from vesicle.filaments.system import FilamentSystem
from vesicle.model.dynamics import CENTRE, Problem
from vesicle.model.gauge import DEFAULT as DEFAULT_GAUGE
from vesicle.model.gauge import EQUAL as EQUAL_GAUGE
from vesicle.model.gauge import POINT_LOAD as POINT_LOAD_GAUGE
from vesicle.model.gauge import Gauge
from vesicle.model.geometry import Contour, Geometry
from vesicle.model.limits import check_rod_length
from vesicle.model.shapes import INIT_NAMES, check_n, initial_shape, resample
from vesicle.model.units import AREA_SPHERE, FORCE_UNIT
from vesicle.model.variables import attrs as variable_attrs
from vesicle.numerics.continuation import (
    CALLBACK_ERRORS,
    Point,
    Settings,
    SpecialPoint,
    continue_branch,
    null_vector,
    switch_branch,
)
from vesicle.numerics.threads import limited
from vesicle.solvers.integrators import DEFAULT_TOL, Result, explicit, fast, unsolved
from vesicle.solvers.sectors import linear_stability

__all__ = [
    "BRANCH_INITS",
    "EQ15_NODES",
    "MORPHOLOGIES",
    "ONE_TUBE_SOURCES",
    "PROTRUSION_CRITERION",
    "analyse",
    "asymmetry",
    "axial_force",
    "branch_force_energy",
    "bulb_tube_start",
    "centroid_offset",
    "classify",
    "eq15_force",
    "free_energy",
    "morphology_attrs",
    "one_tube_run",
    "protrusion_measure",
    "protrusions",
    "refine",
    "relax_rod",
    "rod_problem",
    "stability_record",
    "symmetric_run",
    "tangent_force_energy",
    "tube_measures",
]

#: morphology names, stored as their index (flag_values / flag_meanings)
MORPHOLOGIES = ("free", "elongated", "symmetric_protrusions", "asymmetric_protrusion")

#: the branches of the rod's grid datasets (``init``)
BRANCH_INITS = ("symmetric", "asymmetric")

#: nodes (counted from each pole) whose radii ρ1, ρ2 enter Eq. 15
EQ15_NODES = (1, 2)

#: a converged state whose force estimates disagree by more than this fraction of the force
#: is ``unresolved`` (:func:`resolution`): at N = 120 the axial first integral and
#: 2 dG/dℓ agree within 1e-2 up to v = 0.9 (median 2e-4) and the first integral varies
#: along the meridian by less than 1e-2 of the force; thin tubes at v ≥ 0.925 break both
RESOLUTION_TOL = 0.02

#: the arclength half-width δ of the central difference of G along the branch tangent
#: for 2 dG/dℓ (:func:`tangent_force_energy`)
TANGENT_DELTA = 1e-4
#: |dℓ/dσ| below which 2 dG/dℓ is not taken from the tangent (a fold of the branch in ℓ)
TANGENT_MIN = 1e-3

#: Newton iterations of a one-tube seed
SEED_MAX_STEPS = 400

#: neck criterion: C2 below −NECK_C2 (1/R0) on at least two consecutive nodes
NECK_C2 = 0.02
#: a protrusion is thinner than TUBE_FRACTION ρ_max up to its neck
TUBE_FRACTION = 0.75
#: ... and at least TUBE_ASPECT times as long (pole to neck, along z) as its radius there
TUBE_ASPECT = 1.5
#: a shape with asymmetry above this is on the asymmetric branch
ASYMMETRY_THRESHOLD = 1e-3

#: explicit scheme: ℓ increment per push stage, simulated time per stage, pole-force kick
EXPLICIT_RAMP = 0.05
EXPLICIT_STAGE_TIME = 2e-3
EXPLICIT_KICK = 0.1

#: where a one-tube seed is tried, relative to the requested rod length
_ONE_TUBE_SEED_OFFSETS = (0.0, -0.5, -1.0, 0.5)

#: where the state of an asymmetric point comes from (the values of ``one_tube_source``)
ONE_TUBE_SOURCES = ("symmetric_state", "switched_branch", "seeded_start")
#: the switch onto the one-tube branch: the W-distance of its first point from the branch
#: point along the antisymmetric null vector
SWITCH_AMPLITUDE = 0.02


# --------------------------------------------------------------------------- validation


def _check_ell(ell: object) -> float:
    """ℓ > 0 and finite (:func:`vesicle.model.limits.check_rod_length`), and ≤ 100 as in Problem."""
    return check_range("ell", check_rod_length(ell), 0.0, 100.0, lo_open=True)


def _check_tol(tol: object) -> float:
    return check_range("tol", tol, 0.0, 1.0, lo_open=True)


def _check_wall(name: str, value: object) -> float:
    return check_range(name, value, 0.0, None, lo_open=True)


# --------------------------------------------------------------------------- shape measures


def asymmetry(geo: Geometry) -> float:
    """Mirror asymmetry: rms |r_i − mirror(r_{N−i})| over the nodes, divided by ℓ.

    The mirror is taken about the mid-plane z_m = (z_0 + z_N)/2; a mirror-symmetric contour
    with equally spaced nodes gives 0 (to round-off).
    """
    zm = 0.5 * (geo.z[0] + geo.z[-1])
    ell = geo.pole_distance
    d2 = (geo.rho - geo.rho[::-1]) ** 2 + (geo.z + geo.z[::-1] - 2.0 * zm) ** 2
    return float(math.sqrt(float(np.mean(d2))) / ell) if ell > 0 else math.nan


def centroid_offset(geo: Geometry) -> float:
    """(z̄ − z_m)/ℓ, z̄ the area centroid, z_m the mid-plane between the poles (signed)."""
    zm = 0.5 * (geo.z[0] + geo.z[-1])
    zbar = geo.integrate(geo.z) / geo.area
    return float((zbar - zm) / geo.pole_distance)


def _symmetrised(contour: Contour) -> Contour:
    """The mirror-symmetric part of a contour (node i paired with node N − i), centred."""
    rho = 0.5 * (contour.rho + contour.rho[::-1])
    z = 0.5 * (contour.z - contour.z[::-1])
    return Contour(rho, z)


def axial_force(result: Result) -> np.ndarray:
    r"""Profile of the axial force f(s) = F(s)/(4π) carried across each parallel.

    The first integral of the shape equation of Eq. 1 with spontaneous curvature c0
    (module docstring):
    F/(2π) = ρ[½ (H − c0)(C1 − C2 − c0) z_s − ρ_s ∂_s H + σ z_s + ½ p ρ]  (κ = 1), with
    σ and p the multipliers of :mod:`vesicle.model.dynamics` (σ that of Eq. 1); constant along
    s at equilibrium: 0 for a free vesicle, the rod force between loaded poles.  At
    c0 = 0 the first term is ½ H (C1 − C2) z_s.
    """
    geo = result.geometry
    c0 = float(result.problem.c0)
    t_r, t_z = geo.tangent
    h = geo.h
    hs = geo.ds(h)
    bend = 0.5 * h * (geo.c1 - geo.c2)
    if c0 != 0.0:
        bend = 0.5 * (h - c0) * (geo.c1 - geo.c2 - c0)
    per_2pi = (
        geo.rho * (bend * t_z - t_r * hs + result.sigma * t_z) + 0.5 * result.pressure * geo.rho**2
    )
    return 2.0 * math.pi * per_2pi / FORCE_UNIT


def _axial_summary(result: Result) -> tuple[float, float]:
    """Median and spread (max − min) of :func:`axial_force` over the body, ρ ≥ ρ_max/2."""
    prof = axial_force(result)
    rho = result.geometry.rho
    body = rho >= 0.5 * np.max(rho)
    vals = prof[body]
    if vals.size == 0 or not np.all(np.isfinite(vals)):
        return math.nan, math.nan
    return float(np.median(vals)), float(np.max(vals) - np.min(vals))


def eq15_force(geo: Geometry, nodes: tuple[int, int] = EQ15_NODES) -> dict[str, float]:
    """Pole force from the curvature at two radii near each pole, Eq. 15, as f = F/(4π).

    f = [H(ρ2) − H(ρ1)] / [2 log(ρ1/ρ2)], with ρ1, ρ2 the radii of the nodes ``nodes``
    counted from the pole (Eq. 14: H = H0 − (F/2πκ) log ρ/ρ0).

    The spontaneous curvature c0 does not enter: near the pole the first integral of
    :func:`axial_force` is −ρ cos ψ ∂_s H = F/(2πκ) − ρX, and every term of ρX, the c0
    terms (−c0 C1 + ½c0²) ρ sin ψ included, vanishes as ρ² log² ρ at
    the pole (sin ψ ≈ ρH/2, H ∝ log ρ).  So Eq. 14 holds with the same coefficient at
    any c0, and c0 changes only the O(ρ1² log² ρ1) remainder of the estimate, not its
    order (``docs/rod.md``, spontaneous curvature).

    Returns
    -------
    dict with ``force_eq15`` (mean of the two poles), ``force_eq15_bottom``,
    ``force_eq15_top``, and ``rho1``, ``rho2`` (radii used, mean of the two poles).
    """
    i1, i2 = nodes
    n = geo.n
    if not (0 < i1 < i2 < n // 2):
        raise ParameterError("nodes", nodes, f"must satisfy 0 < i1 < i2 < N/2 = {n // 2}")
    out = {}
    radii = []
    for side, h, rho in (("bottom", geo.h, geo.rho), ("top", geo.h[::-1], geo.rho[::-1])):
        r1, r2 = float(rho[i1]), float(rho[i2])
        if r1 > 0 and r2 > 0 and r1 != r2:
            out[f"force_eq15_{side}"] = float((h[i2] - h[i1]) / (2.0 * math.log(r1 / r2)))
        else:
            out[f"force_eq15_{side}"] = math.nan
        radii.append((r1, r2))
    out["force_eq15"] = 0.5 * (out["force_eq15_bottom"] + out["force_eq15_top"])
    out["rho1"] = 0.5 * (radii[0][0] + radii[1][0])
    out["rho2"] = 0.5 * (radii[0][1] + radii[1][1])
    return out


def _neck(rho: np.ndarray, z: np.ndarray, c2: np.ndarray) -> tuple[float, float, int] | None:
    """(ρ, z, the first node past it) of the neck seen from the pole at index 0 (module
    docstring), or None: the first run from node 3 on of two or more nodes with
    C2 < −NECK_C2, the neck where C2 falls below −NECK_C2 at its start, linearly between
    the nodes."""
    n = len(rho) - 1
    neg = c2 < -NECK_C2
    for j in range(3, n - 1):
        if neg[j] and neg[j + 1]:
            lo, hi = float(c2[j - 1]), float(c2[j])
            t = (-NECK_C2 - lo) / (hi - lo) if lo >= -NECK_C2 else 0.0
            rho_n = float(rho[j - 1] + t * (rho[j] - rho[j - 1]))
            z_n = float(z[j - 1] + t * (z[j] - z[j - 1]))
            return rho_n, z_n, j
    return None


def _pole_protrusion(rho: np.ndarray, z: np.ndarray, c2: np.ndarray) -> bool:
    """Whether the pole at index 0 of (rho, z, c2) carries a protrusion (module docstring)."""
    neck = _neck(rho, z, c2)
    if neck is None:
        return False
    rho_n, z_n, k = neck
    thin = max(float(np.max(rho[:k])), rho_n) < TUBE_FRACTION * float(np.max(rho))
    return thin and abs(z_n - float(z[0])) >= TUBE_ASPECT * rho_n


def protrusions(geo: Geometry) -> tuple[bool, bool]:
    """(bottom, top): whether each pole carries a tubular protrusion (module docstring)."""
    return (
        _pole_protrusion(geo.rho, geo.z, geo.c2),
        _pole_protrusion(geo.rho[::-1], geo.z[::-1], geo.c2[::-1]),
    )


def free_energy(result: Result) -> float:
    """The energy whose ℓ-derivative is the rod force, in 8πκ: the bending energy E of
    Eq. 1, plus p V/(8π) when the pressure is imposed (``area_pressure``); with A (and V)
    fixed the σA (and pV) terms are constant and G = E."""
    return shape_free_energy(result.problem, result.geometry)


def shape_free_energy(problem: Problem, geo: Geometry) -> float:
    """:func:`free_energy` of a shape ``geo`` under ``problem``."""
    e = geo.energy(problem.c0)
    if problem.mode == "area_pressure":
        e += problem.pressure * geo.volume / (8.0 * math.pi)
    return float(e)


def _is_free(result: Result) -> bool:
    return result.problem.rod is None or result.multipliers.get("rod_force", 0.0) <= 0.0


def classify(result: Result) -> str:
    """Morphology of a rod state, one of :data:`MORPHOLOGIES` (criterion in the module
    docstring)."""
    if _is_free(result):
        return "free"
    count = sum(protrusions(result.geometry))
    return ("elongated", "asymmetric_protrusion", "symmetric_protrusions")[count]


def morphology_attrs() -> dict:
    """CF flag attributes of the morphology variable."""
    return {
        "flag_values": np.arange(len(MORPHOLOGIES), dtype=np.int8),
        "flag_meanings": " ".join(MORPHOLOGIES),
        **variable_attrs("morphology"),
    }


def tube_measures(result: Result) -> dict[str, float]:
    r"""Bulb radius, tube radius and tube length of a protruded shape (NaN if none).

    ``bulb_radius``: ρ_max, the peak of the parabola in the node index through the
    largest node value of ρ and its two neighbours (ρ is smooth in the index; the largest
    node value alone misses the peak by up to h²κ/8, 1e-3 at N = 120).  For each pole
    with a protrusion the thin run of nodes from the pole with ρ < ρ_max/2 is the tube;
    nodes closer to the pole than twice its median radius (the cap) are dropped and
    ``tube_radius`` is the median ρ of the rest (mean of the tubes).  ``tube_length``:
    the summed axial extent of the thin runs.  The Sec. 3 prediction,
    ``tube_radius_sec3`` = 2(1 − v^{2/3})/ℓ′ with ℓ′ = ℓ − 2 v^{1/3} (the total tube
    length beside a bulb of radius v^{1/3}), and ``bulb_radius_sec3`` = v^{1/3}
    use the vesicle's reduced volume v.
    """
    geo = result.geometry
    v = geo.reduced_volume
    rmax = float(np.max(geo.rho))
    out = {
        "bulb_radius": _peak(geo.rho),
        "bulb_radius_sec3": v ** (1.0 / 3.0),
        "tube_radius": math.nan,
        "tube_length": math.nan,
        "tube_radius_sec3": math.nan,
    }
    lp = geo.pole_distance - 2.0 * v ** (1.0 / 3.0)
    if lp > 0:
        out["tube_radius_sec3"] = 2.0 * (1.0 - v ** (2.0 / 3.0)) / lp
    if _is_free(result):
        return out
    radii, length = [], 0.0
    s_all = geo.arclength
    for side, has in zip((0, 1), protrusions(geo)):
        if not has:
            continue
        rho = geo.rho if side == 0 else geo.rho[::-1]
        z = geo.z if side == 0 else geo.z[::-1]
        s = s_all if side == 0 else s_all[-1] - s_all[::-1]
        thin = rho < 0.5 * rmax
        end = int(np.argmin(thin)) if not thin.all() else len(rho) - 1
        if end < 3:
            continue
        r0 = float(np.median(rho[1:end]))
        body = (s[:end] > 2.0 * r0) & (np.arange(end) > 0)
        if body.any():
            radii.append(float(np.median(rho[:end][body])))
        length += abs(float(z[end] - z[0]))
    if radii:
        out["tube_radius"] = float(np.mean(radii))
        out["tube_length"] = length
    return out


def _peak(y: np.ndarray) -> float:
    """The maximum of the parabola through the largest of y and its two neighbours (the
    largest value itself at an end)."""
    k = int(np.argmax(y))
    if k == 0 or k == len(y) - 1:
        return float(y[k])
    lo, mid, hi = float(y[k - 1]), float(y[k]), float(y[k + 1])
    curv = hi - 2.0 * mid + lo
    if curv >= 0.0:
        return mid
    return mid - (hi - lo) ** 2 / (8.0 * curv)


def converging_force(multiplier: float, axial: float, energy: float = math.nan) -> float:
    """The rod force f reported as ``force``: exactly 0 where the rod is released
    (multiplier 0: the vesicle is longer than the rod); where it pushes, 2 dG/dℓ
    (``energy``) if it is known, else the axial first integral ``axial``.

    Both converge with the shape (the multiplier carries the lattice bias of the discrete
    point load).  The first integral, evaluated on the body, carries the truncation error
    of every neck between the pole and the body; 2 dG/dℓ converges with the energy.  At
    v = 0.95, ℓ = 7 (tubes of radius 0.014) N = 120 puts the first integral 1.1 % below
    its limit and 2 dG/dℓ 0.08 % above it; at v ≤ 0.9 both are within 1.5e-4 (docs/rod.md)."""
    if multiplier == 0.0:
        return 0.0
    if math.isfinite(energy):
        return float(energy)
    return float(axial)


def analyse(result: Result, force_energy: float | None = None) -> dict:
    """Rod measurements of a state (the command line adds them to its JSON).

    Parameters
    ----------
    result : a state of :func:`relax_rod` or of a branch.
    force_energy : 2 dG/dℓ along the branch through it, if known; None computes it
        (:func:`branch_force_energy`: one solve with the Jacobian on a symmetric state,
        two Newton solves on an asymmetric one).

    Returns
    -------
    dict with ``force`` (:func:`converging_force`: 2 dG/dℓ where the rod pushes, the
    axial first integral where that is unknown, 0 where it is released),
    ``force_energy``, ``force_multiplier`` (the Lagrange multiplier, f = F/4π),
    ``force_eq15`` (Eq. 15, mean of the poles)
    with ``force_eq15_bottom``/``_top`` and the radii ``rho1``, ``rho2`` used,
    ``force_axial`` (first integral on the body) and its ``force_axial_spread``,
    ``pole_separation``, ``rod_length``, ``morphology`` (name) and ``morphology_code``,
    ``asymmetry``, ``centroid_offset``, ``n_protrusions``, ``energy`` and the
    :func:`tube_measures`.  Plain Python scalars only.
    """
    geo = result.geometry
    multiplier = result.multipliers.get("rod_force", 0.0) / FORCE_UNIT
    morph = classify(result)
    ax, spread = _axial_summary(result)
    if force_energy is None:
        force_energy = branch_force_energy(result) if result.converged else math.nan
    out = {
        "force": converging_force(multiplier, ax, force_energy),
        "force_energy": float(force_energy),
        "force_multiplier": float(multiplier),
        **eq15_force(geo),
        "eq15_nodes": f"{EQ15_NODES[0]},{EQ15_NODES[1]}",
        "force_axial": ax,
        "force_axial_spread": spread,
        "pole_separation": geo.pole_distance,
        "rod_length": math.nan if result.problem.rod is None else float(result.problem.rod),
        "morphology": morph,
        "morphology_code": MORPHOLOGIES.index(morph),
        "asymmetry": asymmetry(geo),
        "centroid_offset": centroid_offset(geo),
        "n_protrusions": 0 if morph == "free" else sum(protrusions(geo)),
        "energy": result.energy,
        "free_energy": free_energy(result),
    }
    out.update(tube_measures(result))
    return {k: (float(v) if isinstance(v, np.floating) else v) for k, v in out.items()}


# --------------------------------------------------------------------------- starts


def _one_tube_curve(bulb: float, tube: float, ell: float, blend: float = 6.0):
    """Sphere of radius ``bulb`` centred at z = 0 united smoothly with a capped tube of
    radius ``tube`` reaching z = ell − bulb (the top pole); t ∈ [0, 1] bottom to top."""
    z_top = ell - bulb
    z_cap = z_top - tube

    def curve(t):
        z = -bulb + ell * 0.5 * (1.0 - np.cos(np.pi * t))
        r_bulb = np.sqrt(np.maximum(bulb * bulb - z * z, 0.0))
        r_tube = np.where(z <= z_cap, tube, np.sqrt(np.maximum(tube**2 - (z - z_cap) ** 2, 0.0)))
        r_tube = np.where(z < 0.0, tube * np.clip(1.0 + z / bulb, 0.0, 1.0) ** 4, r_tube)
        return (r_bulb**blend + r_tube**blend) ** (1.0 / blend), z

    return curve


def bulb_tube_start(n: int, v: float, ell: float, gauge: Gauge = DEFAULT_GAUGE) -> Contour:
    r"""A one-tube start of area 4π, pole distance ℓ and reduced volume v (Sec. 3): a bulb
    with a tube of radius 2(1 − v^{2/3})/ℓ′, ℓ′ = ℓ − 2v^{1/3}, on top, its nodes placed by
    ``gauge`` on a dense sampling of the curve (so that the thin tube is resolved).

    The bulb radius (about v^{1/3}) is adjusted so that the sampled contour has the reduced
    volume v; where that is impossible the closest one is returned.
    """
    from scipy.optimize import brentq

    n = check_n(n)
    v = check_range("v", v, 0.0, 1.0, lo_open=True)
    ell = _check_ell(ell)
    r0 = v ** (1.0 / 3.0)
    tube = min(2.0 * (1.0 - v ** (2.0 / 3.0)) / max(ell - 2.0 * r0, 0.2), 0.5 * r0)

    def sample(curve) -> Contour:
        if not gauge.adaptive:
            return resample(curve, n)
        return refine(resample(curve, _PLACE_DENSE), n, gauge)

    def length(bulb: float, place) -> float:
        # the sampling scales to area 4π: the unscaled length giving pole distance ℓ
        def miss(x):
            return place(_one_tube_curve(bulb, tube, x)).geometry().pole_distance - ell

        lo, hi = 2.0 * bulb + tube, 3.0 * max(ell, 2.0 * bulb + tube)
        try:
            return brentq(miss, lo, hi, xtol=1e-12 * ell, rtol=1e-12, maxiter=100)
        except ValueError:
            return max(ell, lo)

    def v_miss(bulb: float) -> float:
        curve = _one_tube_curve(bulb, tube, length(bulb, lambda c: resample(c, n)))
        shape = resample(curve, n)
        return shape.geometry().reduced_volume - v

    lo, hi = 0.6 * r0, 1.3 * r0
    try:
        bulb = brentq(v_miss, lo, hi, xtol=1e-6, maxiter=50)
    except ValueError:
        bulb = min((lo, r0, hi), key=lambda b: abs(v_miss(b)))
    return sample(_one_tube_curve(bulb, tube, length(bulb, sample)))


#: nodes of the dense sampling on which an adaptive gauge places a one-tube start
_PLACE_DENSE = 2000


# --------------------------------------------------------------------------- solves


def _fast(problem: Problem, contour: Contour, **kw) -> Result:
    """:func:`vesicle.solvers.integrators.fast`, an exception turned into a ``failed`` Result."""
    try:
        return fast(problem, contour, **kw)
    except (ArithmeticError, ValueError, RuntimeError, np.linalg.LinAlgError) as exc:
        return unsolved(problem, contour, "failed", f"{type(exc).__name__}: {exc}")


def _held(result: Result, ell: float) -> bool:
    """A converged state held at ℓ by a rod that pushes (f > 0)."""
    if not result.converged or result.multipliers.get("rod_force", 0.0) <= 0.0:
        return False
    return abs(result.geometry.pole_distance - ell) <= 1e-8 * max(1.0, ell)


def _free_problem(problem: Problem) -> Problem:
    return replace(problem, rod=None)


def _free_state(problem: Problem, init: str, n: int, init_v, tol: float, max_wall: float):
    """The relaxed free vesicle from the named start (Result with rod = None).  A start
    the problem's gauge cannot relax directly (the pear of ``asymmetric`` at large N, whose
    placed nodes Newton folds) is relaxed with equal chords first and then placed."""
    if init_v is None:
        init_v = problem.v if problem.v is not None else 0.9
    start = initial_shape(init, n, init_v)
    free = _free_problem(problem)
    res = _fast(free, start, tol=tol, max_wall=max_wall)
    if res.converged or free.gauge == EQUAL_GAUGE:
        return res
    seed = _fast(replace(free, gauge=EQUAL_GAUGE), start, tol=tol, max_wall=max_wall)
    if not seed.converged:
        return res
    placed = refine(seed.contour, n, free.gauge)
    return _fast(free, placed, tol=tol, multipliers=dict(seed.multipliers), max_wall=max_wall)


def _as_rod_result(free: Result, problem: Problem) -> Result:
    """The free vesicle as the answer to a rod shorter than it: f = 0."""
    lam = dict(free.multipliers)
    lam["rod_force"] = 0.0
    msg = "rod shorter than the free vesicle: no force"
    return replace(free, problem=problem, multipliers=lam, message=msg)


def refine(contour: Contour, n: int, gauge: Gauge = DEFAULT_GAUGE) -> Contour:
    """The contour resampled at ``n`` intervals on the cubic spline through its nodes,
    the nodes placed by ``gauge`` (:meth:`vesicle.model.gauge.Gauge.place`), scaled to area 4π
    and centred."""
    n = check_n(n)
    rho, z = gauge.place(contour.rho, contour.z, n)
    scale = math.sqrt(AREA_SPHERE / Geometry(rho, z).area)
    rho, z = rho * scale, z * scale
    return Contour(rho, z - 0.5 * (z[0] + z[-1]))


#: the one-tube seed is first relaxed at this resolution, then refined to N
_SEED_N = 60
#: a seeded one-tube state is kept only if its axial force (first integral) and its
#: multiplier agree to this fraction (an unresolved tube violates the first integral)
SEED_FORCE_MISMATCH = 0.35


def one_tube_seed(
    problem: Problem, n: int, v: float, ell: float, tol: float, max_wall: float
) -> Result | None:
    """A one-tube state at ℓ solved from :func:`bulb_tube_start` (Newton at N = _SEED_N
    with equal chords, whose iteration tolerates the rough start, then refined to N with
    the problem's gauge, Newton again at each doubling); the state if it is held by the
    rod, mirror-asymmetric and resolved (its axial force matches the multiplier to
    :data:`SEED_FORCE_MISMATCH`), else None."""
    t0 = time.perf_counter()
    n_seed = min(n, _SEED_N)
    start = bulb_tube_start(n_seed, min(max(v, 0.05), 0.999), ell, EQUAL_GAUGE)
    res = _fast(
        replace(problem, rod=ell, gauge=EQUAL_GAUGE),
        start,
        tol=max(tol, 1e-8),
        max_wall=max_wall,
        max_steps=SEED_MAX_STEPS,
    )
    while res.converged and (res.contour.n < n or res.problem.gauge != problem.gauge):
        n_next = min(n, 2 * res.contour.n)
        remaining = max_wall - (time.perf_counter() - t0)
        res = _fast(
            replace(problem, rod=ell),
            refine(res.contour, n_next, problem.gauge),
            tol=tol,
            multipliers=dict(res.multipliers),
            max_wall=max(remaining, 1e-3),
            max_steps=SEED_MAX_STEPS,
        )
    if res.contour.n == n and _held(res, ell) and asymmetry(res.geometry) > ASYMMETRY_THRESHOLD:
        f = res.multipliers.get("rod_force", 0.0) / FORCE_UNIT
        ax, _ = _axial_summary(res)
        if math.isfinite(ax) and abs(ax - f) <= SEED_FORCE_MISMATCH * max(f, 0.1):
            return res
    return None


# --------------------------------------------------------------------------- one state


@limited
def relax_rod(
    problem: Problem,
    init: str = "prolate",
    n: int = 120,
    method: str = "fast",
    init_v: float | None = None,
    tol: float = DEFAULT_TOL,
    max_wall: float = 600.0,
) -> Result:
    """One equilibrium with the rod ``problem.rod`` (the paper's protocol, Sec. 3).

    Parameters
    ----------
    problem : a :class:`~vesicle.model.dynamics.Problem` with ``rod`` = ℓ (modes ``area_volume``
        or ``area_pressure``).
    init : start, one of ``sphere``, ``prolate``, ``oblate`` (the symmetric branch from
        that free shape) or ``asymmetric`` (the one-tube branch where it exists, else the
        symmetric state).
    n : number of grid intervals N.
    method : ``fast`` (continuation in ℓ from the relaxed free shape) or ``explicit`` (the
        paper's explicit scheme: the poles pushed out stage by stage, with unequal pole
        forces during the push for ``asymmetric``; slow, meant for small N).
    init_v : reduced volume of the start shape (default: the problem's v, or 0.9).
    tol : steady-state tolerance on max |v_n|.
    max_wall : wall-time budget in seconds.

    Returns
    -------
    :class:`vesicle.solvers.integrators.Result`; a rod shorter than the free vesicle gives the free
    shape with ``rod_force`` 0.

    Raises
    ------
    ParameterError
        Before any solve, for a bad argument or, at fixed area and volume, a rod no
        vesicle of that v can hold (:func:`vesicle.model.limits.rod_feasibility`: longer than 2
        at v = 1).
    """
    if problem.rod is None:
        raise ParameterError("rod", None, "relax_rod needs a problem with a rod length ell")
    ell = _check_ell(problem.rod)
    if problem.mode == "area_volume":  # a length no vesicle of this v holds, before solving
        check_rod_length(ell, v=problem.v)
    check_choice("init", init, INIT_NAMES)
    check_choice("method", method, ("fast", "explicit"))
    n = check_n(n)
    tol = _check_tol(tol)
    max_wall = _check_wall("max_wall", max_wall)
    if init_v is not None:
        check_range("init_v", init_v, 0.0, 1.0, lo_open=True)
    if problem.ring is not None:
        raise ParameterError("ring", problem.ring, "a rod and a ring cannot be combined")
    t0 = time.perf_counter()
    if method == "explicit":
        return _relax_explicit(problem, init, n, init_v, tol, max_wall)

    def left() -> float:
        return max_wall - (time.perf_counter() - t0)

    # the pear of ``asymmetric`` relaxes to whichever free shape is nearest (at v = 0.95
    # an oblate one the rod cannot push); the symmetric branch starts from the prolate, as
    # the branch files' do, and the one-tube state is switched onto or seeded below
    free_init = "prolate" if init == "asymmetric" else init
    free = _free_state(problem, free_init, n, init_v, tol, max_wall)
    if not free.converged:
        return replace(free, problem=problem, message=f"free shape: {free.message}")
    free_len = free.geometry.pole_distance
    if ell <= free_len:
        return _as_rod_result(free, problem)
    asym = init == "asymmetric"
    out, sysr, sym = None, None, None
    try:
        sysr, _, sym = symmetric_run(
            problem=problem, n=n, tol=tol, ell_max=ell, max_wall=left(), stability=asym, free=free
        )
        sym = _continued_run(sysr, sym, asym, left())
        end = sym.last
        if sym.status == "bound" and end is not None and abs(end.lam - ell) <= 1e-12 * ell:
            out = sysr.result(end.x, ell, steps=end.newton)
    except ArithmeticError as exc:
        out = None
        failure = str(exc)
    else:
        failure = sym.message
    if out is None and left() > 0:
        out = _sequenced(problem, init, n, init_v, tol, left())
    if out is None:
        out = unsolved(
            problem, free.contour, "not_converged", f"symmetric branch: {failure}", tol=tol
        )
    if asym and left() > 0:
        v = problem.v if problem.v is not None else out.geometry.reduced_volume
        one = _switched_one_tube(sysr, sym, free_len, ell, left()) if sym is not None else None
        if one is None and math.isfinite(v) and 0.0 < v < 1.0:
            one = _seeded_one_tube(problem, n, v, ell, free_len, tol, left())
        if one is not None:
            out = one
    out.wall_time = time.perf_counter() - t0
    return out


#: runs of the engine a symmetric run out of steps is continued in, at most
RESTARTS = 4


def _continued_run(sysr, run, stability: bool, max_wall: float):
    """A run that ended on its step budget (``max_steps``) continued from its last point
    with its tangent, in at most :data:`RESTARTS` more runs of the same settings; the run
    that ended otherwise (its test functions and special points are those of the last
    run, which is all :func:`relax_rod` reads: its end and its branch point).  A branch
    point found in an earlier run is kept by returning that run instead."""
    t0 = time.perf_counter()
    for _ in range(RESTARTS):
        if run.status != "max_steps" or run.last is None or first_branch_point(run) is not None:
            return run
        last = run.last
        sysr.deadline = time.perf_counter() + max(max_wall - (time.perf_counter() - t0), 1e-3)
        run = continue_branch(
            sysr.system,
            last.x,
            last.lam,
            replace(sysr.run_settings, lam_min=last.lam - 1e-9),
            tangent=last.tangent,
            tests=sysr.tests(stability),
            check=sysr.check,
            reduce=sysr.reduce,
        )
    return run


#: the coarsest grid :func:`_sequenced` starts from
SEQUENCE_MIN_N = 60


def _sequenced(problem, init, n, init_v, tol, max_wall) -> Result | None:
    """The state at ℓ on N from the one on N/2 (grid sequencing, the nested iteration of
    multigrid): :func:`relax_rod` at N/2, its contour resampled at N on the problem's
    gauge (:func:`refine`) and solved at ℓ; None if N/2 is below :data:`SEQUENCE_MIN_N` or
    odd, or a solve fails.  The fallback where the continuation from the free shape cannot
    go on at large N: at v = 0.95, N = 480 its predictor residuals just past the free
    length are 1e9 times the tolerance at steps of 1e-6 (pole chords of 1e-4); from
    N = 240 one solve converges."""
    half = n // 2
    if half < SEQUENCE_MIN_N or half % 2:
        return None
    t0 = time.perf_counter()
    coarse = relax_rod(problem, init=init, n=half, init_v=init_v, tol=tol, max_wall=max_wall)
    remaining = max_wall - (time.perf_counter() - t0)
    ell = float(problem.rod)
    if not _held(coarse, ell) or remaining <= 0:
        return None
    contour = refine(coarse.contour, n, problem.gauge)
    if asymmetry(coarse.geometry) <= ASYMMETRY_THRESHOLD:
        contour = _symmetrised(contour)
    res = _fast(
        replace(problem, rod=ell),
        contour,
        tol=tol,
        multipliers=dict(coarse.multipliers),
        max_wall=remaining,
        max_steps=150,
    )
    if not _held(res, ell):
        return None
    return replace(res, message=f"{res.message}; from N = {half} (grid sequencing)".lstrip("; "))


def first_branch_point(sym) -> SpecialPoint | None:
    """The first located zero of the antisymmetric growth rate along a symmetric run past
    which the rate is positive (where the symmetric shape loses stability to a one-tube
    mode), or None."""
    rate = sym.tests.get("growth_antisymmetric")
    if rate is None:
        return None
    for q in sym.specials("zero", "growth_antisymmetric"):
        if q.status == "located" and q.index + 1 < rate.size and rate[q.index + 1] > 0:
            return q
    return None


def _switched_one_tube(sysr, sym, free_len: float, ell: float, max_wall: float):
    """The one-tube state at ℓ on the branch switched onto at the first branch point of
    the symmetric run ``sym`` below ℓ (the bulb put at the bottom), or None."""
    bp = first_branch_point(sym)
    if bp is None or bp.lam >= ell:
        return None
    full, one = one_tube_run(
        sysr,
        bp,
        amplitude=SWITCH_AMPLITUDE,
        ell_min=free_len,
        ell_max=ell,
        max_wall=max_wall,
        stability=False,
        targets=(ell,),
        specials=False,
    )
    for q in one.special:
        if q.kind in ("target", "bound") and q.status == "located" and abs(q.lam - ell) <= 1e-9:
            res = full.result(q.x, ell, q.point.newton)
            if _held(res, ell) and asymmetry(res.geometry) > ASYMMETRY_THRESHOLD:
                return _mirrored(res) if centroid_offset(res.geometry) > 0.0 else res
            return None
    return None


def _seeded_one_tube(problem, n, v, ell, free_len, tol, max_wall) -> Result | None:
    """The one-tube state at ℓ from a seed (:func:`one_tube_seed`) at ℓ or, failing that,
    at ℓ − 0.5, ℓ − 1, ℓ + 0.5 (seeds closer than 0.3 to the free length are skipped),
    continued to ℓ on all states; None if no seed leads to a one-tube state at ℓ."""
    t0 = time.perf_counter()
    for offset in _ONE_TUBE_SEED_OFFSETS:
        seed_ell = ell + offset
        remaining = max_wall - (time.perf_counter() - t0)
        if seed_ell < free_len + 0.3 or remaining <= 0:
            continue
        res = one_tube_seed(problem, n, v, seed_ell, tol, remaining)
        if res is None:
            continue
        if offset != 0.0:
            res = _continued(res, ell, tol, max_wall - (time.perf_counter() - t0))
        if res is not None and _held(res, ell) and asymmetry(res.geometry) > ASYMMETRY_THRESHOLD:
            return res
    return None


def _continued(result: Result, ell: float, tol: float, max_wall: float) -> Result | None:
    """A held state continued in ℓ on all states to ℓ (the engine, a point solved there
    exactly); None if the run does not reach it."""
    problem = result.problem
    full = _RodSystem(problem, result.contour.n, tol, problem.gauge, sector="full")
    full.deadline = time.perf_counter() + max(max_wall, 1e-3)
    start = float(problem.rod)
    up = ell > start
    settings = full.settings(
        direction=1 if up else -1,
        lam_min=-math.inf if up else ell,
        lam_max=ell if up else math.inf,
        detect_branch_points=False,
    )
    branch = continue_branch(full.system, full.x_of(result), start, settings, check=full.check)
    end = branch.last
    if branch.status != "bound" or end is None:
        return None
    return full.result(end.x, ell, steps=end.newton)


def _relax_explicit(problem, init, n, init_v, tol, max_wall) -> Result:
    """The explicit scheme: push the poles out from the start shape to ℓ in stages of
    EXPLICIT_RAMP (each EXPLICIT_STAGE_TIME of simulated time, unequal pole forces
    1 ± EXPLICIT_KICK for the asymmetric start), then relax at ℓ to ``tol``."""
    t0 = time.perf_counter()
    ell = float(problem.rod)
    if init_v is None:
        init_v = problem.v if problem.v is not None else 0.9
    contour = initial_shape(init, n, init_v)
    kick = EXPLICIT_KICK if init == "asymmetric" else 0.0
    current = contour.geometry().pole_distance
    steps, sim_time = 0, 0.0
    if current >= ell:
        # longer than the rod: the poles are free (relaxed without the rod constraint, whose
        # violation would otherwise keep the scheme from declaring convergence)
        res = explicit(_free_problem(problem), contour, tol=tol, max_wall=max_wall)
        if res.status == "diverged" or res.geometry.pole_distance >= ell:
            out = _as_rod_result(res, problem) if res.converged else replace(res, problem=problem)
            out.wall_time = time.perf_counter() - t0
            return out
        steps, sim_time = res.steps, res.sim_time
        contour = res.contour
        current = res.geometry.pole_distance
    while current + EXPLICIT_RAMP < ell:
        current += EXPLICIT_RAMP
        remaining = max_wall - (time.perf_counter() - t0)
        res = explicit(
            replace(problem, rod=current),
            contour,
            tol=tol,
            max_time=EXPLICIT_STAGE_TIME,
            max_wall=remaining,
            asymmetric_kick=kick,
            kick_time=EXPLICIT_STAGE_TIME,
            stop_at_tol=False,
        )
        steps += res.steps
        sim_time += res.sim_time
        if res.status == "diverged" or time.perf_counter() - t0 > max_wall:
            res.steps, res.sim_time = steps, sim_time
            res.problem = problem
            res.wall_time = time.perf_counter() - t0
            return res
        contour = res.contour
    remaining = max(max_wall - (time.perf_counter() - t0), 1e-3)
    res = explicit(problem, contour, tol=tol, max_wall=remaining)
    res.steps += steps
    res.sim_time += sim_time
    res.wall_time = time.perf_counter() - t0
    if res.multipliers.get("rod_force", 0.0) <= 0.0:
        res.multipliers["rod_force"] = 0.0
    return res


# --------------------------------------------------------------------------- checks


def resolution(
    force_multiplier: float,
    force_axial: float,
    force_axial_spread: float,
    force_energy: float = math.nan,
    tol: float = RESOLUTION_TOL,
) -> str:
    """Why a converged rod state is not resolved by its grid ('' if it is, or if the rod
    is released).

    Two estimates of the rod force converge to it with N from independent sides of the
    discretisation: the axial first integral (the same at every parallel of an exact
    equilibrium) and 2 dG/dℓ along the branch.  Where the nodes do not resolve the shape
    (a tube thinner than the node spacing can follow) the discrete equations still have
    solutions, but the first integral varies along the meridian or departs from 2 dG/dℓ
    (at v = 0.95, ℓ = 7, N = 120 a converged state has force_axial −51.8 against a
    multiplier of +40.7 and E = 54.8 against 45.497 at N ≥ 240).  Either disagreement
    larger than ``tol`` times max(f, 1) marks the state unresolved.  A released state (the
    rod does not push) is a free vesicle, whose axial force vanishes: one larger than
    ``tol`` is a spurious discrete equilibrium (at v = 0.9, ℓ = 6, N = 40 a "free" tube
    with E = 15.4 and force_axial 13.7)."""
    if not force_multiplier > 0.0:
        if math.isfinite(force_axial) and abs(force_axial) > tol:
            return f"released, but the axial force is {force_axial:.4g} (0 on a free vesicle)"
        return ""
    scale = max(abs(force_multiplier), 1.0)
    why = []
    if math.isfinite(force_axial_spread) and force_axial_spread > tol * scale:
        why.append(
            f"the axial force varies by {force_axial_spread:.3g} along the meridian "
            f"(force multiplier {force_multiplier:.4g})"
        )
    if not math.isfinite(force_axial):
        why.append("no axial force")
    elif math.isfinite(force_energy) and abs(force_axial - force_energy) > tol * scale:
        why.append(
            f"the axial force {force_axial:.5g} and 2 dG/dl {force_energy:.5g} differ by "
            f"more than {tol:g} of the force"
        )
    return "; ".join(why)


def tangent_force_energy(sysr: _RodSystem, x: np.ndarray, tangent: np.ndarray) -> float:
    """f = 2 dG/dℓ at the state x of a continuation run from its unit tangent t =
    (t_x, t_ℓ): [G(x + δ t_x) − G(x − δ t_x)]/(δ t_ℓ), δ = :data:`TANGENT_DELTA` (G of
    :func:`free_energy`).  Along a branch dG = (f/2) dℓ, and the central difference along
    the tangent carries an error O(δ²); NaN at a fold (|t_ℓ| < :data:`TANGENT_MIN`) or a
    bad shape."""
    t_l = float(tangent[-1])
    if not abs(t_l) >= TANGENT_MIN:
        return math.nan
    dx = TANGENT_DELTA * np.asarray(tangent[:-1])
    try:
        g = [
            shape_free_energy(sysr.problem, Geometry(*sysr.unpack(x + sign * dx)[:2]))
            for sign in (1.0, -1.0)
        ]
    except CALLBACK_ERRORS:
        return math.nan
    return (g[0] - g[1]) / (TANGENT_DELTA * t_l)


#: half-widths in ℓ of the difference of G over two neighbouring states of an asymmetric
#: state (:func:`branch_force_energy`), tried in turn until both solves converge (at
#: v = 0.95, ℓ = 7, N = 240 the one-tube state at ℓ ± 0.01 collapses in the Newton
#: iteration; ± 0.003 and ± 0.001 give 36.98909 and 36.98900)
ENERGY_DELTAS = (0.01, 0.003, 0.001)


def branch_force_energy(result: Result, tol: float = DEFAULT_TOL) -> float:
    """2 dG/dℓ along the branch through one converged held state (NaN if the rod is
    released).  A mirror-symmetric state: :func:`tangent_force_energy` with the tangent
    of the symmetric branch there (one corrector solve by the engine).  An asymmetric
    one: central differences of G over the states solved at ℓ ± δ (:data:`ENERGY_DELTAS`)
    from it, because the tangent at a single state is bordered by dℓ alone there, which is
    singular at the branch point and ill-conditioned near it."""
    if result.problem.rod is None or _is_free(result):
        return math.nan
    ell = float(result.problem.rod)
    symmetric = asymmetry(result.geometry) <= ASYMMETRY_THRESHOLD
    problem = result.problem
    sysr = _RodSystem(
        problem, result.contour.n, tol, problem.gauge, "symmetric" if symmetric else "full"
    )
    x0 = sysr.x_of(result)
    if symmetric:
        b = continue_branch(sysr.system, x0, ell, sysr.settings(max_steps=0))
        return math.nan if b.last is None else tangent_force_energy(sysr, b.last.x, b.last.tangent)
    for delta in ENERGY_DELTAS:
        g = []
        for sign in (-1.0, 1.0):
            x = sysr.solve_at(x0, ell + sign * delta)
            if x is None or not sysr.force(x) > 0.0:
                break
            g.append(shape_free_energy(problem, Geometry(*sysr.unpack(x)[:2])))
        if len(g) == 2:
            return (g[1] - g[0]) / delta  # 2 (G+ − G−)/(2δ)
    return math.nan


def stability_record(result: Result) -> dict:
    """Growth rates of a converged rod state (:func:`vesicle.solvers.sectors.linear_stability`),
    both mirror sectors: ``growth_rate``, ``growth_rate_symmetric``,
    ``growth_rate_antisymmetric`` (NaN at a mirror-asymmetric state, whose modes have no
    parity) and ``stable`` (1, 0, −1 undecided).  A released rod (f = 0) is analysed as
    the free vesicle: its poles are not held."""
    problem = result.problem
    if _is_free(result):
        problem = replace(problem, rod=None)
        lam = {k: v for k, v in result.multipliers.items() if k != "rod_force"}
        result = replace(result, problem=problem, multipliers=lam)
    try:
        st = linear_stability(result)
    except CALLBACK_ERRORS:
        return {"stable": -1}
    return {
        "growth_rate": st.growth_rate,
        "growth_rate_symmetric": st.growth_rate_symmetric,
        "growth_rate_antisymmetric": st.growth_rate_antisymmetric,
        "stable": st.stable,
    }


def _mirrored(result: Result) -> Result:
    """The mirror image of a state about its mid-plane (node i ↔ N − i, z → −z)."""
    c = result.contour
    contour = Contour(c.rho[::-1].copy(), -c.z[::-1])
    lam = dict(result.multipliers)
    for k in CENTRE:
        if k in lam:
            lam[k] = -lam[k]
    return replace(result, contour=contour, multipliers=lam)


# --------------------------------------------------------------------------- continuation
# in ℓ by the engine (vesicle.numerics.continuation) on the filament system
# (vesicle.solvers.sectors)

#: the names of the test functions along a rod branch: the largest growth rate of each
#: mirror sector, the rod force (its zero: the free shape's pole distance, where the rod
#: starts to push) and :func:`protrusion_measure` (its zero: :data:`PROTRUSION_CRITERION`)
TESTS = ("growth_symmetric", "growth_antisymmetric", "force", "protrusion")

#: steps of the rod continuation in its arclength (ℓ and the rms node displacement); the
#: located points do not depend on the largest step (0.05 and 0.1 give them within the
#: location tolerance at v = 0.7, N = 120), the cost does (a third less with 0.1)
STEP_MAX = 0.1
STEP_MIN = 1e-6
#: bound on the error in ℓ of every located point
LOCATE_TOL = 1e-7
#: continuation points per run, at most
MAX_POINTS = 600
#: corrector iterations before a step is refused
_MAX_NEWTON = 8
#: tolerance of the gauge rows of a continuation point: the graded placement of the
#: adaptive gauge holds its rows only to round-off (a row's error moves nodes along the
#: contour, not the shape), which passes this on the shortest pole chords, from N ≈ 300
#: on, where :meth:`vesicle.model.gauge.Gauge.roundoff` takes over
GAUGE_ROW_TOL = 1e-8
#: the longest rod followed by the whole-branch runs
ELL_MAX = 6.0
#: ... or this far past the free pole distance, whichever is longer (small v: long
#: vesicles)
ELL_REACH = 2.2


class _RodSystem(FilamentSystem):
    r"""The steady rod problem at reduced volume v and N intervals as a
    :class:`vesicle.numerics.continuation.System` in λ = ℓ
    (:class:`vesicle.filaments.system.FilamentSystem`;
    the rod row is z_N − z_0 − ℓ), on mirror-symmetric states (``sector="symmetric"``)
    or on all states (``"full"``, the one-tube branch).  The multiplier takes either sign:
    a rod that only pushes is released where it turns negative (the free shape below the
    force zero, :mod:`vesicle.filaments.rod.branches`)."""

    def __init__(
        self, problem: Problem, n: int, tol: float, gauge: Gauge, sector: str = "symmetric"
    ):
        problem = replace(problem, rod=2.0, gauge=gauge)
        super().__init__(
            problem,
            n,
            tol,
            param="rod",
            load="rod_force",
            sector=sector,
            gauge_tol=GAUGE_ROW_TOL,
        )

    def force(self, x: np.ndarray) -> float:
        return float(self.unpack(x)[2]["rod_force"]) / FORCE_UNIT

    def force_slope(self, p: Point) -> float:
        """A test function: d f/dσ along the run at the point p (the multiplier's
        component of the unit tangent, in force units); its zero on a run with dℓ/dσ > 0
        is a maximum or minimum of the force in ℓ."""
        if not hasattr(self, "_load_col"):
            row = self.qy.tocsr()[self.i_load]
            self._load_col = (int(row.indices[0]), float(row.data[0])) if row.nnz else None
        if self._load_col is None:
            return math.nan
        k, c = self._load_col
        return c * float(p.tangent[k]) / FORCE_UNIT

    def tests(self, stability: bool = True) -> dict:
        """The test functions of :data:`TESTS` (without the growth rates if not
        ``stability``; on all states ``growth``, the largest growth rate of every mode,
        instead of the two sectors')."""
        out = {
            "force": lambda p: self.force(p.x),
            "protrusion": lambda p: protrusion_measure(Geometry(*self.unpack(p.x)[:2])),
        }
        if stability and self.sector == "full":
            # an asymmetric state's modes have no parity: the largest growth rate of all
            out["growth"] = self.rate_test("growth_rate")
        elif stability:
            out["growth_symmetric"] = self.rate_test("growth_rate_symmetric")
            out["growth_antisymmetric"] = self.rate_test("growth_rate_antisymmetric")
        return out

    def scalars(self, geo: Geometry, lam: dict) -> dict[str, float]:
        """The rod's multiplier, the protrusion measure and the asymmetry of a point."""
        return {
            "force_multiplier": float(lam["rod_force"]) / FORCE_UNIT,
            "protrusion": protrusion_measure(geo),
            "asymmetry": asymmetry(geo),
        }

    def settings(self, **kw) -> Settings:
        """The continuation settings of the rod (module docstring), updated by ``kw``."""
        return self.stepped_settings(STEP_MAX, STEP_MIN, LOCATE_TOL, MAX_POINTS, _MAX_NEWTON, **kw)


def _lobe_c2(rho: np.ndarray, c2: np.ndarray) -> float:
    """min C2 over the nodes 3..i of one side, i the first local maximum of ρ from the
    pole (the widest parallel of the pole's lobe); NaN if that lobe has no such node."""
    half = len(rho) // 2
    drop = np.flatnonzero(np.diff(rho[: half + 1]) < 0.0)
    i_max = int(drop[0]) if drop.size else half
    return float(np.min(c2[3 : i_max + 1])) if i_max > 3 else math.nan


def protrusion_measure(geo: Geometry) -> float:
    """The test function of :data:`PROTRUSION_CRITERION`: the smaller over the two poles
    of min C2 between the pole (from node 3) and the widest parallel of its lobe.

    Positive while the meridian is convex from the pole to the lobe's widest parallel; it
    turns negative where a concave foot appears there, the foot of a tube (the neck of
    :func:`protrusions` with threshold 0, without the shape conditions)."""
    a = _lobe_c2(geo.rho, geo.c2)
    b = _lobe_c2(geo.rho[::-1], geo.c2[::-1])
    return float(min(a, b))


#: how ``ell_protrusion`` is defined (stated in the output of ``vesicle boundaries rod``)
PROTRUSION_CRITERION = (
    "the first rod length on the symmetric branch at which the meridian between a pole and "
    "the widest parallel of its lobe becomes concave (min of the meridional curvature C2 "
    "over the nodes from 3 to that parallel crosses zero: the foot of a tube appears), "
    "located as a zero of that minimum by the continuation"
)

#: the pulling start of the symmetric run: this far below the free pole distance, so that
#: the force zero (the free shape) is located on the branch, not assumed
PULL_START = 0.05


def rod_problem(
    v: float | None = None,
    pressure: float | None = None,
    *,
    c0: float = 0.0,
    gauge: Gauge = POINT_LOAD_GAUGE,
) -> Problem:
    """The rod's problem without its length: fixed area and volume (``v``) or fixed area
    and pressure (``pressure``, v None)."""
    if v is None:
        if pressure is None:
            raise ParameterError("v", v, "give v in (0, 1] or a pressure")
        return Problem(
            mode="area_pressure", pressure=check_finite("pressure", pressure), c0=c0, gauge=gauge
        )
    if pressure is not None:
        raise ParameterError("pressure", pressure, "only with v=None (area and pressure)")
    v = check_range("v", v, 0.0, 1.0, lo_open=True)
    return Problem(mode="area_volume", v=v, c0=c0, gauge=gauge)


def symmetric_run(
    v: float | None = None,
    n: int = 120,
    *,
    pressure: float | None = None,
    c0: float = 0.0,
    problem: Problem | None = None,
    tol: float = DEFAULT_TOL,
    gauge: Gauge = POINT_LOAD_GAUGE,
    ell_max: float | None = None,
    max_wall: float = 1800.0,
    stability: bool = True,
    targets: Sequence[float] = (),
    force_maximum: bool = False,
    free: Result | None = None,
):
    """The symmetric branch in ℓ by pseudo-arclength continuation (through its folds) from
    just below the free pole distance (the rod pulling, :data:`PULL_START`) to ``ell_max``
    (default the longer of :data:`ELL_MAX` and the free pole distance + :data:`ELL_REACH`),
    with the test functions :data:`TESTS` located (and ``force_slope``, whose zero is the
    maximum of the force, with ``force_maximum``) and a state solved at every rod length
    of ``targets`` the branch crosses.

    The problem is ``problem`` (its rod length ignored), or the one of
    :func:`rod_problem` (``v`` or ``pressure``, ``c0``, ``gauge``); ``free``, if given, is
    its relaxed free shape.  Returns (system, free Result,
    :class:`vesicle.numerics.continuation.Branch`)."""
    t0 = time.perf_counter()
    if problem is None:
        problem = rod_problem(v, pressure, c0=c0, gauge=gauge)
    problem = replace(problem, rod=None)
    if free is None:
        free = _free_state(problem, "prolate", n, None, tol, max_wall)
    if not free.converged:
        raise ArithmeticError(f"free shape not found: {free.message}")
    sysr = _RodSystem(problem, n, tol, problem.gauge)
    sysr.stability_on = stability
    sysr.deadline = t0 + max_wall
    ell0 = free.geometry.pole_distance - PULL_START
    if ell_max is None:
        ell_max = max(ELL_MAX, free.geometry.pole_distance + ELL_REACH)
    # the pulling start by the pseudo-transient solver (the free shape's nodes are placed
    # for free poles; Newton alone may not reach the graded placement of a loaded pole)
    lam0 = {**free.multipliers, "rod_force": 0.0}
    start = fast(replace(sysr.problem, rod=ell0), free.contour, tol=tol, multipliers=lam0)
    if not start.converged:
        raise ArithmeticError(f"no converged start at ell={ell0:.10g}: {start.message}")
    tests = sysr.tests(stability)
    if force_maximum:
        tests["force_slope"] = sysr.force_slope
    #: the settings of the run, for a continuation of it (:func:`_continued_run`)
    sysr.run_settings = sysr.settings(
        direction=1,
        lam_min=ell0 - 1e-9,
        lam_max=float(ell_max),
        targets=tuple(float(t) for t in targets if ell0 < t < ell_max),
    )
    branch = continue_branch(
        sysr.system,
        sysr.x_of(start),
        ell0,
        sysr.run_settings,
        tests=tests,
        check=sysr.check,
        reduce=sysr.reduce,
    )
    return sysr, free, branch


def _full_point(sym: _RodSystem, full: _RodSystem, p: Point) -> Point:
    """A point of the symmetric system lifted into the whole space (x, tangent, F_x)."""
    x = full.pack(*sym.unpack(p.x))
    t_x = sym.lift(p.tangent[:-1])
    tangent = np.append(t_x, p.tangent[-1])
    jac, f_lam = full.system.linearise(x, p.lam)
    return Point(
        x=x,
        lam=p.lam,
        tangent=tangent,
        row=np.append(full.x_weight**2 * t_x, tangent[-1]),
        jac=jac,
        f_lam=f_lam,
        orientation=p.orientation,
        newton=0,
        s=0.0,
    )


def one_tube_run(
    sym: _RodSystem,
    at: SpecialPoint,
    *,
    amplitude: float = 0.05,
    ell_min: float = 0.0,
    ell_max: float = ELL_MAX,
    max_wall: float = 1800.0,
    stability: bool = True,
    targets: Sequence[float] = (),
    specials: bool = True,
):
    """The one-tube branch from the symmetric branch point ``at`` (a zero of the
    antisymmetric growth rate): :func:`vesicle.numerics.continuation.switch_branch` along the null
    vector of F_x in the mirror-antisymmetric sector, on the whole space, through its
    folds to ``ell_min`` or ``ell_max``, a point solved at every rod length of
    ``targets`` the branch crosses.  With ``specials`` the folds, the branch points and
    the zeros of the test functions (:meth:`_RodSystem.tests`) are located on the way;
    without, only the targets are solved (and the stored scalars are the times of the
    points).  The spontaneous curvature is that of ``sym`` (:func:`symmetric_run`'s
    ``c0``).  Returns (full system, Branch)."""
    full = _RodSystem(sym.problem, sym.n, sym.tol, sym.gauge, sector="full")
    full.stability_on = stability and specials
    full.deadline = time.perf_counter() + max_wall
    p = _full_point(sym, full, at.point)
    phi = null_vector(p.jac, full.qy_anti, full.qe_anti)
    settings = full.settings(
        lam_min=float(ell_min),
        lam_max=float(ell_max),
        targets=tuple(float(t) for t in targets),
        detect_folds=specials,
        detect_branch_points=specials,
    )
    branch = switch_branch(
        full.system,
        p,
        settings,
        amplitude=amplitude,
        phi=phi,
        tests=full.tests(stability) if specials else None,
        check=full.check,
        reduce=full.reduce if specials else _clock,
    )
    return full, branch


def _clock(x: np.ndarray, ell: float) -> dict[str, float]:
    """The reduction of a run that stores only when each point was accepted."""
    return {"time": time.perf_counter()}
