r"""A rigid rod inside the vesicle (Sec. 3): the poles pushed apart to a separation ℓ.

Protocol (the paper's)
    The rod pushes the two poles outward with equal point forces F δ0 (Eq. 12) until their
    separation z_N − z_0 reaches ℓ; a vesicle longer than the rod feels no force (f ≥ 0).
    In :class:`vesicle.dynamics.Problem` the separation is held by the multiplier
    ``rod_force`` (F in κ/R0); this module releases the rod (F = 0, the free vesicle) where
    it would have to pull (:func:`_pushing`; the generic solvers know nothing of it).
    Equilibria are found by pseudo-arclength continuation in ℓ from the free shape
    (:mod:`vesicle.continuation` on :class:`_RodSystem`, a
    :class:`vesicle.mirror.FilamentSystem`), each requested ℓ solved exactly where the
    branch crosses it; a point the continuation does not reach is solved from the last
    good state, and one that still fails is recorded with its status.  Every converged
    point carries its growth rates in both mirror sectors (:func:`stability_record`).

Whole branches (:func:`symmetric_run`, :func:`one_tube_run`)
    The symmetric branch is followed on the mirror-symmetric states from just below the
    free pole distance (the rod pulling) to :data:`ELL_MAX`, with the test functions
    :data:`TESTS` located; the one-tube branch is switched onto at the branch point (the
    zero of the antisymmetric growth rate) along the antisymmetric null vector.
    :func:`vesicle.boundaries.rod_boundaries` reads the boundaries off these.

The force (all as f = F R0/(4πκ))
    ``force``
        the estimate that converges: ``force_energy`` below where the rod pushes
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
        f = 2 dG/dℓ (G in 8πκ) along the branch: on the symmetric branch G on the
        shapes x ± δ x_ℓ of the branch tangent x_ℓ (one solve with the Jacobian at the
        point), δ = :data:`TANGENT_DELTA`; on the one-tube branch central differences
        over two states solved at ℓ ± δ, δ the first of :data:`ENERGY_DELTAS` at which
        both solves converge (:func:`_energy_force`).
        G is the bending energy E at fixed area and volume, and E + pV/(8π) at fixed
        area and imposed pressure (:func:`free_energy`; the work of the rod goes into both).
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
        E + σA + pV, the σ that :mod:`vesicle.dynamics` reports; in the paper's Eq.-5
        tension σ′ = σ + C0²/2 the bracket reads ½H(C1 − C2) sin ψ + σ′ sin ψ and the
        spontaneous curvature adds −κC0 sin²ψ/ρ.  The quantity equals zero on a free
        vesicle and F between two poles loaded by ±F; near a pole it reduces to
        −ρ ∂_s H = F/(2πκ), the content of Eqs. 13–14 (the C0 terms vanish there as
        ρ² log ρ), and on a long tube of radius R at P = 0 (where σ + C0²/2 = 1/(2R²)) to
        the tether force 2πκ(1/R − C0).  It is evaluated on the smooth
        body of the vesicle (median over the nodes with ρ ≥ ρ_max/2), far from the singular
        poles.  It converges with N to the limit of 2 dE/dℓ, more slowly where thin tubes
        meet the body through narrow necks; the multiplier carries a
        resolution-independent bias of about +10 % (+4 % on thin tubes) from the pole-node
        discretisation of δ0 (see ``docs/rod.md``).

Shape measures
    ``asymmetry``: the rms distance between node i and the mirror image of node N − i
    about the mid-plane z_m = (z_0 + z_N)/2, divided by ℓ (nodes are equally spaced in
    arclength, so a mirror-symmetric shape maps node i to node N − i and gives 0).
    ``centroid_offset``: (z̄ − z_m)/ℓ with z̄ the area centroid, signed (negative: the bulb
    sits at the bottom).

Morphology (:data:`MORPHOLOGIES`)
    A *neck* seen from a pole is the first run, scanning from the pole (nodes 3 on), of at
    least two consecutive nodes with C2 < −:data:`NECK_C2` (a concave meridian; a single
    node below is the kink of a badly resolved junction, e.g. where a tube's cap meets its
    wall).  It sits where C2 falls below −NECK_C2, linearly between the nodes, so that its
    radius and height vary continuously with the shape and converge with N (read at the
    first node below the threshold, the aspect below jumps with that node: 1.496 / 1.574 /
    1.497 at N = 96 / 120 / 160 for v = 0.8, ℓ = 4, against 1.491 at every N read
    between the nodes).  The pole carries a *protrusion* when everything between the
    pole and that neck is thin, max ρ < :data:`TUBE_FRACTION` ρ_max, and long, axial
    extent ≥ :data:`TUBE_ASPECT` times the radius at the neck: a tube ending in a neck
    before the body.  (The waist of a free prolate at v = 0.7 is also concave, but the
    lobe before it is as wide as the vesicle; the conical tip that the point force raises
    on the bulb of a one-tube shape is concave at its foot, but about as long as it is
    wide.)  Then: ``free`` if the rod carries no force, ``elongated`` without
    protrusions, ``symmetric_protrusions`` with a tube at both poles and
    ``asymmetric_protrusion`` with one.

Asymmetric (one-tube) branch
    The fast path does not integrate the dynamics with unequal pole forces; it builds the
    state they lead to.  :func:`rod_branches` switches onto the one-tube branch at the
    symmetric branch's branch point (the first zero of its antisymmetric growth rate,
    located by continuation from the free shape) along the antisymmetric null vector, and
    follows it over the requested ℓ above it, each solved where the branch first crosses
    it; below the branch point the asymmetric init gives the symmetric state, which short
    rods give from any start (Sec. 3).  Where the switched branch is not followed (its
    run ends short or out of time), and everywhere if no symmetric record is unstable,
    the one-tube state comes from a separately seeded start (:func:`relax_rod` uses it
    too): :func:`bulb_tube_start`, a bulb holding the volume joined smoothly to a capped
    tube of radius 2(1 − v^{2/3})/ℓ′, Sec. 3, with area, volume and ℓ exact, relaxed by
    Newton at N = 60 and refined to N (:func:`refine`, Newton again at each doubling).
    It is kept if it is mirror-asymmetric and its axial force matches the multiplier to
    :data:`SEED_FORCE_MISMATCH` (an unresolved tube violates the first integral).  A
    seeded branch starts at its longest pushed rod (then shorter ones until a seed is
    kept) and follows the one-tube state down in ℓ, without symmetrisation, until it
    merges with the symmetric one, and up through the longer rods.  Where no one-tube
    state is found the result is the symmetric state.  ``one_tube_source`` records which
    (:data:`ONE_TUBE_SOURCES`).  The symmetric branch is followed with the contour
    symmetrised before every step, so round-off cannot break the mirror symmetry.
    ``method="explicit"`` instead runs the paper's explicit scheme, pushing the poles out
    in steps of :data:`EXPLICIT_RAMP` in ℓ and, for the asymmetric start, with pole forces
    (1 ± :data:`EXPLICIT_KICK`) F during that push; a start longer than the rod is first
    relaxed with free poles.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import replace
from functools import lru_cache

import numpy as np
import xarray as xr
from scipy.interpolate import CubicSpline
from scipy.optimize import brentq

from .continuation import (
    CALLBACK_ERRORS,
    Point,
    Settings,
    SpecialPoint,
    continue_branch,
    null_vector,
    switch_branch,
)
from .dynamics import CENTRE, Problem
from .errors import ParameterError, check_choice, check_finite, check_range
from .gauge import DEFAULT as DEFAULT_GAUGE
from .gauge import EQUAL as EQUAL_GAUGE
from .gauge import POINT_LOAD as POINT_LOAD_GAUGE
from .gauge import Gauge
from .geometry import Contour, Geometry
from .io import provenance, status_attrs, status_code, var
from .limits import check_rod_length
from .mirror import FilamentSystem, linear_stability, stability_attrs
from .shapes import INIT_NAMES, check_n, initial_shape, resample
from .solvers import DEFAULT_TOL, Result, explicit, fast, unsolved
from .units import AREA_SPHERE, FORCE_UNIT

__all__ = [
    "BRANCH_INITS",
    "CRITERIA",
    "EQ15_NODES",
    "MORPHOLOGIES",
    "ONE_TUBE_METHODS",
    "ONE_TUBE_SOURCES",
    "analyse",
    "asymmetry",
    "axial_force",
    "bulb_tube_start",
    "centroid_offset",
    "classify",
    "critical_length",
    "critical_lengths",
    "eq15_force",
    "free_energy",
    "morphology_attrs",
    "protrusions",
    "refine",
    "relax_rod",
    "rod_branch",
    "rod_branches",
    "stability_record",
    "tube_measures",
]

#: morphology names, stored as their index (flag_values / flag_meanings)
MORPHOLOGIES = ("free", "elongated", "symmetric_protrusions", "asymmetric_protrusion")

#: starts accepted by :func:`rod_branch`
BRANCH_INITS = ("symmetric", "asymmetric")

#: criteria of :func:`critical_length`
CRITERIA = ("curvature", "lines", "neck")

#: nodes (counted from each pole) whose radii ρ1, ρ2 enter Eq. 15
EQ15_NODES = (1, 2)

#: a converged state whose force estimates disagree by more than this fraction of the force
#: is ``unresolved`` (:func:`resolution`): at N = 120 the axial first integral and
#: 2 dG/dℓ agree within 1e-2 up to v = 0.9 (median 2e-4) and the first integral varies
#: along the meridian by less than 1e-2 of the force; thin tubes at v ≥ 0.925 break both
RESOLUTION_TOL = 0.02

#: half-width (in ℓ) of the central difference of G along the branch tangent for 2 dG/dℓ
#: on the symmetric branch, and between two solved states on the one-tube branch
TANGENT_DELTA = 1e-4
ENERGY_DELTA = 0.01

#: the smaller half-widths tried in turn where a solve at ℓ ± ENERGY_DELTA fails (at
#: v = 0.95, ℓ = 7, N = 240 the one-tube state at ℓ ± 0.01 collapses in the Newton
#: iteration; ± 0.003 and ± 0.001 give 36.98909 and 36.98900)
ENERGY_DELTAS = (ENERGY_DELTA, 0.003, 0.001)

#: iteration budgets of one continuation step and of a one-tube seed (Newton from a
#: neighbouring state needs 10–30; a step that has not converged by then is halved)
CONTINUATION_MAX_STEPS = 150
#: the fallback solve toward a rod length the continuation could not reach
#: (:func:`_solve_stepped`): its largest step in ℓ, and how often in a row it is halved
FALLBACK_STEP = 0.1
FALLBACK_HALVINGS = 4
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

#: how :func:`rod_branches` obtains the one-tube branch: ``switch`` (at the symmetric
#: branch point, the seeded start where the switched branch is not followed) or ``seed``
#: (the seeded start only)
ONE_TUBE_METHODS = ("switch", "seed")
#: where the state of an asymmetric point comes from (the values of ``one_tube_source``)
ONE_TUBE_SOURCES = ("symmetric_state", "switched_branch", "seeded_start")
#: the switch onto the one-tube branch: the W-distance of its first point from the branch
#: point along the antisymmetric null vector (here and in :mod:`vesicle.boundaries`)
SWITCH_AMPLITUDE = 0.02


# --------------------------------------------------------------------------- validation


def _check_ell(ell: object) -> float:
    """ℓ > 0 and finite (:func:`vesicle.limits.check_rod_length`), and ≤ 100 as in Problem."""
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
    σ and p the multipliers of :mod:`vesicle.dynamics` (σ that of Eq. 1); constant along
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
        "long_name": "morphology: free (rod not touching), elongated (no neck), "
        "symmetric_protrusions (a tube at both poles), asymmetric_protrusion (one tube)",
        "units": "1",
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
    its limit and 2 dG/dℓ 0.08 % above it; at v ≤ 0.9 both are within 1.5e-4 (README)."""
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


