"""Image utilities for renderings (paper Sec. 8): sRGB display encoding, PSNR and EXR output."""

from __future__ import annotations

import math

import numpy as np

from ..capture.photo_io import write_exr as _write


def to_srgb(linear, exposure: float = 1.0) -> np.ndarray:
    """Display encoding: ``linear * exposure`` clipped to [0, 1] and sRGB-encoded (IEC 61966-2-1,
    ``colour.cctf_encoding``), float in [0, 1]."""
    import colour  # lazy: colour-science takes seconds to import

    x = np.clip(np.asarray(linear, dtype=np.float64) * float(exposure), 0.0, 1.0)
    return np.asarray(colour.cctf_encoding(x, function="sRGB"))


def write_exr(path, image) -> None:
    """Write a linear rendering (H, W, 3) or (H, W) as a float32 EXR (:func:`paper_repro.capture.photo_io.write_exr`)."""

    a = np.asarray(image)
    if a.ndim not in (2, 3) or (a.ndim == 3 and a.shape[-1] != 3):
        raise ValueError(f"an EXR image must be (H, W) or (H, W, 3), got {a.shape}")
    _write(path, a)


def psnr(rendered, reference, peak=None, mask=None) -> float:
    r"""Peak signal-to-noise ratio :math:`10\log_{10}(\text{peak}^2/\text{MSE})` in dB over all
    values (pixels and channels; ``mask`` selects pixels). ``peak`` defaults to the reference's
    maximum (its brightest highlight), the usual convention for linear HDR-ish images."""
    r, g = np.asarray(rendered, dtype=np.float64), np.asarray(reference, dtype=np.float64)
    if r.shape != g.shape:
        raise ValueError(f"rendered {r.shape} and reference {g.shape} must have the same shape")
    if mask is not None:
        mk = np.broadcast_to(np.asarray(mask, bool), r.shape[: np.ndim(mask)])
        r, g = r[mk], g[mk]
    peak = float(np.max(g)) if peak is None else float(peak)
    if not peak > 0:
        raise ValueError(f"peak must be positive, got {peak}")
    mse = float(np.mean((r - g) ** 2))
    return math.inf if mse == 0 else 10.0 * math.log10(peak**2 / mse)
