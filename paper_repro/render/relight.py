r"""Rendering recovered SVBRDF maps under new screen lights and views (paper Sec. 5.3, 8, Figs. 9, 10).

The fit's maps (diffuse albedo :math:`a_d`, specular albedo :math:`a_s` at normal incidence,
glossiness :math:`\sigma`, kurtosis :math:`\gamma`, unit normal :math:`n`) are rendered "as a sum
of two Fresnel-modulated Blinn lobes plus Lambert" (Sec. 5.3), lit by an image on the capture
screen (Sec. 8: white disks on black, Fig. 9) and seen from the capture camera or a new one
(Fig. 10). A pixel at :math:`p` sends towards the camera (Eq. 1)

.. math::  L(p \to E) = \int_{\text{screen}} f_r(\omega_i(x), \omega_o)\,(n^\top\omega_i)^+\,
           \tilde N_E\big(\tfrac{x - x_0}{d}\big)\,S(x)\,\frac{d}{D(x)^3}\,dx ,

:math:`d/D^3` turning screen area into solid angle, :math:`\tilde N_E` the monitor's angular
emission (:class:`paper_repro.model.emission.MonitorEmission`, the model's Gaussian, Sec. 4.2) and
:math:`S(x)` the image's linear radiance relative to full white.

**The BRDF.** Lambert :math:`a_d/\pi` plus the kurtosis mixture of App. C: in the half-vector
plane :math:`\Pi_{p,n}` (coordinates :math:`y = B^\top h/(n^\top h)`, :math:`|y| = \tan\theta_h`)
the lobe is :math:`\tfrac12[g_{\sigma_1}(y) + g_{\sigma_2}(y)]`,
:math:`\sigma_{1,2} = c\sigma/\gamma,\ c\sigma\gamma`, :math:`c = \sqrt{2/(\gamma^{-2}+\gamma^2)}`,
each :math:`g` a *normalised* density over :math:`\Pi_{p,n}`, so that, exactly as in the model
(:func:`paper_repro.model.specular.screen_lobes`), the reflected radiance is

.. math::  L_s = a_s \sum_l \tfrac12 \int g_{\sigma_l}(y)\,\frac{F(\omega_i^\top h)}{F_0}\,L_i(\omega_i(y))\,dy,
           \qquad f_s\,(n^\top\omega_i) = a_s \frac{F}{F_0}\,\frac{\tfrac12\sum_l g_{\sigma_l}(y)}{4\,(\omega_i^\top h)\,(n^\top h)^3}

(:math:`d\omega_h/d\omega_i = 1/(4\,\omega_i^\top h)`, :math:`dy/d\omega_h = 1/\cos^3\theta_h`).
``lobe="microfacet"`` (the default, this project's): the Beckmann microfacet lobe, :math:`g_\sigma =
\mathcal N(y; 0, \sigma^2 I)` times Smith's shadowing and the half-vector factor of
:func:`paper_repro.model.microfacet.factor`, i.e. :math:`f_s = a_s \frac{F}{F_0}\frac{D G}{4 (n^\top\omega_i)
(n^\top\omega_o)}` with :math:`D` Beckmann of roughness :math:`\sqrt2\sigma_l` per lobe: the lobe
the fit's default model approximates (:data:`paper_repro.model.SPECULAR_LOBES`) and the one
renderers draw from the exported maps (:mod:`paper_repro.export`).
``lobe="ggx"`` (this project's): each of the two lobes a GGX lobe of roughness
:math:`\alpha_l = \sqrt2\sigma_l`, drawn as the model draws it (:data:`paper_repro.model.specular.GGX`:
four Gaussians per lobe, each with GGX's Smith shadowing at :math:`\alpha_l` and the half-vector
factor), the lobe of the ``"ggx"`` fit and of the exported scenes' ``ggx`` distribution.
``lobe="blinn"`` (the paper's renderings, Sec. 5.2-5.3): the Blinn lobe
:math:`g_\sigma(y) = \frac{\alpha - 2}{2\pi}(n^\top h)^\alpha`, :math:`\alpha = \sigma^{-2}`
(:func:`paper_repro.model.specular.blinn_exponent`), normalised over the plane; :math:`(n^\top h)^\alpha
\approx e^{-|y|^2/2\sigma^2}` for small :math:`\sigma`, with a little heavier tails.
Lobes wider than :math:`\sigma_l = 0.5` (:math:`\alpha < 4`) are clamped to :math:`\alpha = 4`.
``lobe="gaussian"``: :math:`g_\sigma = \mathcal N(y; 0, \sigma^2 I)`, the model's own half-vector
lobe before its linearisation onto the screen (App. C; what the ``"app_c"`` model fits).
:math:`F/F_0` is the Fresnel factor put back on the lobe at each light direction, by one of the
modes of :mod:`paper_repro.render.fresnel` (``fresnel``): Schlick's restored (Sec. 5.3), frozen at
the capture's (Fig. 10, "without Fresnel"), none, a metal's (``"conductor"``) or a dielectric's of
a given index (:class:`~paper_repro.render.fresnel.Dielectric`).

**Units.** The output is radiance in the units of the screen's full-white radiance at the
emission peak (:math:`c_E`, 1 by default): the same scale as the model's predictions
(:func:`paper_repro.model.primal`, the DC measurement of :func:`paper_repro.model.spectrum`), and
linear in the albedos. So maps fitted to spectra in camera units render in those camera units;
ground-truth (physical) albedos render as radiance relative to white, which a simulated camera
records as radiance / ``Camera.full_scale`` (:mod:`paper_repro.simulate.camera`).

**Quadrature** (:class:`Quadrature`). The smooth part (Lambert, and lobes wider than
``switch`` times the light's feature size on the screen) is integrated over the light's support:
a polar Gauss-Legendre grid over a disk (spectrally accurate, the integrand being smooth inside and
the rim exact), or the cells of a grid over the whole screen for images (exact cell averages of the
piecewise-constant image) and callables (cell centres); unlit nodes are dropped. Each narrower lobe
(largest screen std ``w`` through App. C's linearised map at the mirror point) gets its own nodes:

* lobes whose footprint (``lobe_radius + 1`` stds) misses the light are skipped;
* over a constant part of the light (inside a disk, a flat patch of an image): a uniform grid in
  the half-vector plane, :math:`y = \sigma_l u`, :math:`u \in [-R, R]^2` (``smooth_nodes`` per
  axis), mapped exactly onto the screen (:math:`h \to \omega_i \to x`); the lobe is a fixed bell
  there and the trapezoid rule is spectrally accurate;
* across a disk's rim: Gauss-Legendre nodes over the annular sector of the disk that holds the
  footprint (``rim_nodes`` per axis), the rim being the sector's edge (exact quadrature of the lobe
  against the disk: Fig. 9's sharp highlights at :math:`\sigma = 0.004`); footprints over the disk's
  centre belong to lobes wider than r/11, which the disk's own nodes resolve;
* across an image's edges: the uniform half-vector grid with ``lobe_nodes`` per axis, the image
  looked up through a trilinear mip-map at about one node footprint (no staircase from sampling
  LCD pixels; edges blurred over a node); for callables the same grid, sampled as is.

Accuracy (``tests/render/test_relight.py``, float32): Lambert and lobes of sigma = 0.004-0.1 on a
disk (inside, on and across the rim) against brute-force integration, a rasterised disk
(:class:`ScreenImage`) against the disk. Lobes are sorted into (pixel, lobe) tasks of these kinds,
each kind one compiled shape (speed: ``make bench``).

Not modelled: the screen's black level and room light (add them by linearity: render a white
:class:`ScreenImage` and scale it), parallax and self-shadowing (the maps carry no geometry).
"""

