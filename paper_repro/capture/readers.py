"""A capture store as the fit reads it (paper Sec. 4.3, 7.1): the four-phase spectra at the
fitted frequencies, the validity mask of the saturated measurements, the sample points and the
geometry, and the block means of Sec. 7.1's lower-resolution stages."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import xarray as xr

from ..capture.setup import SampleGrid, Setup
from . import store


class Measurements(NamedTuple):
    """A capture prepared for fitting: spectra ``Z`` (N, N, F, 3) complex at ``frequencies``
    (F, 2, the capture set without the held-out ones), validity ``mask`` (N, N, F, 3),
    sample points (N, N, 3) and the geometry."""

    Z: np.ndarray
    mask: np.ndarray
    points: np.ndarray
    frequencies: np.ndarray
    setup: Setup


def setup_of(ds: xr.Dataset) -> Setup:
    """The capture geometry of a store."""
    return Setup.from_dict(ds.attrs["setup"])


def sample_points(ds: xr.Dataset) -> np.ndarray:
    """World positions (N, N, 3) of a store's pixel centres on the sample plane."""

    N = ds.sizes["y"]
    size = float(ds.attrs.get("sample_size_units", abs(float(ds.x[-1] - ds.x[0])) * N / max(N - 1, 1)))
    return SampleGrid(size, N).points()


def saturation_mask(ds: xr.Dataset, freq_index, threshold: float | None, band: int = 64) -> np.ndarray:
    """Validity (N, N, F, 3) of the measurements at the frequencies ``freq_index``: False where
    any photo combined into it (four phases; window and black for the DC) is clipped. Read from
    the store's ``clipped`` where it was made at this ``threshold`` (any, for None: the clip
    level of the photos' data type, chosen at import), else from the photos (at
    :data:`paper_repro.capture.store.CLIP_LEVEL` for None)."""
    if "clipped" in ds and (threshold is None or ds.clipped.attrs.get("threshold") == threshold):
        return ~np.ascontiguousarray(ds.clipped.isel(frequency=list(freq_index)).values.transpose(1, 2, 0, 3))
    threshold = store.CLIP_LEVEL if threshold is None else threshold
    groups = store.photo_groups(ds, freq_index)
    N = ds.sizes["y"]
    mask = np.empty((N, N, len(freq_index), 3), bool)
    for y0 in range(0, N, band):
        mask[y0 : y0 + band] = ~store.clipped_measurements(ds.photos[:, y0 : y0 + band].values, groups, threshold).transpose(1, 2, 0, 3)
    return mask


def measurements(ds: xr.Dataset, saturation: float | None = None) -> Measurements:
    """Spectra, saturation mask and geometry of a capture store (held-out frequencies left out);
    ``saturation``: as :func:`saturation_mask`'s ``threshold``."""
    use = np.flatnonzero(ds.held_out.values == 0)
    freqs = np.stack([ds.freq_x.values[use], ds.freq_y.values[use]], -1)
    sp = np.ascontiguousarray(ds.spectrum.isel(frequency=use).values, dtype=np.float32)  # (F, N, N, 3, 2)
    Z = np.ascontiguousarray(sp.view(np.complex64)[..., 0].transpose(1, 2, 0, 3))  # (real, imag) pairs read as complex
    return Measurements(Z, saturation_mask(ds, use, saturation), sample_points(ds), freqs, setup_of(ds))


def box_mean(Z, factor: int) -> np.ndarray:
    r"""Box-average ``(h*f, w*f, ...)`` -> ``(h, w, ...)``: the mean of each ``f x f`` block.

    The measurements are linear in the incident light, so the block mean of a high-resolution
    measurement image is what a camera with ``f``-times larger pixels would have recorded; the
    low-resolution data :math:`Z^{lo}` of each multi-resolution stage (Sec. 7) are obtained this
    way.
    Trailing axes (frequencies, colours, ...) are kept; complex data stay complex. Accumulates in
    float64 (complex128) and returns the input's precision (float32 for integer input).
    """
    Z = np.asarray(Z)
    if not (isinstance(factor, (int, np.integer)) and factor >= 1):
        raise ValueError(f"factor must be a positive integer, got {factor!r}")
    if Z.ndim < 2:
        raise ValueError(f"Z must have shape (height, width, ...), got shape {Z.shape}")
    H, W = Z.shape[:2]
    if H % factor or W % factor:
        raise ValueError(f"image size {H}x{W} is not divisible by the factor {factor}")
    out_dtype = Z.dtype if np.issubdtype(Z.dtype, np.inexact) else np.float32
    acc = np.complex128 if np.iscomplexobj(Z) else np.float64
    blocks = Z.reshape(H // factor, factor, W // factor, factor, *Z.shape[2:])
    return blocks.mean(axis=(1, 3), dtype=acc).astype(out_dtype)


def downsample(m: Measurements, width: int) -> Measurements:
    """Block means over valid measurements (a block's value is invalid if under half of it is valid)."""
    N = m.Z.shape[0]
    if width == N:
        return m
    if N % width:
        raise ValueError(f"the data resolution {N} is not a multiple of the stage width {width}")
    f = N // width
    tiles = lambda a: a.reshape(width, f, width, f, *a.shape[2:])
    w = tiles(m.mask.astype(np.float32))
    n = w.sum((1, 3))
    Z = (tiles(m.Z) * w).sum((1, 3)) / np.maximum(n, 1)
    return Measurements(Z.astype(np.complex64), n >= 0.5 * f * f, box_mean(m.points, f), m.frequencies, m.setup)