# --------------------------------------------------------------------------- continuation


class _State:
    """A point of a branch: the result, its contour and multipliers."""

    def __init__(self, result: Result, ell: float):
        self.result = result
        self.ell = ell
        self.contour = result.contour
        self.multipliers = dict(result.multipliers)
        self.multipliers.setdefault("rod_force", 0.0)


def _valid(result: Result, ell: float) -> bool:
    """A converged state consistent with the rod: held at ℓ, or free and longer than ℓ."""
    if not result.converged:
        return False
    pd = result.geometry.pole_distance
    if result.multipliers.get("rod_force", 0.0) > 0.0:
        return abs(pd - ell) <= 1e-8 * max(1.0, ell)
    return pd >= ell * (1.0 - 1e-9)


def _failed(problem: Problem, contour: Contour, exc: Exception) -> Result:
    """A Result recording that a solve raised (the branch goes on)."""
    return unsolved(problem, contour, "failed", f"{type(exc).__name__}: {exc}")


def _fast(problem: Problem, contour: Contour, pushing: bool = True, **kw) -> Result:
    """:func:`vesicle.solvers.fast` with a rod that only pushes (:func:`_pushing`; or, with
    ``pushing=False``, held whatever the sign of its force), an exception turned into a
    ``failed`` Result."""
    try:
        res = fast(problem, contour, **kw)
        return _pushing(problem, contour, res, **kw) if pushing else res
    except (ArithmeticError, ValueError, RuntimeError, np.linalg.LinAlgError) as exc:
        return _failed(problem, contour, exc)


def _pushing(problem: Problem, contour: Contour, res: Result, **kw) -> Result:
    """The rod only pushes: a solve that converged with a pulling multiplier, or failed
    from a start longer than the rod, is replaced by the free vesicle (:func:`_release`)
    if that is longer than the rod."""
    if problem.rod is None or kw.get("dt_fixed"):
        return res
    pulled = res.converged and res.multipliers.get("rod_force", 0.0) < 0.0
    squeezed = not res.converged and contour.geometry().pole_distance > problem.rod
    if not (pulled or squeezed):
        return res
    released = _release(problem, contour, tol=kw.get("tol", DEFAULT_TOL), **_budget(kw))
    released.wall_time += res.wall_time
    return released if (pulled or released.converged) else res


def _budget(kw: dict) -> dict:
    return {k: kw[k] for k in ("max_steps",) if k in kw}


def _release(problem: Problem, contour: Contour, *, tol: float, **kw) -> Result:
    """The free vesicle, for a rod shorter than its free pole distance (force 0); status
    ``failed`` if the free vesicle found is shorter than the rod."""
    free = fast(replace(problem, rod=None), contour, tol=tol, **kw)
    free.problem = problem
    free.multipliers["rod_force"] = 0.0
    free.message = "rod shorter than the free vesicle: no force"
    if free.converged and free.geometry.pole_distance < problem.rod * (1.0 - 1e-9):
        free.status = "failed"
        free.message = (
            f"the pulling force was negative but the free vesicle found is shorter "
            f"({free.geometry.pole_distance:.6g}) than the rod ({problem.rod:.6g})"
        )
    return free


def _start(
    sysr: _RodSystem, problem: Problem, state: _State, tol: float, max_wall: float
) -> Result:
    """The state held at ``state.ell`` (pulled or pushed) by the pseudo-transient solver, as
    a start of a continuation on ``sysr`` (the contour symmetrised on the symmetric sector):
    a shape relaxed for free poles has its nodes placed for them, which Newton alone may
    not move to a loaded pole's grading."""
    symmetric = sysr.sector == "symmetric"
    return _solve(problem, state, state.ell, symmetric, tol, max_wall, pushing=False)


def _follow(
    problem: Problem,
    state: _State,
    targets: Sequence[float],
    *,
    symmetric: bool,
    tol: float,
    max_wall: float,
) -> tuple[dict[float, tuple[_State, int]], Result | None]:
    """Continue from ``state`` through the rod lengths ``targets`` (all on one side of
    ``state.ell``) by the continuation engine (pseudo-arclength, each target solved
    exactly where the branch crosses it), on mirror-symmetric states if ``symmetric``
    (the contour is projected on them), else on all states.

    Returns ({ℓ: (state, corrector iterations)} of the targets reached, the failed last
    attempt or None); the run ends at the farthest target, or where it cannot go on.
    A held state whose force has turned negative is returned as it is (the caller
    releases the rod)."""
    targets = sorted({float(t) for t in targets})
    if not targets:
        return {}, None
    t0 = time.perf_counter()
    n = state.contour.n
    sysr = _RodSystem(problem, n, tol, problem.gauge, "symmetric" if symmetric else "full")
    sysr.deadline = t0 + max_wall
    start = _start(sysr, problem, state, tol, max_wall)
    if not start.converged:
        return {}, replace(start, problem=replace(problem, rod=targets[0]))
    x0 = sysr.x_of(start)
    out: dict[float, tuple[_State, int]] = {}
    here = [t for t in targets if abs(t - state.ell) <= 1e-12 * max(1.0, t)]
    for t in here:
        out[t] = (_State(sysr.result(x0, state.ell, start.steps), t), start.steps)
    rest = [t for t in targets if t not in here]
    if not rest:
        return out, None
    up = rest[-1] > state.ell
    bound = rest[-1] if up else rest[0]
    settings = sysr.settings(
        direction=1 if up else -1,
        targets=tuple(rest),
        lam_min=-math.inf if up else bound,
        lam_max=bound if up else math.inf,
        detect_branch_points=False,
        max_steps=MAX_POINTS,
    )
    branch = continue_branch(sysr.system, x0, state.ell, settings, check=sysr.check)
    for q in branch.special:
        if q.kind in ("target", "bound") and q.status == "located":
            t = min(rest, key=lambda e, q=q: abs(e - q.lam))
            if abs(t - q.lam) <= 1e-9 * max(1.0, t) and t not in out:
                res = sysr.result(q.x, t, q.point.newton, time.perf_counter() - t0)
                out[t] = (_State(res, t), q.point.newton)
    if len(out) == len(targets):
        return out, None
    last = branch.last
    if last is None:
        failed = replace(start, status="not_converged", message=branch.message)
    else:
        failed = sysr.result(last.x, last.lam)
        failed.status = "not_converged"
        failed.message = f"continuation ended: {branch.message}"
    missing = next(t for t in (targets if up else targets[::-1]) if t not in out)
    failed.problem = replace(problem, rod=missing)
    return out, failed


