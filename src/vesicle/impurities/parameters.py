"""The parameters of the impurity dynamics (Eq. 23 and the pressure) and their checks.

:class:`ImpurityParams` holds the dimensionless coefficients of Eqs. 16-18 and 21 in the
units of Eq. 23, validates them, and gives the shape problem of Sec. 5 (area fixed at 4π,
pressure given) and the linear rates of Eqs. 25-26 for them
(:mod:`vesicle.impurities.linear_theory`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from vesicle.errors import check_finite, check_range
from vesicle.impurities.linear_theory import growth_rates, most_unstable_mode
from vesicle.model.dynamics import Problem

__all__ = ["ImpurityParams"]


@dataclass(frozen=True)
class ImpurityParams:
    r"""The dimensionless parameters of Eq. 23 and the pressure.

    Parameters
    ----------
    b : gradient coefficient B/(κR0⁴) of Eq. 17, > 0.
    a2 : quadratic coefficient A2/(κR0²) of Eq. 18 (any sign; a2 < 0 separates).
    a4 : quartic coefficient A4/(κR0⁶) of Eq. 18, ≥ 0.
    lam : coupling Λ/(κR0) of Eq. 16.
    d : mobility ηDR0⁴ of Eq. 21, > 0.
    c0 : spontaneous curvature C0 R0.
    p : pressure P R0³/κ (held fixed).

    Raises
    ------
    ParameterError
        If a value is not a finite real number or outside its range.
    """

    b: float
    a2: float
    a4: float
    lam: float
    d: float
    c0: float = 0.0
    p: float = 0.0

    def __post_init__(self) -> None:
        for name in ("a2", "lam", "c0", "p"):
            object.__setattr__(self, name, check_finite(name, getattr(self, name)))
        object.__setattr__(self, "b", check_range("b", self.b, 0.0, None, lo_open=True))
        object.__setattr__(self, "d", check_range("d", self.d, 0.0, None, lo_open=True))
        object.__setattr__(self, "a4", check_range("a4", self.a4, 0.0, None))
        check_range("c0", self.c0, -50.0, 50.0)

    @property
    def problem(self) -> Problem:
        """The shape problem: area fixed at 4π by σ, pressure p given (Sec. 5)."""
        return Problem(mode="area_pressure", pressure=self.p, c0=self.c0)

    def as_dict(self) -> dict[str, float]:
        return asdict(self)

    def growth_rates(self, l: Any) -> tuple[Any, Any]:
        """β±(l) of Eq. 26 for these parameters."""
        return growth_rates(l, self.b, self.a2, self.lam, self.d, self.c0, self.p, a4=self.a4)

    def l_star(self, l_min: int = 2) -> int:
        """The most unstable mode l* of Eq. 25 (l ≥ ``l_min``)."""
        return most_unstable_mode(
            self.b, self.a2, self.lam, self.d, self.c0, self.p, l_min=l_min, a4=self.a4
        ).l
