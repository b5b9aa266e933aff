"""The measures of one rod state (Sec. 3): the forces read off its shape, its mirror
asymmetry and its morphology.

The force, as f = F R0/(4πκ)
    :func:`eq15_force` is Eq. 15, f = [H(ρ2) − H(ρ1)] / [2 log(ρ1/ρ2)], from the logarithmic
    divergence of H at a pole loaded by the point force of Eq. 12 (Eq. 14), with ρ1, ρ2 the
    radii of the nodes :data:`EQ15_NODES` next to each pole.  :func:`axial_force` is the
    axial force carried across each parallel, the first integral of the shape equation of
    Eq. 1 (spontaneous curvature C0, multipliers σ and p of E + σA + pV):

        F/(2π) = ρ[κ(½(H − C0)(C1 − C2 − C0) sin ψ − cos ψ ∂_s H) + σ sin ψ + ½Pρ],

    0 on a free vesicle, F between poles loaded by ±F; it is read on the smooth body of the
    vesicle (the median over the nodes with ρ ≥ ρ_max/2).  :func:`free_energy` is the G whose
    ℓ-derivative is the rod force, f = 2 dG/dℓ.  The derivation of the first integral and
    the convergence of every estimate are in ``docs/rod.md`` (The force).

Shape measures
    :func:`asymmetry`: the rms distance between node i and the mirror image of node N − i
    about the mid-plane z_m = (z_0 + z_N)/2, divided by ℓ (0 on a mirror-symmetric shape,
    whose gauge places node i at the mirror image of node N − i).  :func:`centroid_offset`:
    (z̄ − z_m)/ℓ with z̄ the area centroid, signed (negative: the bulb at the bottom).

Morphology (:data:`MORPHOLOGIES`, :func:`classify`)
    A *neck* seen from a pole is the first run, scanning from the pole (nodes 3 on), of at
    least two consecutive nodes with C2 < −:data:`NECK_C2` (a concave meridian); it sits
    where C2 falls below −NECK_C2, linearly between the nodes.  The pole carries a
    *protrusion* when everything between the pole and that neck is thin, max ρ <
    :data:`TUBE_FRACTION` ρ_max, and long, axial extent ≥ :data:`TUBE_ASPECT` times the
    radius at the neck.  Then: ``free`` if the rod carries no force, ``elongated`` without
    protrusions, ``symmetric_protrusions`` with a tube at both poles and
    ``asymmetric_protrusion`` with one (``docs/rod.md``, Morphology, says which concave
    regions this leaves out).  :func:`protrusion_measure` is the test function whose zero
    on the symmetric branch is the critical length ℓ_c (:data:`PROTRUSION_CRITERION`);
    :func:`tube_measures` compares bulb and tube with the Sec. 3 long-rod limit.
"""

from __future__ import annotations

import math

import numpy as np

from vesicle.errors import ParameterError
from vesicle.model.dynamics import Problem
from vesicle.model.geometry import Geometry
from vesicle.model.units import FORCE_UNIT
from vesicle.model.variables import attrs as variable_attrs
from vesicle.solvers.integrators import Result

#: morphology names, stored as their index (flag_values / flag_meanings)
MORPHOLOGIES = ("free", "elongated", "symmetric_protrusions", "asymmetric_protrusion")

#: nodes (counted from each pole) whose radii ρ1, ρ2 enter Eq. 15
EQ15_NODES = (1, 2)

#: neck criterion: C2 below −NECK_C2 (1/R0) on at least two consecutive nodes
NECK_C2 = 0.02
#: a protrusion is thinner than TUBE_FRACTION ρ_max up to its neck
TUBE_FRACTION = 0.75
#: ... and at least TUBE_ASPECT times as long (pole to neck, along z) as its radius there
TUBE_ASPECT = 1.5
#: a shape with asymmetry above this is on the asymmetric branch
ASYMMETRY_THRESHOLD = 1e-3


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
