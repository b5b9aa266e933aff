r"""The ring filament of Sec. 4: a ring of radius r holding a vesicle of fixed area and
reduced volume v on one parallel.

The ring's node N/2 is held at ρ = r by a Lagrange multiplier, the ring's total radial
force F (the force balance :math:`\eta v_n + F\,\delta(z)/(2\pi r) = 0` of Sec. 4);
which parallel it sits on is the ring's model (:mod:`vesicle.model.ring_models`).  The
package computes single ring states (:mod:`~vesicle.filaments.ring.relaxation`), their
measures and the force estimates of Eqs. (ring1) and (ring2)
(:mod:`~vesicle.filaments.ring.state_measures`), the mirror-symmetric prolate and oblate
branches through their folds by continuation in r (:mod:`~vesicle.filaments.ring.system`,
:mod:`~vesicle.filaments.ring.branch_runs`) into the branch file of one v
(:mod:`~vesicle.filaments.ring.branches`), and the mirror-asymmetric states: their
branches (:mod:`~vesicle.filaments.ring.asymmetric`), measures and relaxation off the
mirror symmetry.  Method, derivations and today's numbers: docs/ring.md.
"""

from vesicle.filaments.ring.asymmetric import asymmetric_rows, branch_attrs
from vesicle.filaments.ring.asymmetric_file import asymmetric_points, lowest_state
from vesicle.filaments.ring.asymmetric_measures import measures
from vesicle.filaments.ring.asymmetric_relaxation import relax_asymmetric
from vesicle.filaments.ring.branch_runs import FULL_FOLDS, R_SMALLEST
from vesicle.filaments.ring.branch_states import symmetric_state
from vesicle.filaments.ring.branches import (
    GRID_INITS,
    asymmetric_branches,
    compute,
    grid,
    on_grid,
)
from vesicle.filaments.ring.relaxation import (
    EXPLICIT_RAMP,
    EXPLICIT_STAGE_TIME,
    free_shape,
    relax_ring,
)
from vesicle.filaments.ring.state_measures import (
    BRANCHES,
    RING2_OFFSET,
    analyse,
    branch_code,
    pole_curvature,
    ring2_force,
    shape_class,
)
from vesicle.filaments.ring.system import (
    JUMP_TOL,
    LOCATE_TOL,
    MAX_POINTS,
    STEP_MAX,
    STEP_MIN,
    TESTS,
    _RingSystem,
    branch_force_energy,
)
from vesicle.model.gauge import RING as RING_GAUGE
from vesicle.solvers.sectors import Stability, linear_stability

__all__ = [
    "BRANCHES",
    "EXPLICIT_RAMP",
    "EXPLICIT_STAGE_TIME",
    "FULL_FOLDS",
    "GRID_INITS",
    "JUMP_TOL",
    "LOCATE_TOL",
    "MAX_POINTS",
    "RING2_OFFSET",
    "RING_GAUGE",
    "R_SMALLEST",
    "STEP_MAX",
    "STEP_MIN",
    "TESTS",
    "Stability",
    "_RingSystem",
    "analyse",
    "asymmetric_branches",
    "asymmetric_points",
    "asymmetric_rows",
    "branch_attrs",
    "branch_code",
    "branch_force_energy",
    "compute",
    "free_shape",
    "grid",
    "linear_stability",
    "lowest_state",
    "measures",
    "on_grid",
    "pole_curvature",
    "relax_asymmetric",
    "relax_ring",
    "ring2_force",
    "shape_class",
    "symmetric_state",
]
