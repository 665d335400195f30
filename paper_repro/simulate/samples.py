"""Procedural material samples with ground truth: stand-ins for the paper's datasets (Sec. 8, Fig. 6,
7, 8, 11) and the white paper of the monitor calibration (App. A).

Each generator returns a :class:`Sample` of maps on the ``size x size`` pixel grid of a 1.2-unit
(about 10 cm) square: diffuse albedo ``a_d``, specular albedo ``a_s`` (at normal incidence, see
:mod:`.brdf`), glossiness ``sigma``, kurtosis ``gamma``, a height field (normals follow from it),
anisotropy ``aniso`` and its direction ``phi``, and whether screen light is self-shadowed.
Everything is drawn from ``numpy.random.default_rng(seed)``: the same seed gives the same sample.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

SAMPLE_SIZE = 1.2
"""Side of the sample square in world units (screen half-width = pi)."""


@dataclass(frozen=True, eq=False)
class Sample:
    name: str
    a_d: np.ndarray  # (N, N, 3)
    a_s: np.ndarray  # (N, N, 3)
    sigma: np.ndarray  # (N, N)
    gamma: np.ndarray  # (N, N)
    height: np.ndarray  # (N, N), world units
    aniso: np.ndarray  # (N, N)
    phi: np.ndarray  # (N, N)
    shadowed: bool = False
    setup: str = "desktop"
    description: str = ""

    @property
    def size(self) -> int:
        return self.a_d.shape[0]


# --- procedural helpers ------------------------------------------------------------------


def _grid(n):
    u = (np.arange(n) + 0.5) / n * 2 - 1  # [-1, 1] across the sample
    X, Y = np.meshgrid(u, -u)
    return X, Y


def _noise(rng, n, scale_px, octaves=1):
    """Smooth noise in about [-1, 1] with feature size ``scale_px`` (as a fraction of n if < 1)."""
    out = np.zeros((n, n))
    s = scale_px * n if scale_px < 1 else scale_px
    for o in range(octaves):
        f = ndimage.gaussian_filter(rng.normal(size=(n, n)), max(s / 2**o, 0.5), mode="wrap")
        out += f / (np.abs(f).max() + 1e-12) / 2**o
    return out / np.abs(out).max()


def _lines(rng, n, count, width_px, length=0.6):
    """A mask of ``count`` random straight strokes (scratches, pencil, grooves)."""
    m = np.zeros((n, n))
    X, Y = _grid(n)
    for _ in range(count):
        c = rng.uniform(-0.9, 0.9, 2)
        a = rng.uniform(0, np.pi)
        d = np.array([np.cos(a), np.sin(a)])
        t = (X - c[0]) * d[0] + (Y - c[1]) * d[1]
        dist = np.abs(-(X - c[0]) * d[1] + (Y - c[1]) * d[0])
        m = np.maximum(m, (np.abs(t) < length * rng.uniform(0.3, 1) / 2) * np.exp(-0.5 * (dist * n / 2 / max(width_px, 0.5)) ** 2))
    return m


def _letters(n, text_rows=2):
    """Blocky 'debossed letters': a mask of bars arranged like text."""
    X, Y = _grid(n)
    m = np.zeros((n, n))
    for r in range(text_rows):
        y0 = 0.35 - 0.45 * r
        for k in range(5):
            x0 = -0.7 + 0.32 * k
            m = np.maximum(m, ((np.abs(X - x0) < 0.02) & (np.abs(Y - y0) < 0.12)) * 1.0)
            m = np.maximum(m, ((np.abs(Y - y0 - 0.1 * ((k % 3) - 1)) < 0.02) & (np.abs(X - x0 - 0.06) < 0.08)) * 1.0)
    return ndimage.gaussian_filter(m, 0.6)


def _base(n, a_d, a_s, sigma, gamma):
    return dict(
        a_d=np.broadcast_to(np.asarray(a_d, float), (n, n, 3)).copy(),
        a_s=np.broadcast_to(np.asarray(a_s, float), (n, n, 3)).copy(),
        sigma=np.full((n, n), float(sigma)),
        gamma=np.full((n, n), float(gamma)),
        height=np.zeros((n, n)),
        aniso=np.ones((n, n)),
        phi=np.zeros((n, n)),
    )


def _paint(maps, mask, **values):
    """Blend each map named in ``values`` towards its value where ``mask`` (0..1) is on."""
    m = np.clip(mask, 0, 1)
    for key, value in values.items():
        w = m[..., None] if maps[key].ndim == 3 else m
        maps[key] = w * np.asarray(value, float) + (1 - w) * maps[key]


# --- the samples ----------------------------------------------------------------------------


def paper(n, seed=0):
    """Plain white paper, roughly Lambertian: the monitor calibration target (App. A)."""
    rng = np.random.default_rng(seed)
    maps = _base(n, 0.8, 0.0, 0.3, 1.5)
    maps["a_d"] *= 1 + 0.01 * _noise(rng, n, 0.02)[..., None]
    return Sample("paper", **maps, description="white paper for monitor calibration (App. A)")


def paper_laptop(n, seed=0):
    """The same white paper in front of the laptop screen: BLUEBOOK's monitor calibration (App. A, Fig. 8)."""
    s = paper(n, seed)
    return dataclasses.replace(s, name="paper_laptop", setup="laptop", description="white paper for the laptop screen's calibration (App. A, Fig. 8)")


