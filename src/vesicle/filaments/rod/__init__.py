"""A rigid rod inside the vesicle (Sec. 3): the poles pushed apart to a separation ℓ.

The rod pushes the two poles outward with equal point forces (Eq. 12) until they are ℓ
apart; the equilibria are followed by continuation in ℓ on the mirror-symmetric branch
and on the one-tube branch switched onto at its branch point, and each state carries the
rod force by Eq. 15 (from Eq. 14), by the axial first integral of the shape equation of
Eq. 1 and by 2 dG/dℓ, with its morphology (Fig. 2).  The modules: ``measures`` (forces and
shape measures of a state), ``starts`` (free and one-tube starts), ``continuation`` (the rod
system and its branches), ``relaxation`` (one state at ℓ), ``analysis`` (the record of a
state), ``branches`` (the branch file of one v).  Method and numbers: ``docs/rod.md``.
"""

from vesicle.filaments.rod.analysis import (
    RESOLUTION_TOL,
    TANGENT_DELTA,
    analyse,
    branch_force_energy,
    converging_force,
    resolution,
    stability_record,
    tangent_force_energy,
)
from vesicle.filaments.rod.continuation import (
    BRANCH_INITS,
    ELL_MAX,
    ELL_REACH,
    LOCATE_TOL,
    STEP_MAX,
    SWITCH_AMPLITUDE,
    TESTS,
    first_branch_point,
    one_tube_run,
    rod_problem,
    symmetric_run,
)
from vesicle.filaments.rod.measures import (
    ASYMMETRY_THRESHOLD,
    EQ15_NODES,
    MORPHOLOGIES,
    NECK_C2,
    PROTRUSION_CRITERION,
    asymmetry,
    axial_force,
    centroid_offset,
    classify,
    eq15_force,
    free_energy,
    morphology_attrs,
    protrusion_measure,
    protrusions,
    tube_measures,
)
from vesicle.filaments.rod.relaxation import ONE_TUBE_SOURCES, relax_rod
from vesicle.filaments.rod.starts import SEED_FORCE_MISMATCH, bulb_tube_start, one_tube_seed, refine

__all__ = [
    "ASYMMETRY_THRESHOLD",
    "BRANCH_INITS",
    "ELL_MAX",
    "ELL_REACH",
    "EQ15_NODES",
    "LOCATE_TOL",
    "MORPHOLOGIES",
    "NECK_C2",
    "ONE_TUBE_SOURCES",
    "PROTRUSION_CRITERION",
    "RESOLUTION_TOL",
    "SEED_FORCE_MISMATCH",
    "STEP_MAX",
    "SWITCH_AMPLITUDE",
    "TANGENT_DELTA",
    "TESTS",
    "analyse",
    "asymmetry",
    "axial_force",
    "branch_force_energy",
    "bulb_tube_start",
    "centroid_offset",
    "classify",
    "converging_force",
    "eq15_force",
    "first_branch_point",
    "free_energy",
    "morphology_attrs",
    "one_tube_run",
    "one_tube_seed",
    "protrusion_measure",
    "protrusions",
    "refine",
    "relax_rod",
    "resolution",
    "rod_problem",
    "stability_record",
    "symmetric_run",
    "tangent_force_energy",
    "tube_measures",
]