def _solve(
    problem: Problem,
    state: _State,
    ell: float,
    symmetric: bool,
    tol: float,
    wall,
    pushing: bool = True,
):
    """One solve at ℓ from a neighbouring state (:func:`_fast`; the rod only pushing
    unless ``pushing`` is False), the contour symmetrised if ``symmetric``."""
    contour = _symmetrised(state.contour) if symmetric else state.contour
    return _fast(
        replace(problem, rod=ell),
        contour,
        pushing,
        tol=tol,
        multipliers=dict(state.multipliers),
        max_wall=wall,
        max_steps=CONTINUATION_MAX_STEPS,
    )


def _solve_stepped(
    problem: Problem, state: _State, ell: float, symmetric: bool, tol: float, wall: float
) -> Result:
    """:func:`_solve` from ``state`` to ℓ in natural-parameter steps of at most
    :data:`FALLBACK_STEP`, halved on failure (at most :data:`FALLBACK_HALVINGS` times in
    a row) and regrown by 1.5 on success, each converged state the start of the next.  The
    fallback for a rod length the continuation could not reach (a failure on its way
    there, or steps it shrinks to nothing): short steps across a failing stretch converge
    where a long jump diverges.  Returns the result at ℓ, or the last failed attempt."""
    t0 = time.perf_counter()
    step = FALLBACK_STEP
    smallest = FALLBACK_STEP * 0.5**FALLBACK_HALVINGS
    while True:
        remaining = wall - (time.perf_counter() - t0)
        gap = ell - state.ell
        target = ell if abs(gap) <= step else state.ell + math.copysign(step, gap)
        res = _solve(problem, state, target, symmetric, tol, max(remaining, 1e-3))
        if _valid(res, target):
            if target == ell:
                return res
            state = _State(res, target)
            step = min(FALLBACK_STEP, 1.5 * step)
            continue
        step *= 0.5
        if step < smallest or time.perf_counter() - t0 >= wall:
            return res


def _advance(
    problem: Problem,
    state: _State,
    target: float,
    *,
    symmetric: bool,
    tol: float,
    max_wall: float,
) -> tuple[_State, Result | None]:
    """:func:`_follow` to one rod length: (the state there, or the last good one, and the
    failed attempt or None).  Where the continuation ends short of the target, the target
    is solved from the last point it reached (:func:`_solve_stepped`), as a branch does
    for a rod length it could not reach."""
    t0 = time.perf_counter()
    reached, failed = _follow(
        problem, state, [target], symmetric=symmetric, tol=tol, max_wall=max_wall
    )
    if target in reached:
        return reached[target][0], None
    last = state
    if failed is not None and np.all(np.isfinite(failed.contour.rho)):
        last = _State(failed, failed.geometry.pole_distance)
    remaining = max_wall - (time.perf_counter() - t0)
    if remaining > 0:
        res = _solve_stepped(problem, last, target, symmetric, tol, remaining)
        if _valid(res, target):
            return _State(res, target), None
    return state, failed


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
    the nodes placed by ``gauge`` (:meth:`vesicle.gauge.Gauge.place`), scaled to area 4π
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


def _one_tube(problem: Problem, n: int, v: float, ell: float, tol: float, max_wall: float):
    """Newton from :func:`bulb_tube_start` at ℓ (relaxed at N = _SEED_N with equal
    chords, whose Newton iteration tolerates the rough start, then refined to N with the
    problem's gauge); the state if it is one-tube, else None."""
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
    if res.contour.n == n and _valid(res, ell) and asymmetry(res.geometry) > ASYMMETRY_THRESHOLD:
        f = res.multipliers.get("rod_force", 0.0) / FORCE_UNIT
        ax, _ = _axial_summary(res)
        if math.isfinite(ax) and abs(ax - f) <= SEED_FORCE_MISMATCH * max(f, 0.1):
            return res
    return None


