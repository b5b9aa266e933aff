r"""Where the ring sits on a state without mirror symmetry, and how asymmetric the state
is (Sec. 4; docs/ring.md, "Asymmetric states"), with the fourth-order rules of
:class:`vesicle.model.geometry.Geometry`: the membrane's area below the ring over the whole
(the trapezoid rule of 2πρg with the pole corrections of the odd quadrature and the
Euler–Maclaurin correction at the ring's node), the area-weighted mean height
:math:`\int z\,dA/A` above the ring's plane :math:`z_{N/2}`, the meridian's arclength
below the ring over its length, and the mirror asymmetry of
:func:`vesicle.filaments.rod.asymmetry`.
"""

from __future__ import annotations

import math

import numpy as np

from vesicle.filaments.rod import asymmetry as mirror_asymmetry
from vesicle.model import ring_models
from vesicle.model.geometry import Geometry

__all__ = ["measures"]


def measures(geo: Geometry) -> dict[str, float]:
    """Where the ring sits on a state and how asymmetric it is (module docstring): the
    area fraction below the ring, the centroid's height above the ring's plane, the
    arclength fraction below the ring, the mirror asymmetry of
    :func:`vesicle.filaments.rod.asymmetry`
    (rms node-to-mirror-node distance over the pole distance) and the pole distance."""
    n = geo.n
    m = ring_models.ring_node(n)
    w = geo.ops.w
    f = geo.rho * geo.g
    f_u = geo.rho_u[m] * geo.g[m] + geo.rho[m] * geo.g_u[m]
    below = 2.0 * math.pi * (float(w[:m] @ f[:m]) + 0.5 * f[m] - f_u / 12.0)
    area = geo.area
    z_mean = 2.0 * math.pi * float(w @ (f * geo.z)) / area
    t = 0.5 * (geo.g[1:] + geo.g[:-1])
    s_below = float(np.sum(t[:m])) - geo.g_u[m] / 12.0
    length = float(np.sum(t))
    return {
        "area_fraction_below": below / area,
        "centroid_height": z_mean - float(geo.z[m]),
        "ring_arclength_fraction": s_below / length,
        "asymmetry": mirror_asymmetry(geo),
        "pole_distance": geo.pole_distance,
    }