from __future__ import annotations

import dataclasses
import math
from functools import partial
from typing import Mapping

import jax
import jax.numpy as jnp
import numpy as np

from ..model import microfacet, specular
from . import fresnel as fresnel_mod
from ..model.emission import MonitorEmission, radiance
from ..capture.setup import Setup, check_points
from .lights import Disk, Quadrature, ScreenImage, as_light, footprint_stats, light_parts, lobe_light

MAP_NAMES = ("a_d", "a_s", "sigma", "gamma", "normal")
"""Keys of the maps :func:`render_maps` takes (also the order of a 5-tuple, :func:`paper_repro.model.unpack`'s)."""

LOBES = ("microfacet", "ggx", "blinn", "gaussian")
"""The specular lobes :func:`render_maps` draws (module doc)."""

BLINN_MAX_SIGMA = 0.5
"""Blinn lobes are normalised by (alpha - 2)/(2 pi): widths above this (alpha < 4) are clamped."""


# --- per-pixel integrand ---------------------------------------------------------------------------


def _density(t2, s, lobe: str):
    """Half-vector-plane density g_s(y) (per unit y-area) at |y|^2 = ``t2`` (see module doc)."""
    if lobe in ("gaussian", "microfacet", "ggx"):
        return jnp.exp(-0.5 * t2 / s**2) / (2 * jnp.pi * s**2)
    s = jnp.minimum(s, BLINN_MAX_SIGMA)
    alpha = s**-2.0
    return (alpha - 2.0) / (2 * jnp.pi) * jnp.exp(-0.5 * alpha * jnp.log1p(t2))


