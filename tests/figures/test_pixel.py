"""paper_repro.figures.pixel: one pixel's data and fit (Figs. 2-4, the explorer)."""

import jax.numpy as jnp
import numpy as np
import pytest
import xarray as xr

from paper_repro import model
from paper_repro.figures import pixel, pixel_plots
from paper_repro.capture import patterns
from paper_repro.model.emission import MonitorEmission
from paper_repro.capture.setup import desktop

SETUP, EMISSION = desktop(), MonitorEmission(0.8)
P = np.array([0.1, -0.05, 0.0])
THETA = model.pack([0.5, 0.4, 0.3], [0.6, 0.6, 0.6], 0.08, 1.6, [0.02, -0.01])


def _spectrum(omega):
    pre = model.precompute(SETUP, P[None], EMISSION, omega)
    return np.asarray(model.spectrum(jnp.asarray(THETA[None]), pre))[0]  # (F, 3)


def test_inverse_ft_of_all_low_frequencies_is_the_primal_function():
    """Convention check (Eq. 5 vs Eq. 9): the model's spectrum at every integer frequency up to
    |w|_inf = 24, summed as a Fourier series, is f_0 itself on the line through the lobe's peak."""
    K = 24
    u = np.arange(-K, K + 1)
    omega = np.stack(np.meshgrid(u, u), -1).reshape(-1, 2)
    xstar = pixel.lobe_peak(THETA, P, SETUP)
    x1 = np.linspace(-2, 2, 41)
    rec = pixel.inverse_ft(_spectrum(omega), omega, np.stack([x1, np.full_like(x1, xstar[1])], -1))
    _, f, _, _ = pixel.primal_line(THETA, P, SETUP, EMISSION, x1, xstar[1])
    assert rec.shape == (41, 3)
    np.testing.assert_allclose(rec, f, atol=2e-3 * f.max())


def test_axis_inverse_ft_is_the_projection_and_sparse_sets_ring():
    """The horizontal-axis samples are the 1-D transform of the projection over x_2; the
    capture's sparse set of them gives a ringing, partly negative curve."""
    k = np.arange(0, 41)
    x1 = np.linspace(-2.5, 2.5, 51)
    Z = _spectrum(np.stack([k, 0 * k], -1))
    _, proj, dif, spec = pixel.projection(THETA, P, SETUP, EMISSION, x1)
    np.testing.assert_allclose(proj, dif + spec)
    np.testing.assert_allclose(pixel.inverse_ft_axis(Z, k, x1), proj, atol=2e-3 * proj.max())
    ks = np.array([0, 1, 2, 3, 4, 6, 10, 20, 40])
    sparse = pixel.inverse_ft_axis(Z[ks], ks, x1)
    assert sparse.min() < -0.02 * proj.max()  # ringing
    assert proj.min() >= 0


def test_inverse_ft_conjugate_completion_and_errors():
    omega = np.array([[0, 0], [3, 1]])
    Z = np.array([2.0 + 0j, 1 - 1j])
    x = np.array([[0.3, -0.2]])
    both = pixel.inverse_ft(np.r_[Z, np.conj(Z[1:])], np.r_[omega, -omega[1:]], x)
    np.testing.assert_allclose(pixel.inverse_ft(Z, omega, x), both)
    with pytest.raises(ValueError):
        pixel.inverse_ft(Z, omega[:1], x)
    with pytest.raises(ValueError):
        pixel.inverse_ft(Z, omega, np.zeros((2, 3)))
    with pytest.raises(ValueError):
        pixel.inverse_ft_axis(Z, np.array([0, -1]), x[0])


def test_model_slice_parts_and_shapes():
    ms = pixel.model_slice(THETA, P, SETUP, EMISSION, k=[0, 1, 6, 40])
    assert ms.total.shape == ms.diffuse.shape == ms.specular.shape == (4, 3)
    np.testing.assert_allclose(ms.total, ms.diffuse + ms.specular)
    np.testing.assert_allclose(ms.total, _spectrum(np.array([[0, 0], [1, 0], [6, 0], [40, 0]])), rtol=1e-6, atol=1e-12)
    assert abs(ms.diffuse[-1]).max() < 1e-6 * abs(ms.diffuse[0]).max()  # the diffuse part has faded by 40
    y = pixel.model_slice(THETA, P, SETUP, EMISSION, k=[2], axis="y")
    np.testing.assert_allclose(y.total, _spectrum(np.array([[0, 2]])), rtol=1e-6)
    with pytest.raises(ValueError, match="axis"):
        pixel.model_slice(THETA, P, SETUP, EMISSION, axis="z")
    with pytest.raises(ValueError, match="theta"):
        pixel.model_slice(THETA[:5], P, SETUP, EMISSION)


def test_falloff_frequency():
    k = np.r_[0, np.geomspace(0.5, 60, 50)]
    mag = np.exp(-0.5 * (k / 5) ** 2)[:, None] * np.ones(3)
    ms = pixel.ModelSlice(k, mag + 0j, mag + 0j, 0 * mag + 0j)
    assert pixel.falloff_frequency(ms, np.exp(-0.5 * 4)) == pytest.approx(10, rel=0.02)
    assert pixel.falloff_frequency(ms, 1e-300) == np.inf
    with pytest.raises(ValueError):
        pixel.falloff_frequency(ms, 0.0)


