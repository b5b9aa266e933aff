"""The families of problems the package solves, in one registry.

=========  ==========  ===========================  =========================================
family     parameter   inits (branches of a v)      what it is
=========  ==========  ===========================  =========================================
``rod``    ``ell``     ``symmetric``, ``asymmetric``  a rigid rod pushing the poles apart (Sec. 3)
``ring``   ``r``       ``prolate``, ``oblate``,       a ring holding the equator (Sec. 4)
                       ``asymmetric``
``impurity`` --        --                             curvature-coupled impurities (Sec. 5)
=========  ==========  ===========================  =========================================

The config validation (:mod:`vesicle.pipeline.config`), the sweeps (:mod:`vesicle.pipeline.sweep`),
the
boundary curves, the workflow rules and the command line all read this table.  The module
imports nothing heavy, so that the workflow can read it at parse time.

The ring's init ``asymmetric`` is not a branch followed from a start shape: it is the
lowest of the mirror-asymmetric branches switched onto at the antisymmetric branch points
of the other two (:mod:`vesicle.filaments.ring.asymmetric`), computed only when asked for
(:attr:`Family.switched_inits`).
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["FAMILIES", "FILAMENTS", "Family", "family"]


@dataclass(frozen=True)
class Family:
    """One family: its control parameter, the inits of its grid datasets and the
    boundaries of its phase diagram (name and long name, in the order drawn);
    ``switched_inits``: the inits read from branches switched onto at branch points,
    computed only when an init list names them (not a default init)."""

    name: str
    parameter: str | None
    parameter_long_name: str
    inits: tuple[str, ...]
    boundaries: tuple[tuple[str, str], ...]
    figure: str
    switched_inits: tuple[str, ...] = ()

    @property
    def default_inits(self) -> tuple[str, ...]:
        """The inits of a grid dataset when none are named: all but the switched ones."""
        return tuple(i for i in self.inits if i not in self.switched_inits)

    @property
    def boundary_names(self) -> tuple[str, ...]:
        return tuple(name for name, _ in self.boundaries)


FAMILIES: dict[str, Family] = {
    "rod": Family(
        name="rod",
        parameter="ell",
        parameter_long_name="rod length (pole separation held by the rod)",
        inits=("symmetric", "asymmetric"),
        boundaries=(
            ("ell_free", "free prolate length: the rod starts to push (f = 0)"),
            ("ell_protrusion", "critical length l_c: the poles protrude (symmetric shape)"),
            ("ell_branch_point", "symmetry-breaking branch point of the symmetric shape"),
            ("ell_energy_crossing", "asymmetric and symmetric energies equal"),
            ("ell_metastable_end", "end of the metastable symmetric shape"),
        ),
        figure="2b",
    ),
    "ring": Family(
        name="ring",
        parameter="r",
        parameter_long_name="ring radius (radius of the parallel held by the ring)",
        inits=("prolate", "oblate", "asymmetric"),
        boundaries=(
            ("r_c", "prolate and oblate energies equal (first-order transition r_c)"),
            ("prolate_fold", "fold of the prolate branch (largest r of a prolate)"),
            ("prolate_force_zero", "zero of the ring force on the prolate past its free shape"),
            ("oblate_end", "smallest r of the oblate branch (its fold or pole contact)"),
            ("oblate_fold", "fold of the oblate branch toward small r"),
            ("oblate_force_zero", "zero of the ring force on the oblate below its free shape"),
        ),
        figure="3c",
        switched_inits=("asymmetric",),
    ),
    "impurity": Family(
        name="impurity",
        parameter=None,
        parameter_long_name="",
        inits=(),
        boundaries=(),
        figure="4-9",
    ),
}

#: the families held by a filament, whose phase diagrams are swept in (v, parameter)
FILAMENTS: tuple[str, ...] = tuple(k for k, f in FAMILIES.items() if f.parameter is not None)


def family(name: str) -> Family:
    """The family ``name``; ValueError naming the valid ones otherwise."""
    try:
        return FAMILIES[name]
    except KeyError:
        raise ValueError(f"unknown family {name!r}: must be one of {', '.join(FAMILIES)}") from None
