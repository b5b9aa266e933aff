"""Curvature-coupled diffusing impurities on an axisymmetric vesicle (Sec. 5, Eqs. 16-26).

An impurity field φ on the membrane, coupled to the mean curvature, diffuses and moves the
shape (Eqs. 16-22) at fixed area and pressure: the parameters of Eq. 23
(:mod:`~vesicle.impurities.parameters`), the coupled equations
(:mod:`~vesicle.impurities.equations`), the residual and Jacobian of a linearly implicit
step (:mod:`~vesicle.impurities.implicit_system`), the time stepper
(:mod:`~vesicle.impurities.stepping`), the run and :func:`simulate`
(:mod:`~vesicle.impurities.run`) with its Dataset (:mod:`~vesicle.impurities.run_dataset`),
the diagnostics (:mod:`~vesicle.impurities.diagnostics`,
:mod:`~vesicle.impurities.spectra`), the noise starts of Figs. 5-9
(:mod:`~vesicle.impurities.starts`), the sphere's linear stability of Eqs. 24-26
(:mod:`~vesicle.impurities.linear_theory`) and its rates measured in the simulation
(:mod:`~vesicle.impurities.measured_rates`).  Model, method and numbers: docs/impurities.md.
"""

from vesicle.impurities.diagnostics import (
    DOMAIN_THRESHOLD,
    L_MAX_SPECTRUM,
    arclength_spectrum,
    domain_count,
    dominant_mode,
    shape_amplitude,
)
from vesicle.impurities.equations import (
    chemical_potential,
    conserve,
    constrained_velocity,
    energy_rate,
    free_energy,
    impurity_velocity,
    normal_velocity,
    phi_rate,
)
from vesicle.impurities.implicit_system import BAND
from vesicle.impurities.measured_rates import linear_mode_rate
from vesicle.impurities.parameters import ImpurityParams
from vesicle.impurities.run import METHODS, ImpurityRun, simulate
from vesicle.impurities.run_dataset import run_dataset
from vesicle.impurities.starts import (
    frame_times,
    legendre_field,
    noise_amplitudes,
    run_from_noise,
    unit_sphere,
)
from vesicle.impurities.stepping import (
    JACOBIAN_REUSE,
    explicit_dt,
    project_constraints,
)

__all__ = [
    "BAND",
    "DOMAIN_THRESHOLD",
    "JACOBIAN_REUSE",
    "L_MAX_SPECTRUM",
    "METHODS",
    "ImpurityParams",
    "ImpurityRun",
    "arclength_spectrum",
    "chemical_potential",
    "conserve",
    "constrained_velocity",
    "domain_count",
    "dominant_mode",
    "energy_rate",
    "explicit_dt",
    "frame_times",
    "free_energy",
    "impurity_velocity",
    "legendre_field",
    "linear_mode_rate",
    "noise_amplitudes",
    "normal_velocity",
    "phi_rate",
    "project_constraints",
    "run_dataset",
    "run_from_noise",
    "shape_amplitude",
    "simulate",
    "unit_sphere",
]
