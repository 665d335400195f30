r"""Data-dependent upsampling of a per-pixel solution (paper Sec. 7.2, Eq. 13).

The solver fits the reflectance model at low resolution only (32, 64, 128, 512 pixels, Sec. 7) and
carries each solution to the next, finer resolution -- and finally from 512x512 to the full
1024x1024 data resolution -- with a scheme that "in spirit resembles joint bilateral upsampling":
the *measurements* are available at the fine resolution, and they tell which coarse pixels a fine
pixel resembles.

Notation (paper Sec. 7.2). :math:`Z^{hi}_I \in \mathbb R^K` is the data vector of high-resolution
pixel :math:`I`, :math:`Z^{lo}_i` and :math:`U^{lo}_i \in \mathbb R^M` the data and the solution of
low-resolution pixel :math:`i`; :math:`i(I)` is the low-resolution pixel containing :math:`I` and
:math:`q(I)` the :math:`5\times5` window of low-resolution pixels around :math:`i(I)` (indices
clamped at the image border, i.e. the border pixels are replicated). Independently for every
:math:`I` we solve Eq. (13) with the soft constraint :math:`\sum_m w_m = 1` appended as one more
residual row,

.. math::

    w^\ast = \operatorname*{argmin}_{w \ge 0}\;
        \Big\| \frac{Z^{hi}_I - \sum_{m\in q} w_m Z^{lo}_m}{s_i} \Big\|^2
        + \lambda^2 \Big(\sum_{m\in q} w_m - 1\Big)^2 ,
    \qquad
    s_i^2 = \frac{1}{|q|}\sum_{m \in q} \|Z^{lo}_m\|^2 ,

and set :math:`U^{hi}_I = \sum_{m \in q} w^\ast_m U^{lo}_m`, i.e. the fine pixel's data is explained
as a (nearly) convex combination of its coarse neighbours' data and the solution is blended with
the same weights.

The weight of the constraint (``sum_weight`` :math:`=\lambda`, default 1). Eq. (13) does not say
how strongly :math:`\sum w = 1` is imposed. Its residual is dimensionless while the data residual
has the units (and the magnitude) of the measurements, so the data term is divided by the
neighbourhood's RMS data norm :math:`s_i`. After this the two are comparable: :math:`\lambda = 1`
charges a weight sum of :math:`1 \pm \delta` as much as a data misfit of :math:`\delta` times a
typical neighbour's data vector. For a fine pixel whose data is :math:`c` times its (uniform)
neighbourhood's the solution is :math:`\sum w = (c + \lambda^2)/(1 + \lambda^2)`: a large
:math:`\lambda` forces convex combinations (the blended parameters stay inside the
neighbourhood's range, also for non-linear parameters such as glossiness or normals), a small one
lets the weights absorb brightness changes. The normalisation makes the choice independent of
exposure, of the data's units and of its length :math:`K`; without it the constraint would be
irrelevant for bright and dominant for dark pixels. :math:`\lambda = 1`, the "comparable" weight,
is a soft constraint in the paper's sense: where the data are explained by a convex combination
(the usual case: block-averaged data, edges between materials) the weights sum to 1 within the
noise (0.07 % median, 0.8 % worst in the tests), and a darker or brighter fine pixel moves the
sum only half-way.

Solver. Per pixel this is a 25-variable non-negative quadratic programme
:math:`\min_{w\ge0} \tfrac12 w^\top Q w - c^\top w` with
:math:`Q = A^\top A / s^2 + \lambda^2 \mathbf 1 \mathbf 1^\top` and
:math:`c = A^\top Z^{hi}_I / s^2 + \lambda^2 \mathbf 1` (:math:`A` the :math:`K\times25` matrix of
the neighbours' data). :math:`Q` depends only on the coarse pixel :math:`i`, so it is formed once
per coarse pixel and shared by its :math:`r^2` fine pixels. Neighbouring data vectors are nearly
parallel, so :math:`Q` is very ill-conditioned and (accelerated) projected gradient converges
slowly (FISTA with restarts needed >1000 steps to reach the exact NNLS solution's accuracy in our
tests). We therefore run a fixed number of ADMM iterations (over-relaxed, :math:`\alpha = 1.6`;
Boyd et al. 2011, Sec. 3.4.3) on :math:`w = z`, :math:`z \ge 0`:

.. math::  x \leftarrow (Q + \rho I)^{-1}(c + \rho(z - u)),\quad
           \hat x = \alpha x + (1-\alpha) z,\quad
           z \leftarrow \max(\hat x + u, 0),\quad u \leftarrow u + \hat x - z,

with :math:`(Q + \rho I)^{-1}` inverted once per coarse pixel, :math:`\rho = 0.01` times the mean
diagonal of :math:`Q`, the non-negative iterate :math:`z` returned, and the start
:math:`z = e_{m^\ast}`, all weight on the single neighbour that explains the data best
(:math:`m^\ast = \operatorname{argmin}_m \tfrac12 Q_{mm} - c_m`; a joint-bilateral-like
"nearest neighbour in data space", exact when the fine data equal one coarse pixel's; exact ties,
e.g. in flat regions, go to the neighbour nearest to :math:`i(I)`). On synthetic 198-long data
with 0.1-5 % noise, 50 iterations put the blended solution within 0.2-0.4 % (RMS, of the
parameter range) of scipy's exact NNLS, whose own error against the ground truth is about 0.8 %.
Everything is vectorised over pixels and jit-compiled once per block shape; pixels are processed
in blocks of whole coarse rows (about ``chunk`` fine pixels each, the last block padded) to bound
memory.

Compression (``n_components``). Data vectors are long (e.g. 33 complex frequencies x 3 colours =
198 reals). Before solving, :math:`Z^{lo}` and :math:`Z^{hi}` can be projected onto the leading
principal directions of the low-resolution data (uncentred, each coarse data vector normalised to
unit length so that dark regions count as much as bright ones; :func:`principal_basis`). The
projection is orthonormal, so the residual of Eq. (13) is unchanged up to the part of the data
outside the retained subspace. The default keeps 32 components (all of them when ``K <= 32``).
Measured on synthetic 512 -> 1024 data (K = 198, six materials with smooth and sharp abundance
changes, shading, 1 % noise; M = 10 parameters in [0.06, 0.96]): the upsampled parameters change
by 1.1e-4 RMS (1.0e-2 max) against the full vectors, their error against the ground truth stays
5.4e-4 RMS (5.5e-4 with full vectors; bilinear interpolation: 5.4e-3), and the cost drops to
about 60 %; 16 components changed the result by 1.2e-4 RMS. The gain is in
forming the normal equations; the ADMM solve does not depend on ``K``.
"""

