"""Schlick's Fresnel with F0 = 0.06 (Sec. 5.2), and the exact dielectric's of a known index."""

import numpy as np
import pytest

from paper_repro.model import fresnel


def test_f0_is_ior_1_65():
    assert fresnel.f0_from_ior(1.65) == pytest.approx(fresnel.F0, abs=5e-4)


def test_schlick_limits_and_monotone():
    c = np.linspace(0, 1, 101)
    F = np.asarray(fresnel.schlick(c))
    assert F[-1] == pytest.approx(0.06)
    assert F[0] == pytest.approx(1.0)
    assert np.all(np.diff(F) < 0)
    assert float(fresnel.schlick(np.cos(np.radians(45)))) == pytest.approx(0.06 + 0.94 * (1 - np.sqrt(0.5)) ** 5)


def test_cancel_then_restore_is_identity():
    a = np.array([0.2, 0.5])
    np.testing.assert_allclose(fresnel.restore(fresnel.cancel(a, 0.7), 0.7), a)
    np.testing.assert_allclose(fresnel.cancel(a, 1.0), a)  # no change at normal incidence
    assert float(fresnel.restore(1.0, 0.0)) == pytest.approx(1 / 0.06)  # grazing: everything reflects


def test_exact_dielectric_is_the_simulators_and_inverts_f0():
    """The exact dielectric reflectance against the simulator's own (Cook and Torrance's form), to
    1e-5; :func:`dielectric_eta` is :func:`f0_from_ior`'s inverse."""
    from paper_repro.simulate import brdf

    c = np.linspace(0.01, 1.0, 50)
    for ior in (1.3, 1.5, 1.6488):
        np.testing.assert_allclose(fresnel.dielectric_fresnel(c, ior), brdf.fresnel_dielectric(c, ior), rtol=1e-5, atol=1e-7)
    assert fresnel.f0_from_ior(fresnel.dielectric_eta(0.04)) == pytest.approx(0.04)
    assert float(fresnel.dielectric_fresnel(1.0)) == pytest.approx(fresnel.F0, rel=1e-6)


def test_ratio_is_schlicks_or_the_dielectrics():
    """The Fresnel factor across a lobe: Schlick's ratio at eta 0 (at F0, or a metal's METAL_F0),
    the exact dielectric's at eta > 1."""
    cd, co = np.array([0.9, 0.5, 0.2]), np.array([0.7, 0.7, 0.7])
    np.testing.assert_allclose(fresnel.ratio(cd, co), np.asarray(fresnel.schlick(cd)) / np.asarray(fresnel.schlick(co)), rtol=1e-6)
    exact = np.asarray(fresnel.dielectric_fresnel(cd, 1.5)) / np.asarray(fresnel.dielectric_fresnel(co, 1.5))
    np.testing.assert_allclose(fresnel.ratio(cd, co, 1.5), exact, rtol=1e-6)
    assert not np.allclose(exact, np.asarray(fresnel.ratio(cd, co)), rtol=0.05)
    metal = np.asarray(fresnel.schlick(cd, fresnel.METAL_F0)) / np.asarray(fresnel.schlick(co, fresnel.METAL_F0))
    np.testing.assert_allclose(fresnel.ratio(cd, co, 0.0, fresnel.METAL_F0), metal, rtol=1e-6)
    assert np.all(np.abs(metal - 1) < 0.15)  # nearly flat: 1.14 at cos 0.2 where Schlick's at 0.06 is 5.9