def _x_of_y(y, p, n, B, wo, T, t, ns, d):
    """Exact map from half-vector-plane coordinates y (..., 2) to screen points (..., 2), with the
    incident directions (..., 3), cos(w_i, h) and whether the ray reaches the screen's front.
    Written per component, so that XLA fuses it into one loop over the nodes."""
    y0, y1 = y[..., 0], y[..., 1]
    hv = [n[c] + B[c, 0] * y0 + B[c, 1] * y1 for c in range(3)]
    inv = jax.lax.rsqrt(hv[0] ** 2 + hv[1] ** 2 + hv[2] ** 2)
    h = [v * inv for v in hv]
    cos_d = h[0] * wo[0] + h[1] * wo[1] + h[2] * wo[2]
    wi = [2 * cos_d * h[c] - wo[c] for c in range(3)]
    approach = -(wi[0] * ns[0] + wi[1] * ns[1] + wi[2] * ns[2])
    ok = approach > 1e-6
    s = d / jnp.where(ok, approach, 1.0)
    r = [p[c] + s * wi[c] - t[c] for c in range(3)]
    x = jnp.stack([r[0] * T[0, 0] + r[1] * T[1, 0] + r[2] * T[2, 0], r[0] * T[0, 1] + r[1] * T[1, 1] + r[2] * T[2, 1]], -1)
    return x, jnp.stack(wi, -1), cos_d, ok


def _geometry(p, n, frame):
    T, t, ns, E = frame
    wo = E - p
    wo = wo / jnp.linalg.norm(wo)
    d = jnp.dot(p - t, ns)
    x0 = (p - t) @ T
    B = specular.tangent_basis(n)
    return T, t, ns, wo, d, x0, B


def _mirror_jacobian(p, n, frame):
    """Mirror point x* (2,), dx/dy at y = 0 (2, 2) and whether the mirror ray hits the screen."""
    T, t, ns, wo, d, x0, B = _geometry(p, n, frame)
    f = lambda y: _x_of_y(y, p, n, B, wo, T, t, ns, d)[0]
    y0 = jnp.zeros(2, p.dtype)
    xs, jac = f(y0), jax.jacfwd(f)(y0)
    ok = _x_of_y(y0, p, n, B, wo, T, t, ns, d)[3]
    return xs, jac, ok & (jnp.dot(n, wo) > 0)


def _mixture(lobe: str) -> specular.LobeMixture:
    """The lobe's Gaussians: the GGX pair's eight for ``"ggx"``, App. C's pair for the others."""
    return specular.GGX if lobe == "ggx" else specular.BECKMANN


def _lobe_screen_std(p, n, sigma, gamma, frame, lobe):
    """(x*, largest screen std of each lobe (K,), hits) through the linearised map (App. C)."""
    xs, J, ok = _mirror_jacobian(p, n, frame)
    M = J @ J.T
    tr, det = M[0, 0] + M[1, 1], M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]
    lam = tr / 2 + jnp.sqrt(jnp.maximum(tr**2 / 4 - det, 0.0))
    return xs, specular.component_widths(sigma, gamma, _mixture(lobe)) * jnp.sqrt(lam), ok


