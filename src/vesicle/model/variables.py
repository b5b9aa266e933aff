"""The variables of the result files: one name, one unit and one long name each.

Every Dataset the package writes (branch files, phase datasets, boundary datasets, the
figure data) takes the ``units`` and ``long_name`` of a variable from :data:`VARIABLES`,
so that a name means the same quantity in the same unit in every file (the units are
those of :mod:`vesicle.model.units`).  Where a family computes a quantity its own way (the rod's
force from 2 dG/dℓ, the ring's from its multiplier), the variable says how in a
``comment`` attribute, never in its long name.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from vesicle.model.units import UNITS

__all__ = ["VARIABLES", "attrs", "var"]

#: name -> (key of :data:`vesicle.model.units.UNITS`, long name)
VARIABLES: dict[str, tuple[str, str]] = {
    # coordinates and the parameters of a state
    "v": ("reduced_volume", "reduced volume v = V/(4 pi R0^3/3)"),
    "ell": ("length", "rod length (pole separation held by the rod)"),
    "r": ("length", "ring radius (radius of the parallel held by the ring)"),
    "s": ("dimensionless", "node index j along the meridian, 0 at the bottom pole"),
    "init": ("dimensionless", "branch (or initial shape) the state is taken from"),
    "point": ("dimensionless", "index of a state of the branch file, or along a boundary curve"),
    "c0": ("curvature", "spontaneous curvature C0 R0"),
    # shape
    "rho": ("length", "distance from the symmetry axis"),
    "z": ("length", "height along the symmetry axis"),
    "pole_distance": ("length", "distance between the poles"),
    "equator_radius": ("length", "radius at mid-height"),
    "reduced_volume": ("reduced_volume", "reduced volume v of the state"),
    "asymmetry": (
        "dimensionless",
        "mirror asymmetry: rms node-to-mirror-node distance / pole distance",
    ),
    "area_fraction_below": ("dimensionless", "membrane area below the ring over the whole"),
    "centroid_height": ("length", "area-weighted mean z above the ring's plane"),
    "ring_arclength_fraction": (
        "dimensionless",
        "meridian arclength below the ring over the meridian's length",
    ),
    "centroid_offset": (
        "dimensionless",
        "(area centroid - mid-plane between the poles) / pole distance",
    ),
    "pole_curvature": ("curvature", "mean principal curvature at the poles, (H_0 + H_N)/4"),
    "c2_equator": ("curvature", "meridional curvature C2 at the ring"),
    "protrusion": (
        "curvature",
        "min C2 from a pole to the widest parallel of its lobe (its zero: l_c)",
    ),
    "bulb_radius": ("length", "bulb radius, max rho"),
    "tube_radius": ("length", "median radius of the tube(s), caps excluded"),
    "tube_length": ("length", "summed axial length of the thin part(s), rho < max rho / 2"),
    "tube_radius_sec3": ("length", "Sec. 3 tube radius 2(1 - v^(2/3))/(ell - 2 v^(1/3))"),
    "rho1": ("length", "radius rho1 of Eq. 15 (node 1 from the pole, mean of both poles)"),
    "rho2": ("length", "radius rho2 of Eq. 15 (node 2 from the pole, mean of both poles)"),
    "z1": ("length", "z1 of Eq. (ring2): height of the node k away from the ring"),
    # energies
    "energy": ("energy", "bending energy (Eq. 1)"),
    "free_energy": (
        "energy",
        "free energy the dynamics lowers: bending energy (Eq. 1) + the impurity terms "
        "(Eqs. 16-18, with impurities) + p V/(8 pi) (at imposed pressure)",
    ),
    "energy_difference": (
        "energy",
        "free energy of the asymmetric minus the symmetric state (Fig. 2a)",
    ),
    # multipliers
    "sigma": ("tension", "surface tension sigma R0^2/kappa (multiplier of the area)"),
    "pressure": ("pressure", "pressure p = P R0^3/kappa (multiplier or imposed)"),
    "centre_multiplier": ("velocity", "multiplier that pins the centre (pole imbalance or drift)"),
    "ring_slip": (
        "dimensionless",
        "multiplier mu of the ring's position constraint, kappa = R0 = 1 (pinned: energy "
        "per length, area: per area; sliding: none, 0)",
    ),
    # forces, f = F R0/(4 pi kappa)
    "force": ("force", "filament force f = F R0/(4 pi kappa)"),
    "force_multiplier": ("force", "filament force f = F R0/(4 pi kappa), Lagrange multiplier"),
    "force_energy": ("force", "filament force from the energy along the branch, 2 dG/dx"),
    "force_eq15": ("force", "rod force from the pole curvature at rho1, rho2, Eq. 15"),
    "force_axial": ("force", "axial force across the body, first integral of the shape eq."),
    "force_axial_spread": ("force", "max - min of the axial force over the body"),
    "force_ring2": ("force", "ring force of Eq. (ring2) as printed (one side; estimates f/2)"),
    "force_kink": ("force", "ring force from the jump of dH/ds across the ring"),
    # stability
    "growth_rate": ("rate", "largest growth rate of all modes"),
    "growth_rate_symmetric": ("rate", "largest growth rate of the mirror-symmetric modes"),
    "growth_rate_antisymmetric": ("rate", "largest growth rate of the mirror-antisymmetric modes"),
    "stable": ("dimensionless", "linear stability, every mode (1 stable, 0 unstable, -1 unknown)"),
    "stable_symmetric": ("dimensionless", "linear stability, mirror-symmetric modes only"),
    # labels
    "status": ("dimensionless", "status of the entry (its codes: flag_meanings)"),
    "morphology": (
        "dimensionless",
        "morphology: free (rod not touching), elongated (no neck), "
        "symmetric_protrusions (a tube at both poles), asymmetric_protrusion (one tube)",
    ),
    "branch": ("dimensionless", "shape class: prolate if the pole curvature (H_0+H_N)/4 exceeds 1"),
    "n_protrusions": ("dimensionless", "number of tubes (-1: unknown)"),
    "one_tube_source": ("dimensionless", "where the state of the asymmetric init comes from"),
    "one_tube_branch": ("dimensionless", "1 if the state comes from the one-tube continuation"),
    "parent_branch": (
        "dimensionless",
        "symmetric branch an asymmetric branch leaves (0 prolate, 1 oblate; -1: none)",
    ),
    "asymmetric_branch": (
        "dimensionless",
        "index of the asymmetric branch (attribute asymmetric_branches; -1: none)",
    ),
    "branch_point_r": ("length", "ring radius of the branch point an asymmetric branch leaves"),
    # numerics of a point
    "residual": ("velocity", "final max |v_n|, the steady-state residual"),
    "steps": ("dimensionless", "Newton iterations of the last solve"),
    "substeps": ("dimensionless", "continuation points from the previous grid point to this one"),
    "wall_time": ("seconds", "wall-clock time spent on the entry"),
    "sim_time": ("time", "simulated (pseudo-)time of the solve (0: Newton)"),
    # branch files
    "source": ("dimensionless", "branch of the branch file the state lies on"),
    "kind": ("dimensionless", "what the state is: a step of the engine, a target, a special point"),
    "name": ("dimensionless", "test function of a located zero ('' otherwise)"),
    "locate_status": ("dimensionless", "located, discontinuous or not_located ('' for a step)"),
    "segment": (
        "dimensionless",
        "folds passed from the start of the branch (negative: lower side)",
    ),
    "arclength": ("dimensionless", "continuation arclength from the start of the branch"),
    "tangent_lam": ("dimensionless", "d(parameter)/d(arclength) along the branch"),
    "message": (
        "dimensionless",
        "why an entry is what it is: the error of a failure, or notes ('' if nothing to say)",
    ),
    # boundary datasets and figure data
    "boundary": (
        "dimensionless",
        "boundary of the phase diagram (Fig. 2b, 3c): boundary_long_name",
    ),
    "boundary_long_name": ("dimensionless", "what each boundary is"),
    "location": (
        "length",
        "control parameter (rod length ell, ring radius r) at which the boundary lies "
        "(NaN: none at v)",
    ),
    "details": ("dimensionless", "the special points located at v (JSON)"),
    "r_cross": ("length", "ring radius where the prolate and oblate energies cross (r_c)"),
    "state_stable_min": (
        "dimensionless",
        "lowest-energy linearly stable state among prolate, oblate and asymmetric (-1: none)",
    ),
    "energy_asymmetric": ("energy", "energy, asymmetric start"),
    "r_min_geom": ("length", "geometric lower limit of the ring radius r at v"),
    "r_max_geom": ("length", "geometric upper limit of the ring radius r at v"),
    # impurity runs
    "phi": ("concentration", "impurity field phi = Phi R0^2 (Eq. 23)"),
    "arclength_fraction": ("dimensionless", "arclength of the node from the bottom pole, s/L"),
    # boundary curves (vesicle.pipeline.traced_boundaries)
    "on_grid": (
        "dimensionless",
        "1: solved at exactly a grid volume (a target of the continuation), else 0",
    ),
    "piece": ("dimensionless", "index of the piece of the boundary's curve (-1: no point)"),
    "pitchfork_coefficient": (
        "length",
        "c of ell - ell_bp = c a^2 on the one-tube branch (a: amplitude of the "
        "antisymmetric null vector, largest entry 1); > 0 supercritical",
    ),
    "pitchfork_error": ("length", "error of pitchfork_coefficient (differences of twice the step)"),
    "per_v_location": (
        "length",
        "the boundary read from the branch file of this v "
        "(vesicle.filaments.special_points), at the "
        "grid points whose branch file was at hand; NaN elsewhere",
    ),
    "curve_points": ("dimensionless", "number of points of the boundary's curve"),
    "curve_method": ("dimensionless", "how the boundary's curve is traced"),
    "curve_pieces": ("dimensionless", "the pieces of the boundary's curve and what each is"),
    "curve_fallback": (
        "dimensionless",
        "grid volumes where per-v location stands in for the tracing (none: traced throughout)",
    ),
    "start_v": ("reduced_volume", "reduced volume the curve is started from"),
    "start_location": (
        "length",
        "the per-v located value at the start volume (the special point of its branch file)",
    ),
    "start_traced": ("length", "the traced curve's value at the start volume"),
    "lower_end_v": ("reduced_volume", "smallest v of the curve"),
    "upper_end_v": ("reduced_volume", "largest v of the curve"),
    "lower_end_reason": ("dimensionless", "why the curve ends toward small v"),
    "upper_end_reason": ("dimensionless", "why the curve ends toward large v"),
    # boundary curves traced in c0 at one v (vesicle.pipeline.traced_boundaries.traced_in_c0)
    "per_c0_location": (
        "length",
        "the boundary read from the branch file of this c0 "
        "(vesicle.filaments.special_points), at the "
        "grid points whose branch file was at hand; NaN elsewhere",
    ),
    "start_c0": ("curvature", "spontaneous curvature the curve is started from"),
    "lower_end_c0": ("curvature", "smallest c0 of the curve"),
    "upper_end_c0": ("curvature", "largest c0 of the curve"),
}


def attrs(name: str, **extra) -> dict:
    """The ``units`` and ``long_name`` of ``name`` (and ``extra``, e.g. a comment)."""
    units, long_name = VARIABLES[name]
    return {"units": UNITS[units], "long_name": long_name, **extra}


def var(name: str, data, dims, **extra) -> xr.Variable:
    """The variable ``name`` with its attributes from :data:`VARIABLES`."""
    return xr.Variable(dims, np.asarray(data), attrs(name, **extra))