def mix(n, seed=0):
    """MIX: layers of paper, cardboard and tape, pencil marks, steep slopes (Sec. 8)."""
    rng = np.random.default_rng(seed)
    X, Y = _grid(n)
    maps = _base(n, [0.78, 0.77, 0.74], 0.03, 0.25, 1.3)  # paper
    card = (X < -0.1) & (Y > -0.6)
    _paint(maps, card, a_d=[0.46, 0.33, 0.2], a_s=0.05, sigma=0.15)
    tape = (np.abs(Y - 0.15 - 0.2 * X) < 0.14) & (X > -0.8)
    _paint(maps, tape, a_s=0.9, sigma=0.006, gamma=1.2)
    pencil = _lines(rng, n, 7, 1.5 * n / 256, 0.5) * (~tape)
    _paint(maps, pencil, a_d=[0.25, 0.25, 0.27], a_s=0.35, sigma=0.07)
    marker = ((X - 0.55) ** 2 + (Y + 0.5) ** 2 < 0.03)
    _paint(maps, marker, a_d=[0.05, 0.25, 0.1], a_s=[0.2, 0.6, 0.3], sigma=0.04)  # coloured specular of ink
    h = 0.012 * ndimage.gaussian_filter(card.astype(float), 1.0) + 0.004 * ndimage.gaussian_filter(tape.astype(float), 1.0)
    h += 0.03 * np.clip((X - 0.35) / 0.15, 0, 1) * (Y < -0.2)  # a steep fold
    h += 0.002 * _noise(rng, n, 0.03)
    maps["height"] = h - 0.02 * pencil * 0.1
    return Sample("mix", **maps, description="MIX: paper, cardboard, tape, pencil and marker, steep slopes")


def pynchon(n, seed=0):
    """PYNCHON: worn glossy plastic book cover: scratches in normals, scuffs in glossiness, heavy tails."""
    rng = np.random.default_rng(seed)
    X, Y = _grid(n)
    print_ = (_noise(rng, n, 0.15) > 0.1).astype(float)
    maps = _base(n, [0.7, 0.6, 0.45], 0.8, 0.02, 2.5)
    _paint(maps, ndimage.gaussian_filter(print_, 1.0), a_d=[0.6, 0.12, 0.1])
    scuff = np.clip(_noise(rng, n, 0.08, 2) * 1.5, 0, 1)
    maps["sigma"] = 0.015 + 0.05 * scuff
    scratches = _lines(rng, n, 40, 0.8 * n / 256, 0.8)
    maps["height"] = -0.0015 * scratches + 0.0005 * _noise(rng, n, 0.2)
    return Sample("pynchon", **maps, description="PYNCHON: worn glossy plastic with scratches and scuffs")


def eco(n, seed=0):
    """ECO: heavy paper jacket, debossed letters and a shiny swirl, very wide specular."""
    rng = np.random.default_rng(seed)
    X, Y = _grid(n)
    maps = _base(n, [0.55, 0.62, 0.45], 0.3, 0.28, 1.5)
    r, th = np.hypot(X + 0.2, Y + 0.3), np.arctan2(Y + 0.3, X + 0.2)
    swirl = np.exp(-0.5 * ((r - 0.08 * (th + np.pi) - 0.1) / 0.03) ** 2) * (r < 0.7)
    _paint(maps, swirl, a_s=0.8, sigma=0.03, a_d=[0.7, 0.6, 0.2])
    letters = _letters(n)
    maps["height"] = -0.004 * letters + 0.0008 * _noise(rng, n, 0.05)
    _paint(maps, letters, a_d=[0.35, 0.42, 0.3])
    return Sample("eco", **maps, description="ECO: debossed letters, shiny swirl, very wide specular")


def crumpled(n, seed=0):
    """CRUMPLED: crumpled paper with pieces of near-mirror tape (sigma near 0.004)."""
    rng = np.random.default_rng(seed)
    X, Y = _grid(n)
    maps = _base(n, [0.75, 0.74, 0.72], 0.05, 0.2, 1.4)
    ridges = np.abs(_noise(rng, n, 0.12, 3))
    maps["height"] = 0.03 * _noise(rng, n, 0.2, 2) - 0.012 * ridges
    tape = ((np.abs(X - 0.3) < 0.25) & (np.abs(Y - 0.35) < 0.12)) | ((np.abs(X + 0.4) < 0.15) & (np.abs(Y + 0.3) < 0.3))
    _paint(maps, tape, a_s=1.0, sigma=0.004, gamma=1.1, a_d=[0.7, 0.7, 0.66])
    return Sample("crumpled", **maps, description="CRUMPLED: crumpled paper and near-mirror tape")


