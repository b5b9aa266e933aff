"""The record of one converged rod state (Sec. 3): its measures with 2 dG/dℓ along the
branch through it, whether its grid resolves it, and its growth rates.

:func:`analyse` gathers the measures of :mod:`vesicle.filaments.rod.measures` (Eq. 15, the
axial first integral, the multiplier of the point loads of Eq. 12, the morphology) with
f = 2 dG/dℓ (G of Eq. 1, :func:`vesicle.filaments.rod.measures.free_energy`), taken along the
branch tangent on a symmetric state (:func:`tangent_force_energy`) or by central differences
over neighbouring states on an asymmetric one (:func:`branch_force_energy`).
:func:`converging_force` picks the estimate reported as ``force``; :func:`resolution` marks a
state whose two converging estimates disagree as ``unresolved``; :func:`stability_record`
holds the growth rates of both mirror sectors.  ``docs/rod.md`` (The force, Unresolved
states) gives the method and the numbers.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from vesicle.filaments.rod.continuation import _RodSystem
from vesicle.filaments.rod.measures import (
    ASYMMETRY_THRESHOLD,
    EQ15_NODES,
    MORPHOLOGIES,
    _axial_summary,
    _is_free,
    asymmetry,
    centroid_offset,
    classify,
    eq15_force,
    free_energy,
    protrusions,
    shape_free_energy,
    tube_measures,
)
from vesicle.model.geometry import Geometry
from vesicle.model.units import FORCE_UNIT
from vesicle.numerics.continuation import CALLBACK_ERRORS, continue_branch
from vesicle.solvers.integrators import DEFAULT_TOL, Result
from vesicle.solvers.sectors import linear_stability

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