def _fake_capture(N=4):
    freqs = np.r_[patterns.capture_frequencies(), patterns.held_out_frequencies()]
    F = len(freqs)
    rng = np.random.default_rng(0)
    sp = rng.normal(size=(F, N, N, 3, 2)).astype(np.float32)
    return xr.Dataset({"spectrum": (("frequency", "y", "x", "channel", "part"), sp)},
                      coords={"freq_x": ("frequency", freqs[:, 0]), "freq_y": ("frequency", freqs[:, 1]),
                              "held_out": ("frequency", (np.arange(F) >= 33).astype(np.int8))}), sp, freqs


def test_data_slice_picks_the_axis():
    ds, sp, freqs = _fake_capture()
    s = pixel.data_slice(ds, 1, 2)
    np.testing.assert_array_equal(s.k, [0, 1, 2, 3, 4, 5, 6, 8, 10, 14, 20, 30, 40])
    np.testing.assert_array_equal(s.held_out, np.isin(s.k, [5, 8, 14, 30]))
    j = int(np.flatnonzero((freqs == [20, 0]).all(-1))[0])
    np.testing.assert_allclose(s.Z[s.k == 20][0], sp[j, 1, 2, :, 0] + 1j * sp[j, 1, 2, :, 1])
    sy = pixel.data_slice(ds, 0, 0, "y")
    j = int(np.flatnonzero((freqs == [0, 6]).all(-1))[0])
    np.testing.assert_allclose(sy.Z[sy.k == 6][0], sp[j, 0, 0, :, 0] + 1j * sp[j, 0, 0, :, 1])
    with pytest.raises(IndexError):
        pixel.data_slice(ds, 4, 0)
    with pytest.raises(TypeError):
        pixel.data_slice(ds, 1.5, 0)


def test_select_points_by_rule_at_any_size():
    for N in (16, 40):
        u = np.arange(N) / N
        X, Y = np.meshgrid(u, u)
        sigma = np.full((N, N), 0.25)  # paper: diffuse
        a_s = np.full((N, N), 0.03)
        a_d = np.full((N, N, 3), 0.8)
        quad = [(X < 0.5) & (Y < 0.5), (X >= 0.5) & (Y < 0.5), (X < 0.5) & (Y >= 0.5)]
        for m, (s, a, d) in zip(quad, [(0.15, 0.06, 0.4), (0.05, 0.4, 0.5), (0.005, 0.9, 0.6)]):
            sigma[m], a_s[m], a_d[m] = s, a, d
        pts = pixel.select_points(a_d, np.repeat(a_s[..., None], 3, -1), sigma)
        assert sigma[pts["P1"]] == 0.05 and sigma[pts["P2"]] == 0.25 and sigma[pts["P3"]] == 0.15 and sigma[pts["P4"]] == 0.005
        for y, x in pts.values():  # away from the material edges
            assert 1 <= y < N - 1 and 1 <= x < N - 1
    with pytest.raises(ValueError):
        pixel.select_points(a_d[..., 0], a_s, sigma)


def _model_capture(N=4):
    """A fake capture whose spectrum is the model's own (no gap), with the attributes the
    pixel views read, and a matching fake result."""
    from paper_repro.capture.readers import sample_points

    ds, _, freqs = _fake_capture(N)
    ds = ds.assign_coords(x=np.linspace(-0.45, 0.45, N), y=np.linspace(0.45, -0.45, N))
    ds.attrs.update(setup=SETUP.as_dict(), sample_size_units=1.2)
    pts = sample_points(ds).reshape(-1, 3)
    theta = np.tile(THETA, (N * N, 1))
    pre = model.precompute(SETUP, pts, EMISSION, freqs)
    Z = np.asarray(model.spectrum(jnp.asarray(theta), pre))  # (P, F, 3)
    sp = np.stack([Z.real, Z.imag], -1).transpose(1, 0, 2, 3).reshape(len(freqs), N, N, 3, 2)
    ds["spectrum"] = (("frequency", "y", "x", "channel", "part"), sp)
    a_d, a_s, sigma, _, n = (np.asarray(v) for v in model.unpack(jnp.asarray(theta)))
    res = xr.Dataset({"theta": (("y", "x", "unknown"), theta.reshape(N, N, 10)), "a_d": (("y", "x", "channel"), a_d.reshape(N, N, 3)),
                      "a_s": (("y", "x", "channel"), a_s.reshape(N, N, 3)), "sigma": (("y", "x"), sigma.reshape(N, N)),
                      "normal": (("y", "x", "component"), n.reshape(N, N, 3))})
    return ds, res


def test_held_out_errors_vanish_for_the_model_itself():
    ds, res = _model_capture()
    pixels = np.array([0, 5, 15])
    err = pixel.held_out_errors(res.theta.values.reshape(-1, 10)[pixels], ds, EMISSION, pixels)
    assert err.shape == (3,) and err.max() < 1e-6
    with pytest.raises(ValueError, match="theta"):
        pixel.held_out_errors(res.theta.values.reshape(-1, 10)[:2], ds, EMISSION, pixels)


def test_draw_pixel_draws_every_panel():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ds, res = _model_capture()
    fig = plt.figure(figsize=(12, 6))
    theta = pixel_plots.draw_pixel(fig, ds, res, EMISSION, 1, 2, name="FAKE")
    np.testing.assert_allclose(theta, THETA)
    assert len(fig.axes) >= 7  # two spectra, the lobe, four maps (+ colour bars)
    with pytest.raises(IndexError):
        pixel_plots.draw_pixel(fig, ds, res, EMISSION, 9, 0)
    plt.close(fig)