def _screen_terms(nodes, w, p, n, frame, em):
    """Per screen node (M,): emitted radiance x solid angle (Eq. 1's d/D^3, quadrature weight ``w``
    included), incident directions (3 x (M,)), their cosine with ``n``, and the view direction."""
    T, t, ns, wo, d, x0, B = _geometry(p, n, frame)
    v = [nodes[:, 0] * T[c, 0] + nodes[:, 1] * T[c, 1] + t[c] - p[c] for c in range(3)]
    inv_D = jax.lax.rsqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2)
    wi = [vc * inv_D for vc in v]
    geom = radiance(em, nodes, x0, d) * d * inv_D**3 * w
    cos_i = wi[0] * n[0] + wi[1] * n[1] + wi[2] * n[2]
    return geom, wi, cos_i, wo


def _lobes_on_screen(wi, cos_i, wo, n, sigmas, weights, roughness, fcap, lobe, fresnel):
    """The mixture lobe's f_s cos(theta_i) at screen nodes (per unit solid angle, unit albedo):
    sum_l weights[l] g_l(y) F/F0 / (4 (w_i.h) (n.h)^3) (module doc), zero below the horizon."""
    H = [wi[c] + wo[c] for c in range(3)]
    Hn = H[0] * n[0] + H[1] * n[1] + H[2] * n[2]
    Hlen = jnp.sqrt(H[0] ** 2 + H[1] ** 2 + H[2] ** 2)
    Hn_c = jnp.maximum(Hn, 1e-12)
    t2 = sum((H[c] - Hn * n[c]) ** 2 for c in range(3)) / Hn_c**2  # tan^2 of the half angle, no cancellation
    cos_d = 0.5 * Hlen  # wi.h = (1 + wi.wo)/|H| = |H|/2
    jac = Hlen**2 / (2.0 * Hn_c**3)  # dy/dw_i = 1/(4 (wi.h) (n.h)^3)
    cos_o = jnp.dot(n, wo)
    ok = (cos_i > 0) & (Hn > 0) & (cos_o > 0)
    cos_h = Hn_c / Hlen
    g = sum(weights[l] * _density(t2, sigmas[l], lobe) * _microfacet_factor(lobe, cos_i, cos_o, cos_d, cos_h, roughness[l])
            for l in range(len(sigmas)))
    return jnp.where(ok[..., None], (g * jac)[..., None] * fresnel_mod.factor(cos_d, fcap, fresnel), 0.0)  # (M, J)


def _microfacet_factor(lobe: str, cos_i, cos_o, cos_d, cos_h, roughness):
    """For ``lobe="microfacet"`` and ``"ggx"``, :func:`paper_repro.model.microfacet.factor` at the
    Gaussian's Smith ``roughness`` (the shadowing and the half-vector terms that make the Gaussian
    density a microfacet lobe: Beckmann's, or GGX's for ``"ggx"``); else 1."""
    if lobe not in ("microfacet", "ggx"):
        return 1.0
    clip = lambda c: jnp.maximum(c, 1e-6)
    return microfacet.factor(clip(cos_i), clip(cos_o), clip(cos_d), clip(cos_h), roughness, lobe == "ggx")


def _pixel(a_d, coef, sigma, gamma, n, fcap, area, p, frame, em, nodes, w, rgb, *, lobe, fresnel, do_area_spec):
    """Smooth part of one pixel over the light's nodes, Eq. (1) in screen area: Lambert (3,) and
    the lobes flagged in ``area`` (K,) (the mixture's weights, times the Fresnel terms'
    coefficients ``coef`` (J, 3), :func:`paper_repro.render.fresnel.coefficients`) (3,)."""
    geom, wi, cos_i, wo = _screen_terms(nodes, w, p, n, frame, em)
    lit = geom[:, None] * rgb  # (M, 3)
    dif = jnp.sum(jnp.maximum(cos_i, 0.0)[:, None] * lit, 0) / jnp.pi * a_d
    if not do_area_spec:
        return dif, jnp.zeros(3, p.dtype)
    mix = _mixture(lobe)
    sig_l = specular.component_widths(sigma, gamma, mix)
    K = len(mix.weight)
    val = _lobes_on_screen(wi, cos_i, wo, n, [sig_l[k] for k in range(K)], [mix.weight[k] * area[k] for k in range(K)],
                           [mix.shadow[k] * sig_l[k] for k in range(K)], fcap, lobe, fresnel)
    return dif, jnp.sum(jnp.einsum("mj,mc->jc", val, lit) * coef, 0)