from __future__ import annotations

from functools import partial

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import ArrayLike, Float

DEFAULT_SUM_WEIGHT = 1.0
"""Default weight lambda of the soft constraint sum(w) = 1 (see the module docstring)."""

DEFAULT_ITERATIONS = 50
"""Default number of ADMM iterations per pixel."""

ADMM_RHO = 0.01
"""ADMM penalty relative to the mean diagonal of the normal matrix (about ``1 + sum_weight**2``)."""

ADMM_ALPHA = 1.6
"""ADMM over-relaxation factor."""

DEFAULT_CHUNK = 8192
"""Default number of high-resolution pixels solved per batch."""

DEFAULT_COMPONENTS = 32
"""Default number of principal components kept by :func:`upsample` (``None``: no compression)."""


# --- small helpers -------------------------------------------------------------------------------


def neighbourhood_offsets(window: int = 5) -> np.ndarray:
    """Offsets ``(dy, dx)`` of the ``window x window`` neighbourhood, in the order of the weights.

    Weight ``k`` returned by :func:`upsample` (``return_weights=True``) belongs to the
    low-resolution pixel ``(y // r + dy, x // r + dx)`` (clamped to the image) of high-resolution
    pixel ``(y, x)``, where ``(dy, dx) = neighbourhood_offsets(window)[k]``: row-major,
    ``k = window**2 // 2`` is the containing pixel itself.
    """
    _check_window(window)
    h = window // 2
    dy, dx = np.meshgrid(np.arange(-h, h + 1), np.arange(-h, h + 1), indexing="ij")
    return np.stack([dy.ravel(), dx.ravel()], axis=-1)


