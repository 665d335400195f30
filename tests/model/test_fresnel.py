"""Schlick's Fresnel with F0 = 0.06 (Sec. 5.2)."""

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
