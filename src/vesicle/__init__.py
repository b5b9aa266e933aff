"""vesicle: shapes of axisymmetric lipid vesicles with filaments and impurities.

Implements the purely dissipative Helfrich dynamics of Shibuya, Saito and Hyuga (2000)
(Sec. 2, Eqs. 1-11), its equilibria and their stability, the rod (Sec. 3) and ring
(Sec. 4) filaments, and curvature-coupled impurities (Sec. 5, Eqs. 16-26).  All
quantities are in the dimensionless units of :mod:`vesicle.model.units`.

What a user imports, from its home in the layers of docs/architecture.md (each name is
imported when first used, so that ``import vesicle`` stays light)::

    from vesicle import Problem, relax, spheroid
    res = relax(Problem(v=0.7), spheroid(120, 0.7, "prolate"))
    res.status, res.energy, res.pressure, res.geometry.reduced_volume
"""

from __future__ import annotations

import importlib

#: the public names and the module each lives in
_API = {
    # the model of Sec. 2
    "Problem": "vesicle.model.dynamics",
    "Geometry": "vesicle.model.geometry",
    "Contour": "vesicle.model.geometry",
    "sphere": "vesicle.model.shapes",
    "spheroid": "vesicle.model.shapes",
    "initial_shape": "vesicle.model.shapes",
    "UNITS": "vesicle.model.units",
    "STATUS_FLAGS": "vesicle.model.datasets",
    # solving it: relaxation, steady states, stability
    "relax": "vesicle.solvers.integrators",
    "Result": "vesicle.solvers.integrators",
    "linear_stability": "vesicle.solvers.sectors",
    "second_variation": "vesicle.solvers.second_variation",
    # the filaments of Secs. 3 and 4
    "relax_rod": "vesicle.filaments.rod",
    "relax_ring": "vesicle.filaments.ring",
    "rod_boundaries": "vesicle.filaments.phase_boundaries",
    "ring_boundaries": "vesicle.filaments.phase_boundaries",
    # the impurities of Sec. 5
    "ImpurityParams": "vesicle.impurities",
    "simulate": "vesicle.impurities",
    # reading the pipeline's results
    "at_c0": "vesicle.pipeline.phase_diagram",
    # bad input
    "ParameterError": "vesicle.errors",
}

__all__ = ["__version__", *sorted(_API)]


def __getattr__(name: str):
    if name == "__version__":
        from importlib.metadata import PackageNotFoundError, version

        try:
            value = version("vesicle")
        except PackageNotFoundError:
            value = "unknown"
        globals()[name] = value
        return value
    if name in _API:
        value = getattr(importlib.import_module(_API[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'vesicle' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
