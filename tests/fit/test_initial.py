"""App. D's initial guess (paper_repro.fit.initial)."""


import jax.numpy as jnp
import numpy as np
import pytest

from paper_repro import model
from paper_repro.fit import initial


def test_initial_guess_is_exact_under_its_assumptions(synthetic):
    """App. D: with no diffuse part and the lobe of (sigma0, gamma0, n0), a_s,0 is the true albedo."""
    pre, _, _ = synthetic
    P = pre.n_pixels
    th = np.tile(model.pack(np.zeros(3), [0.3, 0.5, 0.7], 0.03, 1.03, np.zeros(2)), (P, 1)).astype(np.float32)
    Z = np.asarray(model.spectrum(jnp.asarray(th), pre))
    g = initial.initial_theta(Z, pre)
    np.testing.assert_allclose(g[:, 3:6], th[:, 3:6], rtol=1e-4)
    with pytest.raises(ValueError, match="frequencies"):
        initial.initial_theta(Z[:, :2], pre._replace(frame=pre.frame._replace(omega=pre.frame.omega[:2])))
