"""vesicle: shapes of axisymmetric lipid vesicles with filaments and impurities.

Implements the purely dissipative Helfrich dynamics of Shibuya, Saito and Hyuga (2000),
its equilibria, the rod and ring filaments, and curvature-coupled impurities.
All quantities are in the dimensionless units of :mod:`vesicle.model.units`.
"""

from vesicle.model.datasets import package_version as _package_version

__version__ = _package_version()
