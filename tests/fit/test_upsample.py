"""Data-dependent upsampling (paper Sec. 7.2, Eq. 13): ``paper_repro.fit.upsample``."""

import jax
import numpy as np
import pytest

from paper_repro.capture.readers import box_mean
from paper_repro.fit import upsample as up

R_EDGE = 4  # 16x16 -> 64x64


def _edge_scene(rng, noise=0.01):
    """Two materials separated by a sharp, off-grid circular edge at 64x64.

    Data = material signature (K = 24, positive) + noise; solution = material parameters (M = 3).
    Low resolution = 4x4 block means of both (the data are linear; the edge pixels are mixed).
    """
    K, M, H = 24, 3, 64
    sig = rng.uniform(0.2, 1.0, (2, K))
    par = np.array([[0.9, 0.1, 0.5], [0.2, 0.8, 0.05]])
    y, x = np.mgrid[0:H, 0:H] + 0.5
    dist = np.hypot(y - 31.3, x - 33.7) - 19.3  # signed distance to the edge, in fine pixels
    label = (dist < 0).astype(int)
    Z_hi = sig[label] + noise * sig.mean() * rng.standard_normal((H, H, K))
    U_hi = par[label]
    return Z_hi, U_hi, dist


@pytest.fixture(scope="module")
def edge():
    rng = np.random.default_rng(7)
    Z_hi, U_true, dist = _edge_scene(rng)
    Z_lo, U_lo = box_mean(Z_hi, R_EDGE), box_mean(U_true, R_EDGE)
    U, w = up.upsample(Z_lo, U_lo, Z_hi, return_weights=True)
    return dict(Z_hi=Z_hi, U_true=U_true, dist=dist, Z_lo=Z_lo, U_lo=U_lo, U=U, w=w)


def _rmse(a, b, sel):
    return float(np.sqrt(np.mean((a[sel] - b[sel]) ** 2)))


def test_sharp_edge_beats_bilinear(edge):
    U, U_true, dist = edge["U"], edge["U_true"], edge["dist"]
    assert U.shape == U_true.shape and U.dtype == np.float32
    bilinear = np.asarray(jax.image.resize(edge["U_lo"], U_true.shape, "linear"))
    band = np.abs(dist) < 2 * R_EDGE  # fine pixels within two coarse pixels of the edge
    everywhere = np.ones_like(band)
    err_band, err_bil_band = _rmse(U, U_true, band), _rmse(bilinear, U_true, band)
    err_all, err_bil_all = _rmse(U, U_true, everywhere), _rmse(bilinear, U_true, everywhere)
    # measured (seed 7): near the edge 0.0017 vs bilinear 0.110; everywhere 0.0014 vs 0.076
    assert err_bil_band > 0.08
    assert err_band < 0.005
    assert err_band < 0.05 * err_bil_band
    assert err_all < 0.05 * err_bil_all
    assert np.max(np.abs(U - U_true)[band]) < 0.03  # measured 0.008