def _check_window(window) -> None:
    if not (isinstance(window, (int, np.integer)) and window >= 1 and window % 2 == 1):
        raise ValueError(f"window must be a positive odd integer, got {window!r}")


def _vectors(Z, name: str) -> np.ndarray:
    """``(h, w, ...)`` -> ``(h, w, K)`` real float32; complex entries become ``[real, imag]``."""
    Z = np.asarray(Z)
    if Z.ndim < 2:
        raise ValueError(f"{name} must have shape (height, width, ...), got shape {Z.shape}")
    Z = Z.reshape(Z.shape[0], Z.shape[1], -1)
    if np.iscomplexobj(Z):
        Z = np.concatenate([Z.real, Z.imag], axis=-1)
    return Z.astype(np.float32, copy=False)


def _n_features(Z) -> int:
    Z = np.asarray(Z) if not hasattr(Z, "shape") else Z
    k = int(np.prod(Z.shape[2:], dtype=np.int64))
    return 2 * k if np.iscomplexobj(Z) else k


def _finite_pixels(Z, rows: int = 64) -> np.ndarray:
    """``(h, w)`` bool: all entries of the pixel's data finite (computed in blocks of rows)."""
    out = np.empty(Z.shape[:2], dtype=bool)
    for y in range(0, Z.shape[0], rows):
        blk = np.asarray(Z[y : y + rows]).reshape(min(rows, Z.shape[0] - y), Z.shape[1], -1)
        out[y : y + rows] = np.isfinite(blk).all(axis=-1)
    return out


def _require_finite(Z, valid, name: str, mask_name: str) -> None:
    bad = ~_finite_pixels(Z) & valid
    if bad.any():
        y, x = np.argwhere(bad)[0]
        raise ValueError(
            f"{name} has non-finite (NaN/inf) values at {int(bad.sum())} valid pixel(s), first at "
            f"(y={y}, x={x}); mark such pixels invalid with {mask_name}=False"
        )


def _mask(mask, shape, name: str) -> np.ndarray:
    if mask is None:
        return np.ones(shape, dtype=bool)
    mask = np.asarray(mask)
    if mask.shape != tuple(shape):
        raise ValueError(f"{name} must have shape {tuple(shape)}, got {mask.shape}")
    if mask.dtype != bool:
        raise ValueError(f"{name} must be a boolean array, got dtype {mask.dtype}")
    return mask


# --- public helpers ------------------------------------------------------------------------------


