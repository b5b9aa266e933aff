"""The Dataset of an impurity run (Sec. 5, Eqs. 19 and 22): dimensions ``time``, ``s`` and
``l``, built from one table of variables (:data:`VARIABLES`).

The node fields ρ, z, φ and s/L, the Legendre spectra of the shape and of φ, the dominant
modes and domain counts, area, volume, ∫φ dA (Eq. 20), the bending energy (Eq. 1) and F
(Eqs. 1, 16-18), σ and the contour length per frame, the noise amplitudes of the start,
and the provenance with the parameters of Eq. 23, the integrator's statistics and the run's
summary.  The variable names are a public contract (docs/impurities.md, Workflow settings).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from vesicle.impurities.diagnostics import DOMAIN_THRESHOLD
from vesicle.model.geometry import Geometry

__all__ = ["INTEGERS", "VARIABLES", "run_dataset"]

_T = ("time",)
_TS = ("time", "s")
_TL = ("time", "l")

#: the data variables in their order: (name, dims, units, long name); with units None the
#: attributes are those of the name in :mod:`vesicle.model.variables` and the last entry
#: is a comment (or None)
VARIABLES: tuple[tuple[str, tuple[str, ...], str | None, str | None], ...] = (
    ("rho", _TS, None, None),
    ("z", _TS, None, None),
    ("phi", _TS, None, None),
    ("arclength_fraction", _TS, None, None),
    (
        "shape_spectrum",
        _TL,
        "dimensionless",
        "Legendre coefficient delta_l of r(theta)/R - 1 about the origin",
    ),
    (
        "phi_spectrum",
        _TL,
        "concentration",
        "Legendre coefficient zeta_l of phi(theta) about the origin",
    ),
    (
        "dominant_mode",
        _T,
        "dimensionless",
        "l >= 1 of largest power zeta_l^2 2/(2l+1) of the phi spectrum",
    ),
    ("shape_dominant_mode", _T, "dimensionless", "l >= 2 of largest power of the shape spectrum"),
    (
        "domain_count",
        _T,
        "dimensionless",
        "impurity-rich arcs in the meridional cross-section: sign changes of phi "
        f"pole to pole among nodes with |phi| >= {DOMAIN_THRESHOLD} max|phi|",
    ),
    ("area", _T, "area", "membrane area (held at 4 pi)"),
    ("volume", _T, "volume", "enclosed volume"),
    ("phi_integral", _T, "dimensionless", "integral of phi dA (Eq. 20)"),
    ("energy", _T, None, "with c0: (H - c0)^2"),
    ("free_energy", _T, None, "bending + impurity (Eqs. 17-18) + coupling (Eq. 16) + pV"),
    ("phi_max", _T, "concentration", "max |phi| over the nodes"),
    (
        "shape_amplitude",
        _T,
        "length",
        "max |r - mean r| of the node distance r from the origin",
    ),
    ("sigma", _T, None, None),
    ("contour_length", _T, "length", "arclength L of the meridian"),
)

#: the variables stored as 32-bit integers
INTEGERS = ("dominant_mode", "shape_dominant_mode", "domain_count")


def run_dataset(run: Any):
    """The :class:`xarray.Dataset` of an :class:`vesicle.impurities.run.ImpurityRun`: the
    variables of :data:`VARIABLES`, the coordinates ``time``, ``s`` (the node index) and
    ``l``, the start's amplitudes ``initial_phi_amplitude`` (a noise start) and the
    provenance attributes."""
    import xarray as xr

    from vesicle.model.datasets import provenance, var
    from vesicle.model.variables import var as named

    data = {
        **run.diagnostics,
        "rho": run.rho,
        "z": run.z,
        "phi": run.phi,
        "sigma": run.sigma,
        "contour_length": np.asarray(
            [Geometry(r, z).arclength[-1] for r, z in zip(run.rho, run.z)]
        ),
    }
    variables = {}
    for name, dims, units, text in VARIABLES:
        values = data[name].astype(np.int32) if name in INTEGERS else data[name]
        if units is None:
            extra = {} if text is None else {"comment": text}
            variables[name] = named(name, values, dims, **extra)
        else:
            variables[name] = var(values, dims, units, text)
    ds = xr.Dataset(
        variables,
        coords={
            "time": var(run.times, "time", "time", "simulated time"),
            "s": named("s", np.arange(run.n + 1), "s"),
            "l": var(np.arange(run.l_max + 1), "l", "dimensionless", "Legendre degree"),
        },
    )
    if "noise" in run.init:
        amp = np.zeros(run.l_max + 1)
        noise = np.asarray(run.init["noise"])
        k = min(len(noise), run.l_max + 1)
        amp[:k] = noise[:k]
        ds["initial_phi_amplitude"] = var(
            amp, ("l",), "concentration", "Legendre amplitudes zeta_l of phi at t = 0"
        )
    ds.attrs.update(
        provenance(
            model="curvature-coupled impurities, Eqs. 19 and 22 (Sec. 5)",
            method=run.method,
            N=run.n,
            seed=run.seed,
            status=run.status,
            message=run.message,
            t_end=run.t_end,
            params=run.params.as_dict(),
            init={k: v for k, v in run.init.items() if k != "noise"},
            stats=run.stats,
            domain_threshold=DOMAIN_THRESHOLD,
            summary=run.summary(),
            **{f"param_{k}": v for k, v in run.params.as_dict().items()},
        )
    )
    return ds