def test_weights_nonnegative_sum_to_one_and_reproduce_U(edge):
    w, U, U_lo = edge["w"], edge["U"], edge["U_lo"]
    assert w.shape == (64, 64, 25) and w.dtype == np.float32
    assert np.all(w >= 0)
    s = w.sum(-1)
    assert np.max(np.abs(s - 1)) < 0.02 and np.median(np.abs(s - 1)) < 0.002  # 0.008, 0.0007
    # U_hi = sum_m w_m U_lo[m], neighbours ordered as neighbourhood_offsets (clamped at borders)
    off = up.neighbourhood_offsets(5)
    assert off.shape == (25, 2) and tuple(off[12]) == (0, 0)
    y, x = np.mgrid[0:64, 0:64]
    ny = np.clip(y[..., None] // R_EDGE + off[:, 0], 0, 15)
    nx = np.clip(x[..., None] // R_EDGE + off[:, 1], 0, 15)
    U_from_w = np.einsum("yxn,yxnm->yxm", w, U_lo[ny, nx])
    np.testing.assert_allclose(U_from_w, U, atol=1e-5)


def test_sum_of_weights_follows_the_soft_constraint():
    # uniform neighbourhood with data a, fine data c*a: sum w = (c + lam^2) / (1 + lam^2)
    rng = np.random.default_rng(3)
    a = rng.uniform(0.5, 1.0, 10)
    Z_lo = np.broadcast_to(a, (6, 6, 10))
    U_lo = np.ones((6, 6, 1))
    for lam in (0.5, 1.0, 3.0):
        U = up.upsample(Z_lo, U_lo, 0.5 * Z_lo, sum_weight=lam, iterations=200)
        np.testing.assert_allclose(U[..., 0], (0.5 + lam**2) / (1 + lam**2), rtol=2e-3)


def test_flat_data_falls_back_to_nearest_neighbour():
    # data that cannot tell the neighbours apart (constant, or zero) -> the containing pixel
    U_lo = np.random.default_rng(5).uniform(size=(6, 6, 2))
    nearest = np.repeat(np.repeat(U_lo, 2, axis=0), 2, axis=1)
    for value in (1.0, 0.0):
        Z_lo, Z_hi = np.full((6, 6, 4), value), np.full((12, 12, 4), value)
        # (not exact: float32 rounding in (Q + rho I)^-1 lets ADMM drift along the flat optimum)
        np.testing.assert_allclose(up.upsample(Z_lo, U_lo, Z_hi), nearest, atol=2e-3)


def test_identity_data_r1_reproduces_solution():
    rng = np.random.default_rng(11)
    Z = rng.uniform(0.0, 1.0, (12, 10, 30))
    U = up.upsample(Z, Z, Z, n_components=None)
    np.testing.assert_allclose(U, Z, rtol=0, atol=5e-4)  # measured 5e-5
    # with U_lo = Z_lo, U_hi = sum w Z_lo: data that are convex combinations of neighbours are
    # reproduced too (here the solver has to move away from its single-neighbour start)
    Z_mix = 0.3 * Z + 0.7 * Z[:, np.minimum(np.arange(10) + 1, 9)]
    U = up.upsample(Z, Z, Z_mix, n_components=None)
    # measured (50 iterations): RMS 5e-4, max 2e-3 (1000 iterations: 8e-6, 5e-5)
    assert np.sqrt(np.mean((U - Z_mix) ** 2)) < 2e-3 and np.max(np.abs(U - Z_mix)) < 1e-2


def test_options_agree(edge):
    Z_lo, U_lo, Z_hi, U = edge["Z_lo"], edge["U_lo"], edge["Z_hi"], edge["U"]
    # chunking (3 coarse rows per batch: 16 = 5 x 3 + 1, so the last batch is padded)
    U_chunked = up.upsample(Z_lo, U_lo, Z_hi, chunk=3 * 16 * R_EDGE**2)
    # not bitwise: XLA vectorises the two block shapes differently and the ill-conditioned
    # problems amplify the rounding (measured 2e-4)
    np.testing.assert_allclose(U_chunked, U, atol=1e-3)
    # the data are rank 2 + noise: 4 principal components change nothing visible
    U_pca = up.upsample(Z_lo, U_lo, Z_hi, n_components=4)
    assert np.max(np.abs(U_pca - U)) < 0.02
    basis = up.principal_basis(Z_lo, 4)
    np.testing.assert_allclose(basis.T @ basis, np.eye(4), atol=1e-5)
    assert up.project(Z_hi, basis).shape == (64, 64, 4)
    # complex data = real and imaginary parts as separate entries; (h, w) solution -> (H, W)
    Zc_lo = Z_lo[..., :12] + 1j * Z_lo[..., 12:]
    Zc_hi = Z_hi[..., :12] + 1j * Z_hi[..., 12:]
    U_c = up.upsample(Zc_lo, U_lo[..., 0], Zc_hi, n_components=None)
    U_r = up.upsample(Z_lo, U_lo, Z_hi, n_components=None)
    assert U_c.shape == (64, 64)
    np.testing.assert_allclose(U_c, U_r[..., 0], atol=1e-4)


def test_masks(edge):
    Z_lo, U_lo, Z_hi, U_true = (edge[k].copy() for k in ("Z_lo", "U_lo", "Z_hi", "U_true"))
    valid_lo = np.ones((16, 16), bool)
    valid_lo[3, 4] = False
    Z_lo[3, 4] = np.nan
    U_lo[3, 4] = np.nan
    valid_hi = np.ones((64, 64), bool)
    valid_hi[40:44, 8:14] = False
    Z_hi[40:44, 8:14] = np.nan
    U, w = up.upsample(Z_lo, U_lo, Z_hi, valid_lo=valid_lo, valid_hi=valid_hi, return_weights=True)
    assert np.all(np.isfinite(U))
    # the invalid coarse pixel gets no weight from any fine pixel
    off = up.neighbourhood_offsets(5)
    y, x = np.mgrid[0:64, 0:64]
    ny = np.clip(y[..., None] // R_EDGE + off[:, 0], 0, 15)
    nx = np.clip(x[..., None] // R_EDGE + off[:, 1], 0, 15)
    assert np.all(w[(ny == 3) & (nx == 4)] == 0)
    # missing fine data: the coarse pixel's own data stand in (far from the edge here)
    assert np.max(np.abs(U - U_true)[40:44, 8:14]) < 0.02
    assert np.max(np.abs(U - U_true)[np.abs(edge["dist"]) > 8]) < 0.02


def test_box_mean():
    Z = np.arange(4 * 6 * 2, dtype=np.float64).reshape(4, 6, 2)
    D = box_mean(Z, 2)
    assert D.shape == (2, 3, 2) and D.dtype == np.float64
    np.testing.assert_allclose(D[0, 0], Z[:2, :2].mean(axis=(0, 1)))
    Zc = (Z + 1j * Z).astype(np.complex64)
    assert box_mean(Zc, 2).dtype == np.complex64
    np.testing.assert_array_equal(box_mean(Z, 1), Z)
    with pytest.raises(ValueError, match="divisible"):
        box_mean(Z, 4)
    with pytest.raises(ValueError, match="factor"):
        box_mean(Z, 0)


def test_errors_name_the_problem():
    rng = np.random.default_rng(0)
    Z_lo, U_lo = rng.uniform(size=(4, 4, 3)), rng.uniform(size=(4, 4, 2))
    Z_hi = rng.uniform(size=(8, 8, 3))
    with pytest.raises(ValueError, match="Z_lo must have shape"):
        up.upsample(Z_lo[0, 0], U_lo, Z_hi)
    with pytest.raises(ValueError, match="U_lo spatial shape"):
        up.upsample(Z_lo, U_lo[:3], Z_hi)
    with pytest.raises(ValueError, match="integer multiple"):
        up.upsample(Z_lo, U_lo, Z_hi[:7])
    with pytest.raises(ValueError, match="integer multiple"):
        up.upsample(Z_lo, U_lo, rng.uniform(size=(8, 12, 3)))
    with pytest.raises(ValueError, match="data vectors"):
        up.upsample(Z_lo, U_lo, Z_hi[..., :2])
    with pytest.raises(ValueError, match="window"):
        up.upsample(Z_lo, U_lo, Z_hi, window=4)
    with pytest.raises(ValueError, match="real"):
        up.upsample(Z_lo, U_lo + 1j, Z_hi)
    with pytest.raises(ValueError, match="valid_hi must have shape"):
        up.upsample(Z_lo, U_lo, Z_hi, valid_hi=np.ones((4, 4), bool))
    bad = Z_hi.copy()
    bad[5, 6, 1] = np.nan
    with pytest.raises(ValueError, match=r"Z_hi has non-finite .* \(y=5, x=6\).*valid_hi=False"):
        up.upsample(Z_lo, U_lo, bad)
    bad = U_lo.copy()
    bad[1, 2] = np.inf
    with pytest.raises(ValueError, match=r"U_lo has non-finite .* \(y=1, x=2\).*valid_lo=False"):
        up.upsample(Z_lo, bad, Z_hi)