def principal_basis(
    Z: ArrayLike, n_components: int, valid: ArrayLike | None = None, max_samples: int = 65536
) -> Float[np.ndarray, "K n"]:
    r"""Orthonormal basis ``(K, n)`` of the leading principal directions of the data vectors.

    Uncentred PCA of the (valid) pixels' data vectors :math:`z`, each normalised to unit length:
    the top eigenvectors of :math:`\sum_p z_p z_p^\top / \|z_p\|^2`. Uncentred, because Eq. (13)
    compares data vectors themselves (a centred basis would drop the mean direction, which carries
    the weights' sum); normalised, because Eq. (13) is solved on per-neighbourhood normalised data,
    so dark regions matter as much as bright ones. Complex data are split into
    ``[real, imag]`` (``K = 2 x`` the number of complex entries), as in :func:`upsample`.
    At most ``max_samples`` pixels (an evenly strided subset of the valid ones) enter the
    covariance; ``n >= K`` returns the identity.
    """
    V = _vectors(Z, "Z")
    K = V.shape[-1]
    if not (isinstance(n_components, (int, np.integer)) and n_components >= 1):
        raise ValueError(f"n_components must be a positive integer, got {n_components!r}")
    if n_components >= K:
        return np.eye(K, dtype=np.float32)
    valid = _mask(valid, V.shape[:2], "valid") & np.isfinite(V).all(axis=-1)
    X = V[valid]
    X = X[:: max(1, -(-X.shape[0] // max_samples))]
    norm = np.linalg.norm(X, axis=-1)
    X = X[norm > 0] / norm[norm > 0, None]
    if X.shape[0] == 0:
        raise ValueError("Z has no valid pixel with non-zero data to compute a basis from")
    evals, evecs = np.linalg.eigh((X.T @ X).astype(np.float64))
    return np.ascontiguousarray(evecs[:, ::-1][:, :n_components]).astype(np.float32)


def project(Z: ArrayLike, basis: ArrayLike) -> Float[np.ndarray, "h w n"]:
    """Coordinates ``(h, w, n)`` of the data vectors of ``Z`` in an orthonormal ``basis (K, n)``.

    ``basis`` comes from :func:`principal_basis` (typically of the low-resolution data); complex
    data are split into ``[real, imag]`` first. Computed in blocks of rows (float32).
    """
    basis = np.asarray(basis, dtype=np.float32)
    Z = np.asarray(Z)
    if basis.ndim != 2 or basis.shape[0] != _n_features(Z):
        raise ValueError(f"basis must have shape ({_n_features(Z)}, n), got {basis.shape}")
    out = np.empty(Z.shape[:2] + (basis.shape[1],), dtype=np.float32)
    for y in range(0, Z.shape[0], 64):
        out[y : y + 64] = _vectors(Z[y : y + 64], "Z") @ basis
    return out


# --- the batched solver --------------------------------------------------------------------------


@partial(jax.jit, static_argnames=("iterations", "centre"))
def _solve_chunk(Zl, Ul, vl, idx, zh, vh, lam, basis, dist2, *, iterations: int, centre: int):
    """One batch: ``P`` coarse pixels, each with ``R = r^2`` fine pixels.

    Zl (N, K) coarse data with invalid rows zeroed, Ul (N, M) coarse solution (invalid rows zeroed),
    vl (N,) coarse validity, idx (P, n) neighbourhood indices, zh (P, R, K) fine data, vh (P, R)
    fine validity, lam the constraint weight, basis (K_full, K) or None (``zh`` is projected
    onto it), dist2 (n,) squared offsets of the neighbours. Returns U (P, R, M) and the weights
    w (P, R, n).
    """
    if basis is not None:
        zh = zh @ basis  # rows with NaN stay confined to their (invalid) pixel, replaced below
    A = Zl[idx]  # (P, n, K)
    Un = Ul[idx]  # (P, n, M)
    v = vl[idx].astype(A.dtype)  # (P, n)
    nv = jnp.sum(v, axis=1)  # (P,)
    s2 = jnp.sum(jnp.sum(A * A, axis=-1), axis=1) / jnp.maximum(nv, 1.0)
    s2 = jnp.where(s2 > 0, s2, 1.0)
    # Fine pixels without trustworthy data borrow the containing coarse pixel's data (or, where
    # that is invalid too, the mean of the valid neighbours).
    zsub = jnp.where(
        v[:, centre, None] > 0, A[:, centre], jnp.sum(A, axis=1) / jnp.maximum(nv, 1.0)[:, None]
    )
    zh = jnp.where(vh[..., None], zh, zsub[:, None, :])

    # normal equations of the normalised problem: Q w = c (Q shared by the R fine pixels)
    lam2 = lam * lam
    vv = v[:, :, None] * v[:, None, :]
    Q = jnp.einsum("pnk,pmk->pnm", A, A) / s2[:, None, None] + lam2 * vv  # (P, n, n)
    c = jnp.einsum("prk,pnk->prn", zh, A) / s2[:, None, None] + lam2 * v[:, None, :]  # (P, R, n)

    # ADMM on  min 1/2 w'Qw - c'w + indicator(z >= 0), w = z, with over-relaxation ALPHA.
    # (Q + rho I)^-1 is factorised once per coarse pixel; invalid neighbours are decoupled
    # (identity rows, zero right-hand side) and projected to 0.
    n = Q.shape[-1]
    eye = jnp.eye(n, dtype=Q.dtype)
    diag = jnp.diagonal(Q, axis1=1, axis2=2)
    mdiag = jnp.sum(diag, axis=1) / jnp.maximum(nv, 1.0)  # (P,)
    rho = ADMM_RHO * mdiag
    Qm = Q * vv + eye * (1.0 - v)[:, :, None]
    Minv = jnp.linalg.inv(Qm + rho[:, None, None] * eye)
    Minv = 0.5 * (Minv + jnp.swapaxes(Minv, 1, 2))  # symmetric, as (Q + rho I)^-1 is
    rho = rho[:, None, None]
    mask = v[:, None, :]

    def body(_, state):
        z, u = state
        # batched 25x25 mat-vec written as multiply-and-reduce over the matrix's rows (Minv is
        # symmetric): XLA:CPU fuses it into one loop with the weights contiguous, about 3 times
        # as fast as the batched dot_general (einsum) and 1.8 times the reduction along the columns
        x = jnp.sum(Minv[:, None, :, :] * (c + rho * (z - u))[:, :, :, None], axis=-2)
        xr = ADMM_ALPHA * x + (1.0 - ADMM_ALPHA) * z
        z_new = jnp.maximum(xr + u, 0.0) * mask
        return z_new, u + xr - z_new

    # start from the best single neighbour: the vertex e_m of lowest objective 1/2 Q_mm - c_m;
    # a tiny distance penalty sends exact ties (flat data) to the neighbour nearest the centre
    f1 = 0.5 * diag[:, None, :] - c + jnp.where(mask > 0, 0.0, jnp.inf)  # (P, R, n)
    # (1e-5 of the mean diagonal per unit squared offset: above float32 rounding of f1 ~ diag/2,
    # below the fit differences that 1 % data noise makes)
    f1 = f1 + (1e-5 * mdiag[:, None, None]) * dist2
    z0 = jax.nn.one_hot(jnp.argmin(f1, axis=-1), n, dtype=Q.dtype) * mask
    w, _ = jax.lax.fori_loop(0, iterations, body, (z0, jnp.zeros_like(z0)))
    U = jnp.einsum("prn,pnm->prm", w, Un)
    U = jnp.where((nv > 0)[:, None, None], U, jnp.nan)
    return U, w


def upsample(
    Z_lo: ArrayLike,
    U_lo: ArrayLike,
    Z_hi: ArrayLike,
    window: int = 5,
    sum_weight: float = DEFAULT_SUM_WEIGHT,
    iterations: int = DEFAULT_ITERATIONS,
    chunk: int = DEFAULT_CHUNK,
    n_components: int | None = DEFAULT_COMPONENTS,
    valid_lo: ArrayLike | None = None,
    valid_hi: ArrayLike | None = None,
    return_weights: bool = False,
):
    r"""Upsample a low-resolution solution guided by high-resolution data (Sec. 7.2, Eq. 13).

    For every high-resolution pixel :math:`I` find non-negative weights over the ``window x window``
    low-resolution neighbourhood :math:`q` of the pixel containing it (clamped at the border),

    .. math:: w = \operatorname*{argmin}_{w\ge0}
              \|(Z^{hi}_I - \textstyle\sum_{m\in q} w_m Z^{lo}_m)/s\|^2
              + \lambda^2 (\textstyle\sum_m w_m - 1)^2, \qquad
              U^{hi}_I = \textstyle\sum_{m\in q} w_m U^{lo}_m,

    :math:`s` the RMS norm of the neighbourhood's data vectors and :math:`\lambda` = ``sum_weight``
    (see the module docstring for why the data are normalised and what :math:`\lambda` trades off).

    Parameters
    ----------
    Z_lo : (h, w, ...) low-resolution data vectors (real or complex; trailing axes are flattened
        into :math:`K`, complex entries count twice, as real and imaginary part).
    U_lo : (h, w, ...) or (h, w) real low-resolution solution (any per-pixel parameters).
    Z_hi : (H, W, ...) high-resolution data, ``H = r h``, ``W = r w`` for one integer ``r >= 1``;
        same trailing shape and kind as ``Z_lo``.
    window : odd neighbourhood size (the paper uses 5).
    sum_weight : :math:`\lambda`, weight of the soft constraint :math:`\sum w = 1` (default 1).
    iterations : number of ADMM iterations (fixed, default 50).
    chunk : high-resolution pixels per batch (bounds memory; rounded to whole coarse rows).
    n_components : project ``Z_lo`` and ``Z_hi`` onto this many principal directions of ``Z_lo``
        (:func:`principal_basis`) before solving; ``None`` or ``>= K`` solves with the full
        vectors. Default 32.
    valid_lo : optional (h, w) bool, low-resolution pixels that may be used (``False``: weight 0;
        their values, NaN included, are ignored).
    valid_hi : optional (H, W) bool, high-resolution pixels whose data can be trusted. Elsewhere
        (NaN allowed) the containing low-resolution pixel's data stand in (the mean of the valid
        neighbours if that is invalid too), so the result there is a data-guided nearest-neighbour
        value. A pixel whose window holds no valid low-resolution pixel gets NaN.
    return_weights : also return the weights, shape (H, W, window**2), ordered as
        :func:`neighbourhood_offsets`.

    Returns
    -------
    U_hi : float32, shape ``(H, W) + U_lo.shape[2:]``; with ``return_weights`` the pair
    ``(U_hi, weights)``.

    Raises
    ------
    ValueError for inconsistent shapes, non-integer ratios, complex ``U_lo``, bad parameters, and
    non-finite values at pixels marked valid (the message names the array and the first pixel).
    """
    _check_window(window)
    if not (isinstance(iterations, (int, np.integer)) and iterations >= 1):
        raise ValueError(f"iterations must be a positive integer, got {iterations!r}")
    if not (isinstance(chunk, (int, np.integer)) and chunk >= 1):
        raise ValueError(f"chunk must be a positive integer, got {chunk!r}")
    if not (np.isfinite(sum_weight) and sum_weight >= 0):
        raise ValueError(f"sum_weight must be a finite non-negative number, got {sum_weight!r}")

    Z_hi = np.asarray(Z_hi)
    U_lo_arr = np.asarray(U_lo)
    Zl = _vectors(Z_lo, "Z_lo")
    if U_lo_arr.ndim < 2:
        raise ValueError(f"U_lo must have shape (height, width, ...), got shape {U_lo_arr.shape}")
    if np.iscomplexobj(U_lo_arr):
        raise ValueError("U_lo must be real (split complex parameters into real channels)")
    if Z_hi.ndim < 2:
        raise ValueError(f"Z_hi must have shape (height, width, ...), got shape {Z_hi.shape}")
    h, w = Zl.shape[:2]
    H, W = Z_hi.shape[:2]
    if U_lo_arr.shape[:2] != (h, w):
        raise ValueError(f"U_lo spatial shape {U_lo_arr.shape[:2]} differs from Z_lo's {(h, w)}")
    Z_lo_arr = np.asarray(Z_lo)
    if Z_lo_arr.shape[2:] != Z_hi.shape[2:] or np.iscomplexobj(Z_lo_arr) != np.iscomplexobj(Z_hi):
        raise ValueError(
            f"Z_hi data vectors {Z_hi.shape[2:]} ({Z_hi.dtype}) do not match Z_lo's "
            f"{Z_lo_arr.shape[2:]} ({Z_lo_arr.dtype})"
        )
    if h == 0 or w == 0 or H % h or W % w or H // h != W // w:
        raise ValueError(
            f"Z_hi size {H}x{W} must be the same integer multiple r >= 1 of Z_lo size {h}x{w} "
            f"in both directions"
        )
    r = H // h
    if r < 1:
        raise ValueError(f"Z_hi size {H}x{W} is smaller than Z_lo size {h}x{w}")
    vlo = _mask(valid_lo, (h, w), "valid_lo")
    vhi = _mask(valid_hi, (H, W), "valid_hi")
    _require_finite(Zl, vlo, "Z_lo", "valid_lo")
    _require_finite(U_lo_arr, vlo, "U_lo", "valid_lo")
    _require_finite(Z_hi, vhi, "Z_hi", "valid_hi")

    extra = U_lo_arr.shape[2:]
    Ul = U_lo_arr.reshape(h, w, -1).astype(np.float32)
    M = Ul.shape[-1]
    K = Zl.shape[-1]
    if not vlo.all():  # invalid coarse pixels: zero data and solution (NaNs allowed there)
        Zl = np.where(vlo[..., None], Zl, 0.0).astype(np.float32)
        Ul = np.where(vlo[..., None], Ul, 0.0).astype(np.float32)

    basis = None
    if n_components is not None and n_components < K:
        basis = jnp.asarray(principal_basis(Zl, n_components, valid=vlo))
    # neighbourhood indices of every coarse pixel, clamped at the border
    off = neighbourhood_offsets(window)
    n = off.shape[0]
    yy, xx = np.meshgrid(np.arange(h), np.arange(w), indexing="ij")
    ny = np.clip(yy[..., None] + off[:, 0], 0, h - 1)
    nx = np.clip(xx[..., None] + off[:, 1], 0, w - 1)
    nbr = (ny * w + nx).reshape(h * w, n).astype(np.int32)

    R = r * r
    rows = int(min(h, max(1, chunk // (w * R))))
    Zl_d = jnp.asarray(Zl.reshape(h * w, -1), dtype=jnp.float32)
    if basis is not None:
        Zl_d = Zl_d @ basis
    Ul_d = jnp.asarray(Ul.reshape(h * w, M), dtype=jnp.float32)
    vl_d = jnp.asarray(vlo.reshape(h * w))
    lam = jnp.asarray(sum_weight, dtype=jnp.float32)
    dist2 = jnp.asarray(np.sum(off**2, axis=-1), dtype=jnp.float32)

    U_hi = np.empty((H, W, M), dtype=np.float32)
    weights = np.empty((H, W, n), dtype=np.float32) if return_weights else None

    def store(y0, nr, U, wts):
        P = nr * w
        U = np.asarray(U)[:P].reshape(nr, w, r, r, M).transpose(0, 2, 1, 3, 4)
        U_hi[y0 * r : (y0 + nr) * r] = U.reshape(nr * r, W, M)
        if return_weights:
            wts = np.asarray(wts)[:P].reshape(nr, w, r, r, n).transpose(0, 2, 1, 3, 4)
            weights[y0 * r : (y0 + nr) * r] = wts.reshape(nr * r, W, n)

    pending = None  # results of the previous block, fetched after the next one is dispatched
    for y0 in range(0, h, rows):
        nr = min(rows, h - y0)
        idx = nbr[y0 * w : (y0 + nr) * w]
        zh = _vectors(Z_hi[y0 * r : (y0 + nr) * r], "Z_hi")
        vh = vhi[y0 * r : (y0 + nr) * r]
        # (nr r, w r, k) -> (nr w, r r, k): the fine pixels of each coarse pixel together
        zh = zh.reshape(nr, r, w, r, -1).transpose(0, 2, 1, 3, 4).reshape(nr * w, R, -1)
        vh = vh.reshape(nr, r, w, r).transpose(0, 2, 1, 3).reshape(nr * w, R)
        if nr < rows:  # pad the last block so that every block has the same (compiled) shape
            pad = (rows - nr) * w
            idx = np.concatenate([idx, np.repeat(idx[-1:], pad, axis=0)])
            zh = np.concatenate([zh, np.zeros((pad,) + zh.shape[1:], zh.dtype)])
            vh = np.concatenate([vh, np.ones((pad, R), bool)])
        U, wts = _solve_chunk(
            Zl_d, Ul_d, vl_d, jnp.asarray(idx), jnp.asarray(zh, dtype=jnp.float32), jnp.asarray(vh),
            lam, basis, dist2, iterations=int(iterations), centre=n // 2,
        )
        if pending is not None:
            store(*pending)
        pending = (y0, nr, U, wts if return_weights else None)
    store(*pending)

    U_hi = U_hi.reshape((H, W) + extra)
    return (U_hi, weights) if return_weights else U_hi