# --------------------------------------------------------------------------- one point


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
    problem : a :class:`~vesicle.dynamics.Problem` with ``rod`` = ℓ (modes ``area_volume``
        or ``area_pressure``).
    init : start, one of ``sphere``, ``prolate``, ``oblate`` (mirror-symmetric; followed
        with symmetrisation) or ``asymmetric`` (the one-tube branch where it exists, else the
        symmetric state).
    n : number of grid intervals N.
    method : ``fast`` (continuation in ℓ from the relaxed free shape, Newton at every step)
        or ``explicit`` (the paper's explicit scheme: the poles pushed out stage by stage,
        with unequal pole forces during the push for ``asymmetric``; slow, meant for small N).
    init_v : reduced volume of the start shape (default: the problem's v, or 0.9).
    tol : steady-state tolerance on max |v_n|.
    max_wall : wall-time budget in seconds.

    Returns
    -------
    :class:`vesicle.solvers.Result`; a rod shorter than the free vesicle gives the free
    shape with ``rod_force`` 0.
    """
    if problem.rod is None:
        raise ParameterError("rod", None, "relax_rod needs a problem with a rod length ell")
    ell = _check_ell(problem.rod)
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
    # the pear of ``asymmetric`` relaxes to whichever free shape is nearest (at v = 0.95
    # an oblate one the rod cannot push); the symmetric stage starts from the prolate, as
    # the sweep's branches do, and the one-tube state is seeded on its own below
    free_init = "prolate" if init == "asymmetric" else init
    free = _free_state(problem, free_init, n, init_v, tol, max_wall)
    if not free.converged:
        return replace(free, problem=problem, message=f"free shape: {free.message}")
    free_len = free.geometry.pole_distance
    if ell <= free_len:
        return _as_rod_result(free, problem)
    remaining = max_wall - (time.perf_counter() - t0)
    start = _State(_as_rod_result(free, problem), free_len)
    state, failed = _advance(
        problem, start, ell, symmetric=True, tol=tol, max_wall=max(remaining, 1e-3)
    )
    out = failed if failed is not None else _pushed(problem, state.result, tol)

    def left() -> float:
        return max_wall - (time.perf_counter() - t0)

    seq, sequenced = None, False  # the grid-sequenced state, computed at most once
    if init == "asymmetric":
        # the one-tube state: from the seeds, else from the one on N/2, else on the branch
        # switched at the branch point
        v = problem.v if problem.v is not None else out.geometry.reduced_volume
        if math.isfinite(v) and 0.0 < v < 1.0 and left() > 0:
            one = _relax_one_tube(problem, n, v, ell, free_len, tol, left())
            if one is None and left() > 0:
                seq, sequenced = _sequenced(problem, init, n, init_v, tol, left()), True
                if seq is not None and asymmetry(seq.geometry) > ASYMMETRY_THRESHOLD:
                    one = seq
            if one is None and left() > 0:
                one = _switched_one_tube(problem, free, ell, tol, left())
            if one is not None:
                out = one
    if not out.converged and left() > 0:
        if not sequenced:
            seq = _sequenced(problem, init, n, init_v, tol, left())
        if seq is not None:
            out = seq
    out.wall_time = time.perf_counter() - t0
    return out


#: the coarsest grid :func:`_sequenced` starts from
SEQUENCE_MIN_N = 60


def _sequenced(problem, init, n, init_v, tol, max_wall) -> Result | None:
    """The state at ℓ on N from the one on N/2 (grid sequencing, the nested iteration of
    multigrid): :func:`relax_rod` at N/2, its contour resampled at N on the problem's
    gauge (:func:`refine`) and solved at ℓ; None if N/2 is below :data:`SEQUENCE_MIN_N` or
    odd, or a solve fails.  The fallback where the continuation from the free shape cannot
    go on at large N: at v = 0.95, N = 480 its predictor residuals just past the free
    length are 1e9 times the tolerance at steps of 1e-6 (pole chords of 1e-4), and it
    takes 600 steps without reaching ℓ = 7; from N = 240 one solve converges."""
    half = n // 2
    if half < SEQUENCE_MIN_N or half % 2:
        return None
    t0 = time.perf_counter()
    coarse = relax_rod(problem, init=init, n=half, init_v=init_v, tol=tol, max_wall=max_wall)
    remaining = max_wall - (time.perf_counter() - t0)
    if not coarse.converged or remaining <= 0:
        return None
    ell = float(problem.rod)
    if coarse.multipliers.get("rod_force", 0.0) <= 0.0:
        return None  # free at N/2: the continuation's answer at N stands
    placed = replace(coarse, contour=refine(coarse.contour, n, problem.gauge))
    symmetric = asymmetry(coarse.geometry) <= ASYMMETRY_THRESHOLD
    res = _solve(problem, _State(placed, ell), ell, symmetric, tol, remaining)
    if not _valid(res, ell):
        return None
    res = _pushed(problem, res, tol)
    return replace(res, message=f"{res.message}; from N = {half} (grid sequencing)".lstrip("; "))


#: spacing in ℓ of the symmetric states on which :func:`_switched_one_tube` looks for the
#: branch point (the sweep's grid spacing)
SWITCH_SEARCH_STEP = 0.1


def _switched_one_tube(problem, free: Result, ell: float, tol, max_wall) -> Result | None:
    """The one-tube state at ℓ on the branch switched onto at the symmetric branch point,
    as the sweep's asymmetric branch has it (:func:`_switched_branch`): the symmetric
    branch is sampled every :data:`SWITCH_SEARCH_STEP` from the free length to ℓ, the
    branch point located and the one-tube branch followed to ℓ; None if there is no branch
    point below ℓ or the run does not reach it.  At v = 0.95 the bulb-and-tube seeds do not
    converge, the switched branch does."""
    free_len = free.geometry.pole_distance
    count = math.floor((ell - free_len) / SWITCH_SEARCH_STEP)
    grid = [free_len + SWITCH_SEARCH_STEP * (k + 1) for k in range(count)]
    grid = sorted({round(e, 10) for e in grid if e < ell - 1e-9} | {ell})
    per_point = max_wall / (2 * len(grid) + 2)
    n = free.contour.n
    sym = _symmetric_branch(problem, free, grid, tol, per_point, derivative=False)
    switched, _, _ = _switched_branch(problem, free, grid, sym, n, tol, per_point, derivative=False)
    rec = switched.get(ell)
    if rec is None or "_state" not in rec:
        return None
    return rec["_state"].result


def _relax_one_tube(problem, n, v, ell, free_len, tol, max_wall) -> Result | None:
    """The one-tube state at ℓ, seeded at ℓ or, failing that, at ℓ − 0.5, ℓ − 1, ℓ + 0.5
    (seeds closer than 0.3 to the free length are skipped) and followed to ℓ; None if no
    seed leads to a one-tube state at ℓ."""
    t0 = time.perf_counter()
    for offset in _ONE_TUBE_SEED_OFFSETS:
        seed_ell = ell + offset
        remaining = max_wall - (time.perf_counter() - t0)
        if seed_ell < free_len + 0.3 or remaining <= 0:
            continue
        res = _one_tube(problem, n, v, seed_ell, tol, remaining)
        if res is None:
            continue
        remaining = max_wall - (time.perf_counter() - t0)
        state, failed = _advance(
            problem, _State(res, seed_ell), ell, symmetric=False, tol=tol, max_wall=remaining
        )
        if failed is None and asymmetry(state.result.geometry) > ASYMMETRY_THRESHOLD:
            return state.result
    return None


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


# --------------------------------------------------------------------------- branches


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


def branch_force_energy(result: Result, tol: float = DEFAULT_TOL, wall: float = 60.0) -> float:
    """2 dG/dℓ along the branch through a converged held state (:func:`_energy_force`,
    on the mirror-symmetric states if it is symmetric); NaN if the rod is released."""
    if result.problem.rod is None or _is_free(result):
        return math.nan
    symmetric = asymmetry(result.geometry) <= ASYMMETRY_THRESHOLD
    state = _State(result, float(result.problem.rod))
    return _energy_force(result.problem, state, symmetric, tol, wall)


@lru_cache(maxsize=8)
def _derivative_system(
    problem: Problem, n: int, tol: float, sector: str = "symmetric"
) -> _RodSystem:
    """The rod system of :func:`_energy_force` in one sector, built once per (problem
    without its rod length, N, tol, sector) rather than at every point of a branch (4 ms
    at N = 120).  Only its residual, Jacobian and Newton solves are used: no deadline is
    ever set on it."""
    return _RodSystem(problem, n, tol, problem.gauge, sector)


def _neighbour(problem, state: _State, sysf: _RodSystem, x0, ell: float, tol: float, wall):
    """The held state at ℓ next to ``state`` (``x0`` in the whole-space steady system
    ``sysf``) on its branch: Newton's method on ``sysf`` from x0 (a few sparse solves),
    or, if that fails, the pseudo-transient :func:`_solve`.  None if neither gives a held
    state at ℓ."""
    x = sysf.solve_at(x0, ell)
    if x is not None:
        res = sysf.result(x, ell)
        if _valid(res, ell) and res.multipliers.get("rod_force", 0.0) > 0.0:
            return res
    res = _solve(problem, state, ell, False, tol, wall) if wall > 0 else None
    return res if res is not None and _valid(res, ell) else None


def _energy_force(problem, state: _State, symmetric: bool, tol: float, wall: float) -> float:
    """2 dG/dℓ (G of :func:`free_energy`) along the branch through a converged state.

    On the mirror-symmetric states by the branch tangent
    (:meth:`vesicle.mirror.FilamentSystem.branch_derivative`, one solve with the
    Jacobian at the state, half-width :data:`TANGENT_DELTA`).  On all states (the
    one-tube branch) by central differences of G over two states solved at ℓ ± δ
    (:func:`_neighbour`; δ the first of :data:`ENERGY_DELTAS` at which both converge):
    there the Jacobian of the whole space has a small eigenvalue near the branch point
    (the mirror-antisymmetric direction, which the symmetric sector removes), so the
    tangent amplifies the round-off of the residual (at v = 0.95, ℓ = 3.6, N = 240 the
    tangent gave 10.59 to 11.33 on states converged to the same tolerance, against an
    axial force of 11.31)."""
    if symmetric:
        sysr = _derivative_system(replace(problem, rod=None), state.contour.n, tol)
        x = sysr.x_of(state.result)
        return 2.0 * sysr.branch_derivative(
            x, state.ell, lambda geo: shape_free_energy(problem, geo), h=TANGENT_DELTA
        )
    t0 = time.perf_counter()
    sysf = _derivative_system(replace(problem, rod=None), state.contour.n, tol, "full")
    x0 = sysf.x_of(state.result)
    for delta in ENERGY_DELTAS:
        energies = []
        for sign in (-1.0, 1.0):
            ell = state.ell + sign * delta
            left = wall - (time.perf_counter() - t0)
            res = _neighbour(problem, state, sysf, x0, ell, tol, left)
            if res is None:
                break
            energies.append(free_energy(res))
        if len(energies) == 2:
            return (energies[1] - energies[0]) / delta  # 2 (G+ − G−)/(2δ)
    return math.nan


def _point_record(result: Result, ell: float, wall: float, steps: int, f_energy: float):
    geo = result.geometry
    ok = bool(np.all(np.isfinite(geo.rho)) and np.all(np.isfinite(geo.z)))
    rec = {
        "status": result.status,
        "residual": result.residual,
        "steps": steps,
        "wall_time": wall,
        "sigma": result.sigma,
        "pressure": result.pressure,
        "force": math.nan,
        "force_multiplier": result.multipliers.get("rod_force", 0.0) / FORCE_UNIT,
        "force_energy": f_energy,
        "rho": geo.rho.copy(),
        "z": geo.z.copy(),
        "message": result.message,
    }
    a = None
    if ok and geo.pole_distance > 0:
        try:
            a = analyse(result, force_energy=f_energy)
        except (FloatingPointError, ValueError, ZeroDivisionError):
            a = None
    if a is not None and result.status == "converged":
        why = resolution(a["force_multiplier"], a["force_axial"], a["force_axial_spread"], f_energy)
        if why:
            rec["status"] = "unresolved"
            rec["message"] = f"unresolved at N = {geo.n}: {why}"
    if a is not None:
        for key in (
            "energy",
            "free_energy",
            "force_eq15",
            "rho1",
            "rho2",
            "force_axial",
            "force_axial_spread",
            "asymmetry",
            "centroid_offset",
            "morphology_code",
            "n_protrusions",
            "bulb_radius",
            "tube_radius",
            "tube_length",
            "tube_radius_sec3",
            "force",
        ):
            rec[key] = a[key]
        rec["pole_distance"] = a["pole_separation"]
        if rec["status"] != "converged":
            rec["morphology_code"] = -1  # the last state of a failed point is not classified
        rec["reduced_volume"] = geo.reduced_volume
    if rec["status"] == "converged" and ok:
        rec.update(stability_record(result))
    return rec


def stability_record(result: Result) -> dict:
    """Growth rates of a converged rod state (:func:`vesicle.mirror.linear_stability`),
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


def _pushed(problem: Problem, result: Result, tol: float) -> Result:
    """A held state whose rod would pull (f < 0) replaced by the free vesicle (the rod
    only pushes, :func:`_release`)."""
    if result.converged and result.multipliers.get("rod_force", 0.0) < 0.0:
        return _release(replace(problem, rod=result.problem.rod), result.contour, tol=tol)
    return result


def _symmetric_branch(problem, free: Result, ells, tol, max_wall_per_point, derivative=True):
    """Records of the symmetric branch at sorted ``ells`` (free below the free length),
    by one continuation run from the free shape (:func:`_follow`)."""
    free_len = free.geometry.pole_distance
    records = {}
    state = _State(_as_rod_result(free, problem), free_len)
    held = [ell for ell in ells if ell > free_len]
    for ell in ells:
        if ell <= free_len:
            t0 = time.perf_counter()
            res = _as_rod_result(free, replace(problem, rod=ell))
            records[ell] = _point_record(res, ell, time.perf_counter() - t0, 0, 0.0)
            records[ell]["_state"] = _State(res, ell)
    last = time.perf_counter()
    remaining = list(held)
    while remaining:
        reached, _ = _follow(
            problem,
            state,
            remaining,
            symmetric=True,
            tol=tol,
            max_wall=max_wall_per_point * len(remaining),
        )
        before = state
        for ell in remaining:
            if ell not in reached:
                # passed by the continuation but not solved there: one solve from the
                # last good state; else recorded with the solver's status and last state
                res = _solve_stepped(problem, before, ell, True, tol, max_wall_per_point)
                if not _valid(res, ell) and res.converged:
                    res = replace(res, status="failed", message="rod released below its length")
                if ell < max(reached, default=-math.inf) or not res.converged:
                    now = time.perf_counter()
                    records[ell] = _point_record(res, ell, now - last, res.steps, math.nan)
                    last = now
                    continue
                reached[ell] = (_State(res, ell), res.steps)
            new, newton = reached[ell]
            result = _pushed(problem, new.result, tol)
            fe = math.nan
            if derivative and result is new.result:
                fe = _energy_force(problem, new, True, tol, max_wall_per_point)
            now = time.perf_counter()
            records[ell] = _point_record(result, ell, now - last, newton, fe)
            records[ell]["_state"] = _State(result, ell)
            before, last = new, now
        done = [ell for ell in remaining if ell in records]
        if not done or done[-1] == remaining[-1]:
            break
        # the continuation ended short: it goes on from the last point reached
        state = before
        remaining = [ell for ell in remaining if ell > done[-1]]
    return records


def _seeded_branch(problem, ells, sym: dict, n, tol, max_wall_per_point, derivative=True):
    """Records of the one-tube states found from :func:`bulb_tube_start` at the pushed
    rod lengths of ``ells`` (only where one is found; the others are left out).

    A seed is tried at the largest pushed ℓ, then at shorter ones until one gives a
    one-tube state; the branch is followed from there down (until it ends or merges with
    the symmetric one) and up through the longer rods (until the continuation fails), by
    :func:`_follow` on all states.
    """
    records = {}
    pushed = [
        ell for ell in ells if sym[ell]["force_multiplier"] > 0 or sym[ell]["status"] != "converged"
    ]
    seed = None
    for ell in sorted(pushed, reverse=True):
        v = problem.v if problem.v is not None else sym[ell].get("reduced_volume", math.nan)
        if not (math.isfinite(v) and 0.0 < v < 1.0):
            continue
        t0 = time.perf_counter()
        res = _one_tube(problem, n, v, ell, tol, max_wall_per_point)
        if res is not None:
            seed = (_State(res, ell), time.perf_counter() - t0)
            break
    if seed is None:
        return records
    start, seed_wall = seed
    down = [e for e in sorted(pushed, reverse=True) if e <= start.ell]
    up = [e for e in sorted(pushed) if e > start.ell]
    for path in (down, up):
        t0 = time.perf_counter()
        reached, _ = _follow(
            problem,
            start,
            path,
            symmetric=False,
            tol=tol,
            max_wall=max_wall_per_point * max(len(path), 1),
        )
        last = t0
        for ell in path:  # in the order met, away from the seed
            if ell not in reached:
                break  # the one-tube branch ends or is lost
            state, newton = reached[ell]
            if asymmetry(state.result.geometry) <= ASYMMETRY_THRESHOLD:
                break  # it merges with the symmetric one
            fe = math.nan
            if derivative:
                fe = _energy_force(problem, state, False, tol, max_wall_per_point)
            now = time.perf_counter()
            wall = now - last + (seed_wall if ell == start.ell else 0.0)
            records[ell] = _point_record(state.result, ell, wall, newton, fe)
            records[ell]["on_one_tube_branch"] = 1
            records[ell]["one_tube_source"] = ONE_TUBE_SOURCES.index("seeded_start")
            last = now
    return records


def _branch_point(problem, free: Result, ells, sym: dict, n, tol, max_wall_per_point):
    """The first zero of the antisymmetric growth rate on the symmetric branch: (symmetric
    system, its located special point), or None.

    Looked for only if the rate is positive at one of the symmetric records.  The
    symmetric branch is then followed again from the free shape with that rate as a test
    function, up to the first record where it is positive, stopping at its first zero,
    located to :data:`LOCATE_TOL` in ℓ (as :func:`vesicle.boundaries.rod_boundaries`
    locates ``ell_branch_point``; the rate may turn negative again between the records,
    so they do not bracket the first zero)."""
    t0 = time.perf_counter()
    free_len = free.geometry.pole_distance
    pushed = [
        e
        for e in ells
        if e > free_len and sym[e]["status"] == "converged" and sym[e]["force_multiplier"] > 0
    ]
    rate = {e: float(sym[e].get("growth_rate_antisymmetric", math.nan)) for e in pushed}
    above = next((e for e in pushed if rate[e] > 0.0), None)
    if above is None:
        return None
    state = _State(_as_rod_result(free, problem), free_len)
    spanned = sum(e <= above for e in pushed)
    budget = max_wall_per_point * (spanned + 1)
    sysr = _RodSystem(problem, n, tol, problem.gauge)
    start = _start(sysr, problem, state, tol, budget)
    if not start.converged:
        return None
    sysr.deadline = t0 + budget
    name = "growth_antisymmetric"
    branch = continue_branch(
        sysr.system,
        sysr.x_of(start),
        state.ell,
        sysr.settings(
            direction=1,
            lam_min=state.ell - 1e-9,
            lam_max=above,
            stop_at=(name,),
            detect_branch_points=False,
        ),
        tests={name: sysr.rate_test("growth_rate_antisymmetric")},
        check=sysr.check,
    )
    zeros = branch.specials("zero", name)
    if not zeros or zeros[0].status != "located" or not branch.tests[name][0] < 0.0:
        return None
    return sysr, zeros[0]


def _mirrored(result: Result) -> Result:
    """The mirror image of a state about its mid-plane (node i ↔ N − i, z → −z)."""
    c = result.contour
    contour = Contour(c.rho[::-1].copy(), -c.z[::-1])
    lam = dict(result.multipliers)
    for k in CENTRE:
        if k in lam:
            lam[k] = -lam[k]
    return replace(result, contour=contour, multipliers=lam)


def _switched_branch(
    problem, free: Result, ells, sym: dict, n, tol, max_wall_per_point, derivative=True
):
    """Records of the one-tube branch switched onto at the symmetric branch point
    (:func:`_branch_point`, :func:`one_tube_run`) at the rod lengths of ``ells`` above it,
    each solved where the branch first crosses it, the bulb put at the bottom (mirrored
    if needed, as :func:`bulb_tube_start` has it); and the branch point's ℓ (NaN if
    there is none) with the run's message.  Rod lengths the run does not reach, or
    reaches with a state that is not held by a pushing rod, are left out."""
    t0 = time.perf_counter()
    found = _branch_point(problem, free, ells, sym, n, tol, max_wall_per_point)
    if found is None:
        return {}, math.nan, "no branch point on the symmetric branch"
    sysr, bp = found
    ell_bp = float(bp.lam)
    targets = [e for e in ells if e > ell_bp]
    if not targets:
        return {}, ell_bp, "no rod length above the branch point"
    full, one = one_tube_run(
        sysr,
        bp,
        amplitude=SWITCH_AMPLITUDE,
        ell_min=free.geometry.pole_distance,
        ell_max=max(targets),
        max_wall=max_wall_per_point * (len(targets) + 1),
        stability=False,
        targets=targets,
        specials=False,
    )
    times = one.reduced.get("time", np.zeros(0))
    records: dict = {}
    last = t0
    for q in one.special:
        if q.kind not in ("target", "bound") or q.status != "located":
            continue
        t = min(targets, key=lambda e, q=q: abs(e - q.lam))
        if abs(t - q.lam) > 1e-9 * max(1.0, t) or t in records:
            continue
        res = full.result(q.x, t, q.point.newton)
        if not _valid(res, t) or res.multipliers.get("rod_force", 0.0) <= 0.0:
            continue
        if centroid_offset(res.geometry) > 0.0:
            res = _mirrored(res)
        state = _State(res, t)
        fe = math.nan
        if derivative:
            fe = _energy_force(problem, state, False, tol, max_wall_per_point)
        found_at = float(times[q.index + 1]) if q.index + 1 < times.size else time.perf_counter()
        now = max(found_at, last)
        records[t] = _point_record(res, t, now - last, q.point.newton, fe)
        records[t]["on_one_tube_branch"] = 1
        records[t]["one_tube_source"] = ONE_TUBE_SOURCES.index("switched_branch")
        records[t]["_state"] = state
        last = now
    return records, ell_bp, one.message


def _switched_gaps(problem, switched: dict, missing, tol, max_wall_per_point, derivative):
    """(ℓ, record) of the rod lengths in ``missing`` that lie between two states of the
    switched run but that it did not locate (the corrector at fixed ℓ failed between two
    of its steps: v = 0.925, ℓ = 6.8, N = 120), each followed from the nearest state of
    the run (:func:`_follow` on all states); those not reached, or reached on a
    mirror-symmetric state, are left out."""
    found = sorted(e for e in switched if "_state" in switched[e])
    if len(found) < 2:
        return []
    out = []
    for ell in (e for e in missing if found[0] < e < found[-1]):
        near = min(found, key=lambda e, ell=ell: abs(e - ell))
        t0 = time.perf_counter()
        reached, _ = _follow(
            problem,
            switched[near]["_state"],
            [ell],
            symmetric=False,
            tol=tol,
            max_wall=max_wall_per_point,
        )
        if ell not in reached:
            continue
        state, newton = reached[ell]
        if asymmetry(state.result.geometry) <= ASYMMETRY_THRESHOLD:
            continue
        fe = math.nan
        if derivative:
            fe = _energy_force(problem, state, False, tol, max_wall_per_point)
        rec = _point_record(state.result, ell, time.perf_counter() - t0, newton, fe)
        rec["on_one_tube_branch"] = 1
        rec["one_tube_source"] = ONE_TUBE_SOURCES.index("switched_branch")
        rec["_state"] = state
        out.append((ell, rec))
    return out


def _asymmetric_branch(problem, free, ells, sym: dict, n, tol, max_wall_per_point, derivative=True):
    """Records of the one-tube branch; the symmetric records where it is not found; the
    branch point's ℓ (NaN if none) and how the branch was obtained.

    Above the symmetric branch point the one-tube branch switched onto there
    (:func:`_switched_branch`, its gaps filled by :func:`_switched_gaps`); the rod lengths
    it does not reach from the separately seeded start (:func:`_seeded_branch`), as
    everywhere if the symmetric branch has no branch point below the longest rod; below
    the branch point the symmetric state.
    """
    records = dict(sym)
    switched, ell_bp, message = _switched_branch(
        problem, free, ells, sym, n, tol, max_wall_per_point, derivative
    )
    records.update(switched)
    if math.isfinite(ell_bp):
        missing = [e for e in ells if e > ell_bp and e not in switched]
    else:
        missing = list(ells)
    for ell, rec in _switched_gaps(problem, switched, missing, tol, max_wall_per_point, derivative):
        records[ell] = rec
        missing.remove(ell)
    if missing:
        records.update(
            _seeded_branch(problem, missing, sym, n, tol, max_wall_per_point, derivative)
        )
    return records, ell_bp, message


_FLOAT_VARS = {
    "energy": ("energy", "bending energy (Eq. 1)"),
    "free_energy": ("energy", "bending energy + p V/(8 pi) at imposed pressure, else = energy"),
    "force": (
        "force",
        "rod force f = F R0/(4 pi kappa): 2 dG/d ell (the axial first integral where that "
        "is not known), 0 if free",
    ),
    "force_multiplier": ("force", "rod force f = F R0/(4 pi kappa), Lagrange multiplier"),
    "force_eq15": ("force", "rod force from the pole curvature at rho1, rho2, Eq. 15"),
    "force_energy": ("force", "rod force 2 dG/d ell (G = free_energy) along the branch"),
    "force_axial": ("force", "axial force across the body, first integral of the shape eq."),
    "force_axial_spread": ("force", "max - min of the axial force over the body"),
    "rho1": ("length", "radius rho1 of Eq. 15 (node 1 from the pole, mean of both poles)"),
    "rho2": ("length", "radius rho2 of Eq. 15 (node 2 from the pole, mean of both poles)"),
    "pole_distance": ("length", "distance between the poles"),
    "asymmetry": ("1", "mirror asymmetry: rms node-to-mirror-node distance / pole distance"),
    "centroid_offset": ("1", "(area centroid - mid-plane between the poles) / pole distance"),
    "reduced_volume": ("reduced_volume", "reduced volume v"),
    "residual": ("R0 kappa/(eta R0^4)", "final max |v_n|, the steady-state residual"),
    "wall_time": ("seconds", "wall-clock time of the point"),
    "sigma": ("tension", "surface tension sigma R0^2/kappa (Lagrange multiplier)"),
    "pressure": ("pressure", "pressure p = P R0^3/kappa (multiplier or imposed)"),
    "bulb_radius": ("length", "bulb radius, max rho"),
    "tube_radius": ("length", "median radius of the tube(s), caps excluded"),
    "tube_length": ("length", "summed axial length of the thin part(s), rho < max rho / 2"),
    "tube_radius_sec3": ("length", "Sec. 3 tube radius 2(1 - v^(2/3))/(ell - 2 v^(1/3))"),
    "growth_rate": ("kappa/(eta R0^4)", "largest growth rate of all modes"),
    "growth_rate_symmetric": (
        "kappa/(eta R0^4)",
        "largest growth rate of the mirror-symmetric modes (NaN: asymmetric state)",
    ),
    "growth_rate_antisymmetric": (
        "kappa/(eta R0^4)",
        "largest growth rate of the mirror-antisymmetric modes (NaN: asymmetric state)",
    ),
}


def _records_to_dataset(ells_out, records, n, attrs) -> xr.Dataset:
    m = len(ells_out)
    data = {}
    for name, (units, long_name) in _FLOAT_VARS.items():
        vals = np.array([float(records[e].get(name, math.nan)) for e in ells_out])
        data[name] = var(vals, "ell", units, long_name)
    morph = np.array([int(records[e].get("morphology_code", -1)) for e in ells_out], np.int8)
    data["morphology"] = xr.Variable("ell", morph, morphology_attrs())
    data["morphology"].attrs["_FillValue"] = np.int8(-1)
    status = np.array([status_code(records[e]["status"]) for e in ells_out], np.int8)
    data["status"] = xr.Variable("ell", status, status_attrs())
    stable = np.array([int(records[e].get("stable", -1)) for e in ells_out], np.int8)
    data["stable"] = xr.Variable(
        "ell", stable, stability_attrs("linear stability, every mode (1 stable, 0 unstable)")
    )
    steps = np.array([int(records[e].get("steps", -1)) for e in ells_out], np.int32)
    data["steps"] = var(steps, "ell", "dimensionless", "Newton iterations of the last solve")
    prot = np.array([int(records[e].get("n_protrusions", -1)) for e in ells_out], np.int8)
    data["n_protrusions"] = var(prot, "ell", "dimensionless", "number of tubes (-1: unknown)")
    source = np.array([int(records[e].get("one_tube_source", 0)) for e in ells_out], np.int8)
    data["one_tube_source"] = var(
        source,
        "ell",
        "dimensionless",
        "where the state comes from: 0 the symmetric state (init symmetric; below the "
        "branch point; no one-tube state found), 1 the one-tube branch switched onto at "
        "the symmetric branch point, 2 the separately seeded one-tube start",
        flag_values=np.arange(len(ONE_TUBE_SOURCES), dtype=np.int8),
        flag_meanings=" ".join(ONE_TUBE_SOURCES),
    )
    one = np.array([int(records[e].get("on_one_tube_branch", 0)) for e in ells_out], np.int8)
    data["one_tube_branch"] = var(
        one,
        "ell",
        "dimensionless",
        "1 if the state comes from the one-tube (asymmetric) continuation",
        flag_values=np.array([0, 1], np.int8),
        flag_meanings="symmetric_continuation one_tube_continuation",
    )
    rho = np.full((m, n + 1), np.nan)
    z = np.full((m, n + 1), np.nan)
    for i, e in enumerate(ells_out):
        rho[i] = records[e]["rho"]
        z[i] = records[e]["z"]
    data["rho"] = var(rho, ("ell", "s"), "length", "distance from the symmetry axis")
    data["z"] = var(z, ("ell", "s"), "length", "height along the symmetry axis")
    coords = {
        "ell": var(
            np.asarray(ells_out, float),
            "ell",
            "length",
            "rod length (pole separation imposed by the rod)",
        ),
        "s": var(np.arange(n + 1), "s", "dimensionless", "node index along the meridian"),
    }
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(attrs)
    return ds


def rod_branch(
    v: float | None,
    ells: Sequence[float],
    init: str = "symmetric",
    n: int = 120,
    tol: float = DEFAULT_TOL,
    pressure: float | None = None,
    max_wall_per_point: float = 60.0,
    gauge: Gauge = POINT_LOAD_GAUGE,
) -> xr.Dataset:
    """A branch of rod equilibria over the rod lengths ``ells`` (Sec. 3, Figs. 1, 2).

    Parameters
    ----------
    v : reduced volume (area and volume fixed), or None with ``pressure`` (area and
        pressure fixed, Fig. 1).
    ells : rod lengths ℓ > 0 (any order; computed in increasing order by continuation).
    init : ``symmetric`` (the mirror-symmetric branch from the free prolate, or sphere under
        pressure) or ``asymmetric`` (the one-tube branch above the symmetric branch point,
        switched onto there, :func:`rod_branches`; else the symmetric state).
    n : grid intervals N.
    tol : steady-state tolerance on max |v_n|.
    pressure : fixed pressure p (only with v = None).
    max_wall_per_point : wall-time budget per point, seconds.
    gauge : the node placement (:mod:`vesicle.gauge`; by default adaptive and graded toward
        the loaded poles).

    Returns
    -------
    xarray.Dataset with dims ``ell`` and ``s`` (node index): energy, force (the axial
    first integral, 0 where the rod is released), force_multiplier,
    force_eq15 with rho1/rho2, force_energy (2 dE/dℓ), force_axial, pole_distance,
    asymmetry, centroid_offset, morphology (int8, flag attrs), status (int8,
    :data:`vesicle.io.STATUS_FLAGS`), residual, steps, wall_time, sigma, pressure,
    reduced_volume, tube measures, rho(ell, s), z(ell, s).  A failed point keeps its status
    and last state; the branch goes on.  Rods shorter than the free vesicle give f = 0 and
    morphology ``free``.
    """
    check_choice("init", init, BRANCH_INITS)
    return rod_branches(
        v,
        ells,
        inits=(init,),
        n=n,
        tol=tol,
        pressure=pressure,
        max_wall_per_point=max_wall_per_point,
        gauge=gauge,
    )[init]


def rod_branches(
    v: float | None,
    ells: Sequence[float],
    inits: Sequence[str] = BRANCH_INITS,
    n: int = 120,
    tol: float = DEFAULT_TOL,
    pressure: float | None = None,
    max_wall_per_point: float = 60.0,
    gauge: Gauge = POINT_LOAD_GAUGE,
    one_tube: str = "switch",
) -> dict[str, xr.Dataset]:
    """:func:`rod_branch` for several starts at once (the symmetric branch, which the
    asymmetric one falls back on, is computed once); a dict init → Dataset.

    ``one_tube`` says how the asymmetric branch is obtained (:data:`ONE_TUBE_METHODS`):
    ``switch`` (default) switches onto the one-tube branch at the symmetric branch point,
    the first zero of the antisymmetric growth rate, and follows it by continuation over
    the requested ℓ above it, each solved where the branch first crosses it; a point the
    switched branch does not reach (its run ends short or runs out of time) is taken from
    the separately seeded start, as every point is where the symmetric branch has no
    branch point below the longest rod; below the branch point the asymmetric init gives
    the symmetric state.  ``seed`` uses the seeded start only.  The variable
    ``one_tube_source`` records which (:data:`ONE_TUBE_SOURCES`), the attribute
    ``ell_branch_point`` where the switch was made."""
    for init in inits:
        check_choice("init", init, BRANCH_INITS)
    check_choice("one_tube", one_tube, ONE_TUBE_METHODS)
    n = check_n(n)
    tol = _check_tol(tol)
    max_wall_per_point = _check_wall("max_wall_per_point", max_wall_per_point)
    ells_in = [_check_ell(e) for e in np.atleast_1d(np.asarray(ells, dtype=object)).tolist()]
    if not ells_in:
        raise ParameterError("ells", ells, "must hold at least one rod length")
    if v is None:
        if pressure is None:
            raise ParameterError("v", v, "give v in (0, 1] or a pressure")
        problem = Problem(
            mode="area_pressure", pressure=check_finite("pressure", pressure), gauge=gauge
        )
    else:
        if pressure is not None:
            raise ParameterError("pressure", pressure, "only with v=None (area and pressure)")
        v = check_range("v", v, 0.0, 1.0, lo_open=True)
        problem = Problem(mode="area_volume", v=v, gauge=gauge)
    ells_sorted = sorted(set(ells_in))

    def attrs_for(init: str, **extra) -> dict:
        return provenance(
            N=n,
            tol=tol,
            v=v,
            pressure=pressure,
            init=init,
            mode=problem.mode,
            method="fast",
            max_wall_per_point=max_wall_per_point,
            eq15_nodes=f"{EQ15_NODES[0]},{EQ15_NODES[1]}",
            gauge=gauge.label(),
            energy_delta=ENERGY_DELTA,
            tangent_delta=TANGENT_DELTA,
            max_step=STEP_MAX,
            **extra,
        )

    t0 = time.perf_counter()
    free = _free_state(problem, "prolate", n, None, tol, 10.0 * max_wall_per_point)
    if not free.converged:
        records = {
            e: _point_record(replace(free, problem=replace(problem, rod=e)), e, 0.0, 0, math.nan)
            for e in ells_sorted
        }
        for rec in records.values():
            rec["status"] = free.status
        msg = f"free shape not found: {free.message}"
        return {
            init: _records_to_dataset(ells_in, records, n, attrs_for(init, message=msg))
            for init in inits
        }
    extra = {"free_pole_distance": free.geometry.pole_distance, "free_energy": free.energy}
    sym = _symmetric_branch(problem, free, ells_sorted, tol, max_wall_per_point)
    sym_wall = time.perf_counter() - t0
    out = {}
    for init in inits:
        t1 = time.perf_counter()
        records, info = sym, {}
        if init == "asymmetric" and one_tube == "seed":
            records = {
                **sym,
                **_seeded_branch(problem, ells_sorted, sym, n, tol, max_wall_per_point),
            }
            info = {"one_tube_method": "seeded start"}
        elif init == "asymmetric":
            records, ell_bp, message = _asymmetric_branch(
                problem, free, ells_sorted, sym, n, tol, max_wall_per_point
            )
            info = {
                "one_tube_method": "switched at the symmetric branch point, seeded start "
                "where not reached",
                "ell_branch_point": ell_bp,
                "one_tube_run": message,
            }
        wall = sym_wall + time.perf_counter() - t1
        out[init] = _records_to_dataset(
            ells_in, records, n, attrs_for(init, branch_wall_time=wall, **extra, **info)
        )
    return out


# --------------------------------------------------------------------------- ℓ_c


def _force_data(data, forces, force: str):
    """(ell, f, morphology or None) of the converged points, sorted by ell."""
    morph = None
    if isinstance(data, xr.Dataset):
        ds = data.sortby("ell")
        ell = np.asarray(ds["ell"].values, float)
        f = np.asarray(ds[force].values, float)
        good = np.isfinite(f)
        if "status" in ds:
            good &= ds["status"].values == status_code("converged")
        if "morphology" in ds:
            morph = np.asarray(ds["morphology"].values)[good]
        return ell[good], f[good], morph
    if forces is None:
        raise ParameterError("forces", None, "give the forces with the rod lengths")
    ell = np.asarray(data, float)
    f = np.asarray(forces, float)
    if ell.shape != f.shape or ell.ndim != 1:
        raise ParameterError("forces", f.shape, f"must match the rod lengths {ell.shape}")
    order = np.argsort(ell)
    ell, f = ell[order], f[order]
    good = np.isfinite(ell) & np.isfinite(f)
    return ell[good], f[good], None


def _most_negative_curvature(ell: np.ndarray, f: np.ndarray, after: float) -> float:
    """Vertex of the parabola through the three-point second differences of f around their
    minimum (at interior points beyond ``after``): sub-grid location of the most negative
    f''(ℓ)."""
    h1, h2 = np.diff(ell)[:-1], np.diff(ell)[1:]
    d2 = 2.0 * (h1 * f[2:] - (h1 + h2) * f[1:-1] + h2 * f[:-2]) / (h1 * h2 * (h1 + h2))
    x = ell[1:-1]
    ok = x >= after - 1e-12
    if ok.sum() < 1:
        raise ParameterError("data", "monotone slope", "f(ℓ) has no steep-to-mild turn")
    k = int(np.flatnonzero(ok)[np.argmin(d2[ok])])
    if k == 0 or k == len(x) - 1:
        return float(x[k])
    xs, ys = x[k - 1 : k + 2], d2[k - 1 : k + 2]
    a, b, _ = np.polyfit(xs - xs[1], ys, 2)
    if a <= 0:
        return float(x[k])
    return float(np.clip(xs[1] - b / (2.0 * a), xs[0], xs[2]))


def critical_lengths(
    data, forces=None, *, force: str = "force", morphology=None
) -> dict[str, float]:
    r"""ℓ_c by every criterion of :func:`critical_length` (NaN where one does not apply)."""
    out = {}
    for method in CRITERIA:
        try:
            out[method] = critical_length(
                data, forces, method=method, force=force, morphology=morphology
            )
        except ParameterError:
            out[method] = math.nan
    return out


def critical_length(
    data,
    forces=None,
    *,
    method: str = "curvature",
    force: str = "force",
    morphology=None,
) -> float:
    r"""The critical protrusion length ℓ_c, where f(ℓ) turns from steep to mild (Fig. 2c).

    Parameters
    ----------
    data : rod lengths (with ``forces``) or a :func:`rod_branch` Dataset (its converged
        points; ``force`` names the force variable, default the multiplier).
    forces : forces f at ``data`` when ``data`` is an array.
    method :
        ``curvature`` (default): the ℓ of the most negative curvature f''(ℓ) of the
        pushed points (f > 0), from three-point second differences beyond the steepest
        point, located between grid points by the vertex of a parabola through the
        minimum and its neighbours — the paper's "steep to mild" read literally, needing
        nothing but f(ℓ).
        ``lines``: intersection of the tangent at the steepest point with the tangent at
        the mildest point beyond it (the two linear regimes).
        ``neck``: the first ℓ whose morphology is protruded (needs the morphology).
    morphology : morphology codes at ``data`` (for ``neck`` with arrays).

    Returns
    -------
    ℓ_c (float).  Raises ParameterError if the data cannot give it.
    """
    check_choice("method", method, CRITERIA)
    ell, f, morph = _force_data(data, forces, force)
    if morphology is not None:
        morph = np.asarray(morphology)
        if not isinstance(data, xr.Dataset):
            morph = morph[np.argsort(np.asarray(data, float))]
    if method == "neck":
        if morph is None:
            raise ParameterError("morphology", None, "the neck criterion needs morphologies")
        prot = np.isin(morph, [2, 3])
        if not prot.any():
            raise ParameterError("data", "no protrusion", "no protruded shape on the branch")
        return float(ell[int(np.argmax(prot))])
    pushed = f > 0
    ell, f = ell[pushed], f[pushed]
    if len(ell) < 5:
        raise ParameterError("data", len(ell), "need at least 5 pushed points (f > 0)")
    spline = CubicSpline(ell, f)
    fine = np.linspace(ell[0], ell[-1], 4001)
    slope = spline(fine, 1)
    i_steep = int(np.argmax(slope))
    lo = i_steep
    hi = len(fine) - max(1, len(fine) // (len(ell) - 1))  # leave the last interval out
    if hi <= lo + 1:
        raise ParameterError("data", "monotone slope", "f(ℓ) has no steep-to-mild turn")
    if method == "curvature":
        return _most_negative_curvature(ell, f, float(fine[i_steep]))
    i_mild = lo + int(np.argmin(slope[lo:hi]))
    s1, s2 = slope[i_steep], slope[i_mild]
    if not s1 > s2:
        raise ParameterError("data", "monotone slope", "f(ℓ) has no steep-to-mild turn")
    x1, y1 = fine[i_steep], float(spline(fine[i_steep]))
    x2, y2 = fine[i_mild], float(spline(fine[i_mild]))
    return float((y2 - y1 + s1 * x1 - s2 * x2) / (s1 - s2))


# --------------------------------------------------------------------------- continuation
# in ℓ by the engine (vesicle.continuation) on the filament system (vesicle.mirror)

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
#: on, where :meth:`vesicle.gauge.Gauge.roundoff` takes over
GAUGE_ROW_TOL = 1e-8
#: the longest rod followed by the whole-branch runs
ELL_MAX = 6.0
#: ... or this far past the free pole distance, whichever is longer (small v: long
#: vesicles)
ELL_REACH = 2.2


class _RodSystem(FilamentSystem):
    r"""The steady rod problem at reduced volume v and N intervals as a
    :class:`vesicle.continuation.System` in λ = ℓ (:class:`vesicle.mirror.FilamentSystem`;
    the rod row is z_N − z_0 − ℓ), on mirror-symmetric states (``sector="symmetric"``)
    or on all states (``"full"``, the one-tube branch).  The multiplier takes either sign:
    a rod that only pushes is released where it turns negative (:func:`rod_branch`)."""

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


def _rod_settings(sysr: _RodSystem, **kw) -> Settings:
    return sysr.settings(**kw)


def _free_for(
    v: float, n: int, tol: float, gauge: Gauge, max_wall: float, c0: float = 0.0
) -> Result:
    problem = Problem(mode="area_volume", v=v, c0=c0, gauge=gauge)
    return _free_state(problem, "prolate", n, None, tol, max_wall)


def symmetric_run(
    v: float,
    n: int = 120,
    *,
    tol: float = DEFAULT_TOL,
    gauge: Gauge = POINT_LOAD_GAUGE,
    ell_max: float | None = None,
    max_wall: float = 1800.0,
    stability: bool = True,
    c0: float = 0.0,
):
    """The symmetric branch in ℓ by pseudo-arclength continuation (through its folds) from
    just below the free pole distance (the rod pulling, :data:`PULL_START`) to ``ell_max``
    (default the longer of :data:`ELL_MAX` and the free pole distance + :data:`ELL_REACH`),
    with the test functions :data:`TESTS` located, at spontaneous curvature ``c0``
    (C0 R0 of Eq. 1; the system's problem carries it, and :func:`one_tube_run` inherits
    it from there).

    Returns (system, free Result, :class:`vesicle.continuation.Branch`)."""
    t0 = time.perf_counter()
    free = _free_for(v, n, tol, gauge, max_wall, c0)
    sysr = _RodSystem(Problem(mode="area_volume", v=v, c0=c0, gauge=gauge), n, tol, gauge)
    if not free.converged:
        raise ArithmeticError(f"free shape not found: {free.message}")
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
    branch = continue_branch(
        sysr.system,
        sysr.x_of(start),
        ell0,
        _rod_settings(sysr, direction=1, lam_min=ell0 - 1e-9, lam_max=float(ell_max)),
        tests=sysr.tests(stability),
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
    antisymmetric growth rate): :func:`vesicle.continuation.switch_branch` along the null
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
    settings = _rod_settings(
        full,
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
