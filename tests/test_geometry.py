"""Exact geometry: the sphere, spheroids, stencils and gradients of the discrete functionals."""

import math

import numpy as np
import pytest

from vesicle.model.geometry import Geometry
from vesicle.model.operators import odd_quadrature_weights, stencil_matrix
from vesicle.model.shapes import legendre, sphere, spheroid


@pytest.mark.parametrize("n", [60, 120, 240])
def test_sphere_curvatures_and_energy(n):
    geo = sphere(n).geometry()
    tol = 1e-6 if n >= 120 else 1e-5
    assert np.max(np.abs(geo.c1 - 1)) < tol
    assert np.max(np.abs(geo.c2 - 1)) < tol
    assert np.max(np.abs(geo.h - 2)) < tol
    assert abs(geo.energy() - 1) < tol
    assert abs(geo.area - 4 * math.pi) < 4 * math.pi * tol
    assert abs(geo.reduced_volume - 1) < tol


def test_sphere_of_radius_R():
    n, radius = 120, 2.5
    s = sphere(n)
    geo = Geometry(radius * s.rho, radius * s.z)
    assert np.max(np.abs(geo.h - 2 / radius)) < 1e-6
    assert abs(geo.energy() - 1) < 1e-6  # scale invariant
    assert abs(geo.area / (4 * math.pi * radius**2) - 1) < 1e-7
    assert abs(geo.volume / (4 * math.pi * radius**3 / 3) - 1) < 1e-7


def test_stencils_fourth_order():
    """Derivatives of smooth fields of both parities converge at fourth order."""
    errs = []
    for n in (40, 80):
        u = np.arange(n + 1) * math.pi / n
        h = math.pi / n
        odd = np.sin(u) + 0.3 * np.sin(3 * u)
        even = np.cos(2 * u) + np.cos(u)
        e1 = np.max(np.abs(stencil_matrix(n, 1, -1) @ odd / h - (np.cos(u) + 0.9 * np.cos(3 * u))))
        e2 = np.max(np.abs(stencil_matrix(n, 2, 1) @ even / h**2 + 4 * np.cos(2 * u) + np.cos(u)))
        errs.append((e1, e2))
    for k in range(2):
        order = math.log2(errs[0][k] / errs[1][k])
        assert order > 3.8


def test_quadrature_fourth_order():
    errs = []
    for n in (40, 80):
        u = np.arange(n + 1) * math.pi / n
        f = np.sin(u) * (1 + np.cos(u) ** 2)  # odd about both ends
        exact = 2 + 2 / 3
        errs.append(abs(odd_quadrature_weights(n) @ f * (math.pi / n) - exact))
    assert math.log2(errs[0] / errs[1]) > 3.8


def test_spheroid_targets_and_equal_spacing():
    for kind in ("prolate", "oblate"):
        geo = spheroid(120, 0.7, kind).geometry()
        assert abs(geo.reduced_volume - 0.7) < 1e-10
        assert abs(geo.area - 4 * math.pi) < 1e-10
        assert np.ptp(geo.chords) / np.mean(geo.chords) < 0.01


def test_legendre_start_has_the_mode():
    from vesicle.impurities.spectra import shape_spectrum

    c = legendre(120, {3: 1e-3})
    spec = shape_spectrum(c.rho, c.z, 6)
    assert abs(spec[3] - 1e-3) < 2e-5
    assert np.all(np.abs(spec[[2, 4, 5, 6]]) < 2e-5)


@pytest.mark.parametrize("which", ["area", "volume"])
def test_constraint_gradients_match_finite_differences(which):
    c = spheroid(40, 0.8, "prolate")
    geo = c.geometry()
    gr, gz = geo.area_gradient() if which == "area" else geo.volume_gradient()
    rng = np.random.default_rng(1)
    dr = rng.normal(size=41)
    dz = rng.normal(size=41)
    dr[0] = dr[-1] = 0.0
    eps = 1e-6

    def f(a, b):
        g = Geometry(c.rho + a * dr, c.z + a * dz)
        return g.area if which == "area" else g.volume

    fd = (f(eps, 0) - f(-eps, 0)) / (2 * eps)
    assert abs(fd - (gr @ dr + gz @ dz)) < 1e-7 * max(1, abs(fd))