def _rim_task(s_l, r_l, window, n, fcap, p, frame, em, data, gl, *, aspect, lobe, fresnel):
    """One lobe (unit albedo, full weight) straddling a disk's rim, integrated in the disk's polar
    coordinates over the annular sector ``window`` = (rho_lo, rho_hi, phi_c, half_angle) that holds
    the lobe's screen footprint: Gauss-Legendre nodes ``gl`` = (u, w) on [-1, 1] along both, the rim
    being the sector's edge rho = r (exact quadrature of the lobe against the disk)."""
    (cx, cy, r), color = data
    u, wu = gl
    rho = window[0] + (window[1] - window[0]) * (u + 1) / 2
    phi = window[2] + window[3] * u
    R, PHI = jnp.meshgrid(rho, phi, indexing="ij")
    W = (wu[:, None] * wu[None, :]) * ((window[1] - window[0]) / 2) * window[3] * R
    nodes = jnp.stack([cx + R * jnp.cos(PHI), cy + R * jnp.sin(PHI)], -1).reshape(-1, 2)
    inside = (jnp.abs(nodes[:, 0]) <= math.pi) & (jnp.abs(nodes[:, 1]) <= math.pi / aspect)
    geom, wi, cos_i, wo = _screen_terms(nodes, W.reshape(-1) * inside, p, n, frame, em)
    val = _lobes_on_screen(wi, cos_i, wo, n, (s_l,), (1.0,), (r_l,), fcap, lobe, fresnel)
    return jnp.sum(val * geom[:, None], 0)[:, None] * color  # (J, 3)


def _lobe_task(s_l, r_l, n, fcap, p, frame, em, data, u, *, kind, aspect, lobe, fresnel, h_u):
    """One lobe of one pixel (unit albedo, full weight, Smith roughness ``r_l``) on its own
    half-vector grid y = s_l u (spacing ``h_u`` in u), mapped exactly onto the screen: (3,) (module doc)."""
    T, t, ns, wo, d, x0, B = _geometry(p, n, frame)
    _, jxy, _ = _mirror_jacobian(p, n, frame)
    y = s_l * u  # (N^2, 2)
    x, wi, cos_d, ok = _x_of_y(y, p, n, B, wo, T, t, ns, d)
    ok = ok & (wi[:, 0] * n[0] + wi[:, 1] * n[1] + wi[:, 2] * n[2] > 0) & (cos_d > 0) & (jnp.dot(n, wo) > 0)
    t2 = jnp.sum(y**2, -1)
    cos_i = wi[:, 0] * n[0] + wi[:, 1] * n[1] + wi[:, 2] * n[2]
    shadow = _microfacet_factor(lobe, cos_i, jnp.dot(n, wo), cos_d, jax.lax.rsqrt(1.0 + t2), r_l)
    weight = _density(t2, s_l, lobe) * shadow * (s_l * h_u) ** 2
    L = radiance(em, x, x0, d)[:, None] * lobe_light(kind, data, x, jxy, s_l * h_u, aspect)
    val = jnp.where(ok[:, None], weight[:, None] * fresnel_mod.factor(cos_d, fcap, fresnel), 0.0)  # (N^2, J)
    return jnp.einsum("nj,nc->jc", val, L)


@partial(jax.jit, static_argnames=("lobe",))
def _classify(p, n, sigma, gamma, frame, lobe):
    return jax.vmap(_lobe_screen_std, in_axes=(0, 0, 0, 0, None, None))(p, n, sigma, gamma, frame, lobe)


_CACHE: dict = {}


def _compiled(which: str, **static):
    """jit(vmap) of :func:`_pixel` or :func:`_lobe_task` over a chunk, one per static variant."""
    key = (which,) + tuple(sorted(static.items(), key=lambda kv: kv[0]))
    if key not in _CACHE:
        if which == "pixel":
            f = jax.vmap(lambda *a: _pixel(*a, **static), in_axes=(0,) * 8 + (None,) * 5)
        elif which == "rim":
            f = jax.vmap(lambda *a: _rim_task(*a, **static), in_axes=(0,) * 6 + (None,) * 4)
        else:
            f = jax.vmap(lambda *a: _lobe_task(*a, **static), in_axes=(0,) * 5 + (None,) * 4)
        _CACHE[key] = jax.jit(f)
    return _CACHE[key]


