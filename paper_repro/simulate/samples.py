r"""Procedural material samples with ground truth: stand-ins for the paper's datasets (Sec. 8, Fig. 6,
7, 8, 11) and the white paper of the monitor calibration (App. A).

Each generator returns a :class:`Sample` of maps on the ``size x size`` pixel grid of a 1.2-unit
(about 10 cm) square: diffuse albedo ``a_d``, specular albedo ``a_s`` (at normal incidence, see
:mod:`.brdf`), glossiness ``sigma``, kurtosis ``gamma``, a height field (normals follow from it),
anisotropy ``aniso`` and its direction ``phi``, and whether screen light is self-shadowed.
Everything is drawn from ``numpy.random.default_rng(seed)``: the same seed gives the same sample.

Each sample also names its reflectance family, a :class:`.brdf.Material` (``material``), and its
screen's angular emission (``emission``: ``"lcd"`` or ``"flat"``, :mod:`.display`). The paper's
datasets and the failure cases use the default family (Beckmann lobes, Schlick with
:math:`F_0 = 0.06`, equal mixture weights: the analytic model's own assumptions up to the lobe
shape). The material samples depart from it (:data:`MATERIALS`), to judge the fit on
reflectance it does not model. What their truth maps mean, in every case in the sense of
:mod:`.brdf` (:math:`f_r = a_d/\pi + a_s\,\frac{F}{F(1)}\,\frac{DG}{4\cos\theta_i\cos\theta_o}`):

* ``a_d``: the Lambertian albedo (0 for ``copper``);
* ``a_s``: the lobes' total albedo at normal incidence. Schlick: as the store's convention has it
  (the fit divides its observed albedo by Schlick's factor with :math:`F_0 = 0.06`). Exact
  dielectric (``plastic``, ``layered``): a single interface of index 1.5 reflects
  :math:`F(1) = 0.04` at normal incidence, so a lobe of that interface alone has ``a_s`` = 0.04
  (``layered`` adds a wider lobe of its own albedo). Conductor (``copper``): ``a_s`` is the
  normal-incidence reflectance per channel, :math:`F(1)` of copper's complex index
  (:data:`.brdf.COPPER`, about (0.95, 0.62, 0.51)), times a tarnish factor in [0.8, 1];
* ``sigma``, ``gamma``: the lobes' widths :math:`\sigma_{1,2} = c\sigma/\gamma,\ c\sigma\gamma`
  as in App. C. For GGX lobes ``sigma`` is Beckmann-equivalent: each lobe's GGX roughness is
  :math:`\alpha_l = \sqrt2\,\sigma_l` (the common matching :math:`\alpha_{GGX} = m_{Beckmann}`,
  which gives the two distributions the same peak; :mod:`.brdf`), so the GGX roughness "alpha"
  quoted below is :math:`\sqrt2\,\sigma`. ``satin``, ``plastic`` and ``copper`` have
  :math:`\gamma` = 1.1-1.15: their two lobes' alphas lie within 15 % of :math:`\sqrt2\,\sigma`, one
  GGX-like lobe (:math:`\gamma` stays above 1, which the store's :math:`\log(\gamma - 1)` needs);
* with unequal ``material.lobe_weights`` :math:`(w_1, w_2)` (``layered``), the narrow lobe
  carries :math:`w_1 a_s` and the wide one :math:`w_2 a_s`: the truth still gives the total
  albedo and the two widths, and the weights are in the capture's ``material`` attribute (the
  model, whose two lobes weigh 1/2 each, cannot take them).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from . import brdf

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
    material: brdf.Material = brdf.DEFAULT
    emission: str = "lcd"  # the screen's angular emission profile (display.PROFILES)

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


# --- materials outside the model's family ----------------------------------------------------

SQRT2 = float(np.sqrt(2.0))


def _sigma_of_alpha(alpha):
    r"""Beckmann-equivalent glossiness of a GGX roughness: :math:`\sigma = \alpha/\sqrt2` (:mod:`.brdf`)."""
    return np.asarray(alpha, float) / SQRT2


def _mixture_of(sigma_narrow, sigma_wide):
    r"""(sigma, gamma) of App. C's mixture whose lobes have widths ``sigma_narrow`` and
    ``sigma_wide``: :math:`\gamma = \sqrt{\sigma_2/\sigma_1}`, :math:`\sigma = \sigma_1\gamma/c`."""
    gamma = np.sqrt(np.asarray(sigma_wide, float) / np.asarray(sigma_narrow, float))
    c = np.sqrt(2.0 / (gamma**-2 + gamma**2))
    return sigma_narrow * gamma / c, gamma


def satin(n, seed=0):
    """Satin-finish paint or fabric: a weak, wide GGX lobe (a_s 0.03-0.08, GGX alpha 0.25-0.45,
    Schlick Fresnel) over a coloured diffuse base, woven in two colours, with a soft weave relief."""
    rng = np.random.default_rng(seed)
    X, Y = _grid(n)
    maps = _base(n, [0.55, 0.22, 0.28], 0.05, 0.25, 1.15)
    weave = 0.5 + 0.5 * np.sin(2 * np.pi * 5 * (X + 0.15 * _noise(rng, n, 0.2)))
    band = ndimage.gaussian_filter(((Y > -0.25) & (Y < 0.3)).astype(float), 1.0)
    _paint(maps, band, a_d=[0.2, 0.3, 0.55])
    sheen = np.clip(0.5 + 0.5 * _noise(rng, n, 0.15, 2), 0, 1)
    maps["a_s"] = np.repeat((0.03 + 0.05 * sheen * (0.6 + 0.4 * weave))[..., None], 3, -1)
    maps["sigma"] = _sigma_of_alpha(0.45 - 0.2 * sheen)
    maps["height"] = 0.0015 * weave + 0.001 * _noise(rng, n, 0.1)
    return Sample("satin", **maps, material=brdf.Material("ggx"),
                  description="satin: weak wide GGX lobe (Schlick) over a two-coloured woven diffuse base")


def plastic(n, seed=0):
    """Moulded plastic: exact dielectric Fresnel of index 1.5 (a_s = F(1) = 0.04), GGX alpha
    0.05 (polished) to 0.15 (textured), coloured diffuse parts, a raised rim and small sink marks."""
    rng = np.random.default_rng(seed)
    X, Y = _grid(n)
    maps = _base(n, [0.65, 0.08, 0.06], 0.04, _sigma_of_alpha(0.05), 1.1)  # red, polished
    blue = (X > 0.1) & (Y < 0.2)
    _paint(maps, ndimage.gaussian_filter(blue.astype(float), 0.7), a_d=[0.05, 0.15, 0.5])
    yellow = (X - 0.45) ** 2 + (Y - 0.55) ** 2 < 0.09
    _paint(maps, ndimage.gaussian_filter(yellow.astype(float), 0.7), a_d=[0.7, 0.55, 0.05])
    textured = ndimage.gaussian_filter((Y < -0.1).astype(float), 1.0)  # a textured band, alpha 0.11-0.15
    maps["sigma"] = _sigma_of_alpha(0.05 + textured * (0.08 + 0.02 * _noise(rng, n, 0.1)))
    rim = np.clip(1 - np.abs(np.hypot(X + 0.4, Y - 0.35) - 0.35) / 0.05, 0, 1)
    sinks = np.zeros((n, n))
    for c in rng.uniform(-0.8, 0.8, (4, 2)):
        sinks = np.maximum(sinks, np.clip(1 - np.hypot(X - c[0], Y - c[1]) / 0.1, 0, 1) ** 2)
    maps["height"] = 0.004 * rim - 0.0015 * sinks + 0.0003 * _noise(rng, n, 0.05)
    return Sample("plastic", **maps, material=brdf.Material("ggx", brdf.Fresnel.dielectric(1.5)),
                  description="plastic: exact dielectric Fresnel (IOR 1.5), GGX alpha 0.05-0.15, coloured diffuse")


def copper(n, seed=0):
    """Polished and hammered copper: conductor Fresnel of copper's complex index per RGB channel
    (:data:`.brdf.COPPER`), GGX alpha 0.02 (polished) to 0.06 (worn), no diffuse at all; a_s is
    the normal-incidence reflectance F(1) per channel times a tarnish factor in [0.8, 1]."""
    rng = np.random.default_rng(seed)
    X, Y = _grid(n)
    fresnel = brdf.Fresnel.conductor(*brdf.COPPER)
    maps = _base(n, 0.0, fresnel.normal_incidence(), _sigma_of_alpha(0.02), 1.1)
    worn = np.clip(0.5 + _noise(rng, n, 0.2, 2), 0, 1)
    maps["sigma"] = _sigma_of_alpha(0.02 + 0.04 * worn)
    tarnish = np.clip(0.5 + 0.5 * _noise(rng, n, 0.12), 0, 1)
    maps["a_s"] = maps["a_s"] * (1.0 - 0.2 * tarnish)[..., None]
    dents = np.zeros((n, n))
    for c in rng.uniform(-0.9, 0.9, (14, 2)):
        dents = np.maximum(dents, np.clip(1 - np.hypot(X - c[0], Y - c[1]) / 0.12, 0, 1) ** 2)
    maps["height"] = -0.002 * dents * (X < 0.2) + 0.0002 * _noise(rng, n, 0.05)  # hammered left, polished right
    return Sample("copper", **maps, material=brdf.Material("ggx", fresnel),
                  description="copper: conductor Fresnel (complex IOR per RGB), GGX alpha 0.02-0.06, no diffuse")


def layered(n, seed=0):
    """Lacquered wood: a narrow GGX lobe (the lacquer, alpha 0.03-0.05) and a wide one (the wood
    below, alpha 0.25-0.35), weights 0.3 and 0.7 of a_s (0.1-0.18), dielectric Fresnel of index
    1.5, over a diffuse wood grain."""
    rng = np.random.default_rng(seed)
    X, Y = _grid(n)
    maps = _base(n, [0.45, 0.27, 0.13], 0.14, 0.1, 2.0)
    grain = 0.5 + 0.5 * np.sin(2 * np.pi * (6 * Y + 1.5 * _noise(rng, n, 0.3, 2)))
    maps["a_d"] = maps["a_d"] * (0.7 + 0.3 * grain)[..., None]
    worn = np.clip(0.5 + _noise(rng, n, 0.15), 0, 1)
    maps["a_s"][:] = (0.18 - 0.08 * worn)[..., None]
    sig, gam = _mixture_of(_sigma_of_alpha(0.03 + 0.02 * worn), _sigma_of_alpha(0.25 + 0.1 * grain))
    maps["sigma"], maps["gamma"] = sig, gam
    maps["height"] = 0.0008 * grain + 0.0004 * _noise(rng, n, 0.08)
    return Sample("layered", **maps, material=brdf.Material("ggx", brdf.Fresnel.dielectric(1.5), (0.3, 0.7)),
                  description="layered: lacquer (narrow GGX) over wood (wide GGX), lobe weights 0.3/0.7, dielectric Fresnel")


MATERIALS = ("satin", "plastic", "copper", "layered")
"""The samples outside the analytic model's family (GGX lobes, exact Fresnel, unequal lobes)."""


GENERATORS = {f.__name__: f for f in (paper, paper_laptop, mix, pynchon, eco, crumpled, tile, bluebook, brushed, towel,
                                      satin, plastic, copper, layered)}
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