def tile(n, seed=0):
    """TILE: moderately specular tile with a repeating texture and steep holes."""
    rng = np.random.default_rng(seed)
    X, Y = _grid(n)
    maps = _base(n, [0.7, 0.68, 0.6], 0.5, 0.05, 1.6)
    motif = (np.sin(6 * np.pi * X) * np.sin(6 * np.pi * Y) > 0.3).astype(float)
    _paint(maps, ndimage.gaussian_filter(motif, 0.8), a_d=[0.15, 0.3, 0.55])
    grout = (np.abs(((X + 1) * 2) % 1 - 0.5) > 0.47) | (np.abs(((Y + 1) * 2) % 1 - 0.5) > 0.47)
    _paint(maps, grout, a_s=0.05, sigma=0.25)
    holes = np.zeros((n, n))
    for c in rng.uniform(-0.8, 0.8, (6, 2)):
        holes = np.maximum(holes, np.clip(1 - np.hypot(X - c[0], Y - c[1]) / 0.06, 0, 1))
    maps["height"] = -0.015 * holes**0.5 - 0.002 * grout
    return Sample("tile", **maps, description="TILE: repeating texture, grout, steep holes")


def bluebook(n, seed=0):
    """BLUEBOOK: worn laminated book cover with writing grooves, captured with the laptop screen."""
    rng = np.random.default_rng(seed)
    maps = _base(n, [0.08, 0.16, 0.45], 0.9, 0.008, 1.8)
    wear = np.clip(_noise(rng, n, 0.1, 2), 0, 1)
    _paint(maps, wear, a_d=[0.3, 0.35, 0.5])
    maps["sigma"] = 0.008 + 0.04 * wear
    grooves = _lines(rng, n, 25, 1.0 * n / 256, 0.5)
    maps["height"] = -0.002 * grooves + 0.0004 * _noise(rng, n, 0.1)
    return Sample("bluebook", **maps, setup="laptop", description="BLUEBOOK: laminated cover with grooves (laptop screen)")


def brushed(n, seed=0):
    """Failure case of Fig. 11: anisotropic brushed metal (narrow horizontally, wide vertically)."""
    rng = np.random.default_rng(seed)
    maps = _base(n, 0.02, [0.9, 0.85, 0.8], 0.03, 1.2)
    maps["aniso"][:] = 4.0
    stripes = ndimage.gaussian_filter1d(rng.normal(size=(n, n)), 0.3 * n, axis=1, mode="wrap")
    maps["height"] = 0.0002 * stripes / np.abs(stripes).max()
    return Sample("brushed", **maps, description="failure case: anisotropic brushed metal (Fig. 11)")


def towel(n, seed=0):
    """Failure case of Fig. 11: a towel: fibrous bumps with self-shadowing of the screen light.

    No specular lobe. The pile is 0.02 units (about 1.7 mm) deep on bumps about two pixels wide
    at 128 (0.015 of the sample): steep enough that the screen light is shadowed and the fit
    mistakes it for specularity as Fig. 11's did (at 128: 3.5 % of the pixels get a_s > 0.05,
    35.6 dB at the capture view, 24.1 at 90 degrees; a pile of 0.012 gave 0.2 %, 41.1 and 30.2
    dB, no failure)."""
    rng = np.random.default_rng(seed)
    maps = _base(n, [0.7, 0.55, 0.5], 0.0, 0.3, 1.5)
    bumps = _noise(rng, n, 0.015, 2)
    maps["height"] = 0.02 * bumps
    maps["a_d"] *= (0.85 + 0.15 * bumps)[..., None]
    return Sample("towel", **maps, shadowed=True, description="failure case: towel with self-shadowing (Fig. 11)")


GENERATORS = {f.__name__: f for f in (paper, paper_laptop, mix, pynchon, eco, crumpled, tile, bluebook, brushed, towel)}
"""Every sample by name."""


def make(name: str, size: int, seed: int = 0) -> Sample:
    """Generate sample ``name`` at ``size`` x ``size`` pixels."""
    if name not in GENERATORS:
        raise ValueError(f"unknown sample {name!r}; choose one of {sorted(GENERATORS)}")
    if int(size) != size or size < 8:
        raise ValueError(f"size must be an integer >= 8, got {size}")
    return GENERATORS[name](int(size), seed)


def horizon_map(height, pitch, n_azimuth=8, max_px=None):
    """Horizon elevation (N, N, n_azimuth) of a height field: for each pixel and azimuth, the
    largest elevation angle under which the surface itself is seen (self-shadowing, Fig. 11)."""
    h = np.asarray(height, float)
    n = h.shape[0]
    max_px = max_px or max(4, n // 8)
    out = np.full(h.shape + (n_azimuth,), -np.pi / 2)
    for a in range(n_azimuth):
        ang = 2 * np.pi * a / n_azimuth
        dx, dy = np.cos(ang), np.sin(ang)  # world x right, world y up = image rows up
        for r in range(1, max_px + 1):
            shifted = ndimage.shift(h, (dy * r, -dx * r), order=1, mode="nearest")
            out[..., a] = np.maximum(out[..., a], np.arctan2(shifted - h, r * pitch))
    return out