def _grid_u(radius: float, nodes: int):
    u1 = np.linspace(-radius, radius, nodes)
    return np.stack(np.meshgrid(u1, u1), -1).reshape(-1, 2), float(u1[1] - u1[0])


def _run_chunks(f, per_item, consts, n_items, chunk, dt):
    """Apply ``f`` to ``per_item`` arrays (leading axis ``n_items``) in padded chunks; numpy outputs."""
    outs = None
    for i in range(0, n_items, chunk):
        j = min(i + chunk, n_items)
        idx = np.pad(np.arange(i, j), (0, chunk - (j - i)), mode="edge")  # one compiled shape
        res = f(*[jnp.asarray(a[idx], dt) for a in per_item], *consts)
        res = [np.asarray(r, np.float64)[: j - i] for r in (res if isinstance(res, tuple) else (res,))]
        outs = [np.empty((n_items,) + r.shape[1:]) for r in res] if outs is None else outs
        for o, r in zip(outs, res):
            o[i:j] = r
    return outs if outs is not None else []


# --- public API ------------------------------------------------------------------------------------


def _maps_arrays(maps, P: int):
    if isinstance(maps, Mapping) or hasattr(maps, "data_vars"):
        missing = [k for k in MAP_NAMES if k not in maps]
        if missing:
            raise ValueError(f"maps lack {missing}; need {MAP_NAMES}")
        vals = [np.asarray(maps[k]) for k in MAP_NAMES]
    elif isinstance(maps, (tuple, list)) and len(maps) == 5:
        vals = [np.asarray(v) for v in maps]
    else:
        raise ValueError(f"maps must be a mapping with keys {MAP_NAMES} or a 5-tuple in that order")
    shapes = {"a_d": (P, 3), "a_s": (P, 3), "sigma": (P,), "gamma": (P,), "normal": (P, 3)}
    out = {}
    for k, v in zip(MAP_NAMES, vals):
        v = np.asarray(v, dtype=np.float64)
        if v.size != int(np.prod(shapes[k])):
            raise ValueError(f"map {k!r} has shape {v.shape}; expected {P} pixels ({shapes[k]} after flattening)")
        v = v.reshape(shapes[k])
        if not np.all(np.isfinite(v)):
            raise ValueError(f"map {k!r} contains NaN or infinite values")
        out[k] = v
    if np.any(out["sigma"] <= 0):
        raise ValueError("glossiness sigma must be > 0")
    if np.any(out["gamma"] < 1):
        raise ValueError("kurtosis gamma must be >= 1 (App. C)")
    norm = np.linalg.norm(out["normal"], axis=-1)
    if np.any(norm < 1e-6):
        raise ValueError("normals must be non-zero")
    out["normal"] = out["normal"] / norm[:, None]
    if np.any(out["normal"][:, 2] <= 0):
        raise ValueError("normals must point up (n_z > 0), the sample plane's front")
    return out


def _view_setup(setup: Setup, view) -> Setup:
    """``view`` None: the capture setup; a Setup: it replaces screen and camera (the sample turned,
    :func:`paper_repro.simulate.capture.rotated`); a position (3,): a new camera, same screen."""
    if view is None:
        return setup
    if isinstance(view, Setup):
        return view
    E = np.asarray(view, dtype=np.float64)
    if E.shape != (3,):
        raise ValueError(f"view must be a Setup or a camera position (3,), got shape {E.shape}")

    return dataclasses.replace(setup, E=E, name=f"{setup.name}+camera")


def render_maps(maps, points, setup: Setup, light, emission: MonitorEmission | None = None, view=None,
                fresnel=True, chunk: int = 512, lobe: str = "microfacet", quad: Quadrature = Quadrature(),
                components: bool = False, dtype=jnp.float32):
    r"""Radiance (..., 3) towards the camera of sample points ``points`` (..., 3) with SVBRDF ``maps``,
    lit by ``light`` on the screen of ``setup`` (Eq. 1, Sec. 5.3; see the module doc).

    ``maps``: mapping (dict, xarray Dataset) or 5-tuple ``(a_d, a_s, sigma, gamma, normal)``, each with
    the points' pixel count: ``a_d``, ``a_s`` (..., 3) (``a_s`` at normal incidence), ``sigma`` and
    ``gamma`` >= 1 (...), ``normal`` (..., 3) (normalised here, n_z > 0).
    ``light``: :class:`Disk` or ``(cx, cy, r)`` (white disk, screen units), :class:`ScreenImage` or an
    array (H, W[, 3]), :class:`ScreenFunction` or a callable ``f(x) -> radiance``; linear radiance
    relative to full white. ``emission``: the monitor's profile (default :class:`MonitorEmission`).
    ``view``: None (capture camera ``setup.E``), a :class:`Setup` (new screen and camera, e.g. the
    sample turned), or a camera position (3,). ``fresnel``: True (Schlick restored at the new
    geometry), ``"capture"`` (frozen at the capture geometry ``setup.E``, Fig. 10 "without Fresnel"),
    False (no Fresnel factor), ``"conductor"`` (a metal's: Schlick's curve with the pixel's own
    :math:`F_0`) or :class:`~paper_repro.render.fresnel.Dielectric` ``(ior)`` (the exact dielectric's
    change from the capture's strength; :mod:`paper_repro.render.fresnel`). ``lobe``: one of :data:`LOBES` (module doc). ``components``: return
    ``{"diffuse", "specular"}`` instead of their sum. Units: radiance relative to the screen's white
    at the emission peak, the model's scale (module doc).
    """
    fmode = fresnel_mod.mode(fresnel)
    if lobe not in LOBES:
        raise ValueError(f"lobe must be one of {LOBES}, got {lobe!r}")
    if int(chunk) != chunk or chunk < 1:
        raise ValueError(f"chunk must be a positive integer, got {chunk}")
    emission = MonitorEmission() if emission is None else emission
    pts = check_points(points)
    lead = pts.shape[:-1]
    pts = pts.reshape(-1, 3)
    P = len(pts)
    m = _maps_arrays(maps, P)
    geo = _view_setup(setup, view)
    geo.foot(pts)  # validates: points in front of the (new) screen
    lt = as_light(light)
    kind, data, nodes, w, rgb, feature = light_parts(lt, geo.aspect, quad)
    cos_cap = np.sum(setup.view_direction(pts) * m["normal"], -1)  # n . w_o towards the capture camera
    fcap = fresnel_mod.capture_factor(cos_cap, fmode)
    dt = jnp.dtype(dtype)
    frame = tuple(jnp.asarray(v, dt) for v in (geo.T, geo.t, geo.screen_normal, geo.E))
    em = jnp.asarray(emission.as_array(), dt)

    # which lobes get their own grid (narrow, reaching the light) and which the light's nodes
    xs, widths, hits = (np.asarray(v) for v in _classify(jnp.asarray(pts, dt), jnp.asarray(m["normal"], dt),
                                                           jnp.asarray(m["sigma"], dt), jnp.asarray(m["gamma"], dt), frame, lobe))
    has_lobe = np.max(m["a_s"], -1) > 0
    own = hits[:, None] & (widths < quad.switch * feature) & has_lobe[:, None]
    area = has_lobe[:, None] & ~own
    fine = own.copy()
    coarse = np.zeros_like(own)
    rim = np.zeros_like(own)
    if isinstance(lt, Disk):  # lobe grids that miss the disk are skipped; those inside it are smooth
        reach = (quad.lobe_radius + 1.0) * widths
        rho = np.hypot(xs[:, 0] - lt.cx, xs[:, 1] - lt.cy)[:, None]
        gap = rho - lt.r
        border = np.minimum(math.pi - np.abs(xs[:, 0]), math.pi / geo.aspect - np.abs(xs[:, 1]))[:, None]
        inside = (-gap > reach) & (border > reach)
        straddle = own & (gap < reach) & ~inside
        rim = straddle & (rho > reach)  # the footprint lies in an annular sector away from the centre
        area |= straddle & ~rim  # lobes over the disk's centre and rim: wider than r / 11, the disk's nodes resolve them
        fine = np.zeros_like(own)
        coarse = own & inside
    elif isinstance(lt, ScreenImage):  # skip black footprints; constant ones are smooth
        reach = (quad.lobe_radius + 1.0) * widths
        border = np.minimum(math.pi - np.abs(xs[:, 0]), math.pi / geo.aspect - np.abs(xs[:, 1]))[:, None]
        black, flat = footprint_stats(lt.image, xs, reach, geo.aspect)
        fine = own & ~black & ~(flat & (border > reach))
        coarse = own & ~black & flat & (border > reach)
    # the smooth part needs only the lit nodes (padded to a multiple of 128: few compiled shapes)
    lit_nodes = np.flatnonzero(np.max(rgb, -1) > 0)
    pad = (-len(lit_nodes)) % 128 if len(lit_nodes) else 128
    keep = np.concatenate([lit_nodes, np.full(pad, lit_nodes[0] if len(lit_nodes) else 0)])
    nodes, rgb = nodes[keep], rgb[keep]
    w = np.concatenate([w[lit_nodes], np.zeros(pad)])

    dif_out = np.zeros((P, 3))
    spec_out = np.zeros((P, 3))
    light_consts = (jnp.asarray(nodes, dt), jnp.asarray(w, dt), jnp.asarray(rgb, dt))
    coef = fresnel_mod.coefficients(m["a_s"], cos_cap, fmode)  # (P, J, 3)
    cols = [m["a_d"], coef, m["sigma"], m["gamma"], m["normal"], fcap, area.astype(np.float64), pts]
    for flag in (False, True):  # pixels with and without wide lobes, each its own compiled variant
        sel = np.flatnonzero(area.any(1) == flag)
        if len(sel) == 0:
            continue
        f = _compiled("pixel", lobe=lobe, fresnel=fmode, do_area_spec=flag)
        dif, spec = _run_chunks(f, [c[sel] for c in cols], (frame, em) + light_consts, len(sel), chunk, dt)
        dif_out[sel] += dif
        spec_out[sel] += spec
    mix = _mixture(lobe)
    sig_l = specular.component_widths(m["sigma"], m["gamma"], mix)  # (P, K)
    rough_l = mix.shadow * sig_l
    data_j = jax.tree.map(lambda v: jnp.asarray(v, jnp.int32 if v.dtype.kind == "i" else dt), data)
    for mask, nodes_u in ((fine, quad.lobe_nodes), (coarse, quad.smooth_nodes)):
        pix, lob = np.nonzero(mask)
        if len(pix) == 0:
            continue
        U, h_u = _grid_u(quad.lobe_radius, nodes_u)
        f = _compiled("lobe", kind=kind, aspect=float(geo.aspect), lobe=lobe, fresnel=fmode, h_u=h_u)
        (res,) = _run_chunks(f, [sig_l[pix, lob], rough_l[pix, lob], m["normal"][pix], fcap[pix], pts[pix]],
                             (frame, em, data_j, jnp.asarray(U, dt)), len(pix), chunk, dt)
        np.add.at(spec_out, pix, mix.weight[lob, None] * np.sum(res * coef[pix], 1))
    pix, lob = np.nonzero(rim)
    if len(pix):
        reach_r = (quad.lobe_radius + 1.0) * widths[pix, lob]
        rho_r = np.hypot(xs[pix, 0] - lt.cx, xs[pix, 1] - lt.cy)
        window = np.stack([np.maximum(rho_r - reach_r, 0.0), np.full(len(pix), lt.r),
                           np.arctan2(xs[pix, 1] - lt.cy, xs[pix, 0] - lt.cx), np.arcsin(np.minimum(reach_r / rho_r, 1.0))], -1)
        gu, gw = np.polynomial.legendre.leggauss(quad.rim_nodes)
        f = _compiled("rim", aspect=float(geo.aspect), lobe=lobe, fresnel=fmode)
        (res,) = _run_chunks(f, [sig_l[pix, lob], rough_l[pix, lob], window, m["normal"][pix], fcap[pix], pts[pix]],
                             (frame, em, data_j, (jnp.asarray(gu, dt), jnp.asarray(gw, dt))), len(pix), chunk, dt)
        np.add.at(spec_out, pix, mix.weight[lob, None] * np.sum(res * coef[pix], 1))
    if components:
        return {"diffuse": dif_out.reshape(lead + (3,)), "specular": spec_out.reshape(lead + (3,))}
    return (dif_out + spec_out).reshape(lead + (3,))
