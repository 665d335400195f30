r"""A Mitsuba 3 scene of the fitted sample under the capture's screen (``paper-repro export
--format mitsuba``), and the round trip that checks it against the project's own renderer.

:func:`write_scene` writes ``scene.xml`` (``<scene version="3.0.0">``) and its textures into a
folder:

* **the sample**: a ``rectangle`` of the sample's side in world units (screen units, the
  screen's half-width = pi; docs/conventions.md) on the plane z = 0, normal +z, with the BSDF

  ``normalmap(normal_tangent) o blendbsdf(1/2: diffuse(2 a_d), blendbsdf(1/2: roughconductor(alpha_1, 2 s), roughconductor(alpha_2, 2 s)))``

  = :math:`a_d/\pi` + half of each of two ``beckmann`` microfacet lobes (``ggx`` for a result fitted
  with the GGX lobe, ``FitConfig.lobe = "ggx"``: each lobe's GGX roughness is the same
  :math:`\sqrt2\sigma_l`) of alphas
  :math:`\sqrt2\,c\sigma/\gamma` and :math:`\sqrt2\,c\sigma\gamma` (App. C's two widths: a
  Beckmann slope density of alpha :math:`\sqrt2 s` is a normal density of std :math:`s` in the
  half-vector plane, exactly App. C's Gaussian), each of strength ``s`` (``blendbsdf`` is convex,
  hence the doubled reflectances ``diffuse_x2`` and ``specular_x2``). Every bitmap is sampled
  with ``to_uv`` = (u, 1 - v), so that the textures keep the project's orientation (row 0 = +y);
  the rectangle's tangent frame is (+x, +y, +z), the tangent space of ``normal_tangent``.
* **Fresnel** (``fresnel``): ``"dielectric"`` (default): the lobes are ``roughconductor`` with
  a real index :math:`\eta` and ``k = 0``, i.e. the exact unpolarised dielectric Fresnel
  reflectance :math:`F_\eta(\omega_i\cdot h)`: by default :math:`\eta = (1 + \sqrt{F_0})/(1 -
  \sqrt{F_0}) = 1.6488`, :math:`F_\eta(0°) = F_0 = 0.06`, or the material's own (``ior``, e.g.
  1.5 for a plastic); ``s`` = :math:`a_{obs}/F_\eta(\theta_{cap})`, the observed strength
  (``a_s_observed``) with *this* Fresnel's factor at the capture geometry divided out
  (:math:`\cos\theta_{cap} = n\cdot\omega_o` at the capture camera): the capture view renders
  the strength the capture saw, new geometries the dielectric's change from it, as the renderer's
  ``fresnel=Dielectric(ior)`` does (:mod:`paper_repro.render.fresnel`; Schlick's curve at
  :math:`F_0 = 0.06`, the renderer's ``fresnel=True``, is no index's: 13 % below the exact one at
  45 degrees, 21 % at 60); ``"none"``: ``material = "none"`` (:math:`F = 1`) and ``s`` =
  :math:`a_s` (the renderer's ``fresnel=False``); ``"capture"``: :math:`F = 1` and ``s`` =
  ``a_s_observed``, the capture's strength frozen (``fresnel="capture"``, Fig. 10's "without
  Fresnel"), the default for a fit told it is a metal (:func:`scene_fresnel`: a metal's
  reflectance barely changes before grazing; copper's rises 1.2 times in blue by 75 degrees).
  :func:`round_trip` renders the project's side in the scene's own law
  (:func:`render_fresnel`).
* **the light**: the capture's screen (``T``, ``t``, its size :math:`2\pi \times 2\pi/a`) as a
  ``rectangle`` with an ``area`` emitter facing the sample, full white; or, with ``light`` a
  :class:`~paper_repro.render.Disk`, a ``disk`` emitter on the screen plane (and the rest of the
  screen glowing at ``black_level`` of white, if given). Radiance is in the fit's units (the
  monitor calibration's :math:`c_E` = full white at the emission peak, camera units), so renders
  are in the photos' units. ``emission="profile"`` (default) bakes the monitor's angular profile
  :math:`\tilde N_E((x - x_0)/d)` (Sec. 4.2) into a radiance texture as seen from the sample's
  centre: an area light cannot vary with direction, so this is exact at the centre only (off by
  up to 2.5, 7 and 5.5 % at the corners for the simulator's three disks, desktop preset);
  ``"flat"`` emits :math:`c_E` uniformly.
* **the camera**: a ``perspective`` pinhole at the capture's ``E`` (or ``view``'s), either looking
  at the sample's centre (``camera="perspective"``, fov fitted to the sample) or, with
  ``camera="rectified"``, with its image plane parallel to the sample and the principal point
  offset so that the N x N image is exactly the sample square (row 0 = +y): the rectified view
  of the capture's photos and of the project's renderings, pixel for pixel, with each pixel's
  true view direction. Box pixel filter (a pixel is the mean over its area), ``direct`` integrator
  (the sample is flat: direct light is all of it).

**How exact the mapping is** (the model's BRDF against Mitsuba's): the project's renderer's
default lobe (:mod:`paper_repro.render`, ``lobe="microfacet"``) is this BSDF's Beckmann lobe,
:math:`f_s = D\,G\,F/(4\cos\theta_i\cos\theta_o)` per lobe, Smith's :math:`G` by Walter et al.'s
rational fit (within 0.5 % of the exact one Mitsuba evaluates), and the same Fresnel law
(:func:`render_fresnel`). ``lobe="gaussian"`` and ``"blinn"`` (App. C's normalised half-vector
density, without :math:`G` and the half-vector factor) differ from it by
:math:`(n\cdot h)\cos\theta_o/((\omega_o\cdot h)\,G)`, large far from the mirror direction at
grazing views. Mitsuba's
``normalmap`` is set up as the renderer does (``use_shadowing_function`` and
``flip_invalid_normals`` off: nothing where the view or the light is below the shading normal).
:func:`round_trip` measures the whole: Mitsuba's rendering against the renderer's of the same
maps, camera and light, PSNR (README.md).

Only Mitsuba's ``scalar_rgb`` variant is used (:func:`render_scene`): the ``llvm_*`` variants
abort on CPUs whose LLVM lacks ``fminimum`` (docs/conventions.md, "Known traps").
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from ..evaluate import fit_fresnel, relight_ior, relight_renderings
from ..fit.results import fit_lobe
from ..model.emission import MonitorEmission
from ..model.fresnel import F0, dielectric_fresnel
from ..capture.setup import SampleGrid, Setup
from ..render import MAP_NAMES, Disk, as_light, psnr, render_maps
from ..render.fresnel import Dielectric
from . import textures as tx

FRESNEL_MODES = ("dielectric", "none", "capture")
"""Mitsuba Fresnel modes (module doc) -> :func:`paper_repro.render.render_maps`'s ``fresnel``."""
RENDER_FRESNEL = {"dielectric": Dielectric(), "none": False, "capture": "capture"}
CAMERAS = ("perspective", "rectified")
EMISSIONS = ("profile", "flat")


def render_fresnel(fresnel: str, ior: float | None = None):
    """The renderer's mode (:func:`paper_repro.render.render_maps`'s ``fresnel``) of the scene's
    Fresnel mode ``fresnel`` (:data:`FRESNEL_MODES`): for ``"dielectric"`` the exact dielectric of
    index ``ior`` (default 1.6488, :class:`~paper_repro.render.Dielectric`), the scene's own law."""
    if fresnel not in FRESNEL_MODES:
        raise ValueError(f"fresnel must be one of {FRESNEL_MODES}, got {fresnel!r}")
    if ior is not None and fresnel != "dielectric":
        raise ValueError(f"an index of refraction ({ior}) goes with the dielectric Fresnel mode, not {fresnel!r}")
    return Dielectric(ior) if ior is not None else RENDER_FRESNEL[fresnel]


def capture_fresnel(ds, ior: float | None = None) -> np.ndarray:
    """(N, N): :func:`paper_repro.model.fresnel.dielectric_fresnel` of index ``ior`` (default
    1.6488) at the capture geometry's mirror configuration, cos = n . omega_o towards the capture
    camera at each pixel centre (as the fit's Fresnel cancellation, :func:`paper_repro.fit.maps`)."""

    N = ds.sizes["x"]
    pts = SampleGrid(tx.sample_size_units(ds), N).points().reshape(-1, 3)
    wo = Setup.from_dict(ds.attrs["setup"]).view_direction(pts)
    return np.asarray(dielectric_fresnel(np.sum(wo * ds.normal.values.reshape(-1, 3), -1), ior), np.float64).reshape(N, N)


SCENE_FILES = ("scene.xml",) + tuple(f"textures/{n}.exr" for n in ("diffuse_x2", "specular_x2", "alpha_1", "alpha_2", "normal_tangent",
                                                                    "emission_screen", "emission_disk"))
"""The files :func:`write_scene` may write (relative to its folder)."""


def _fmt(v) -> str:
    return ", ".join(f"{float(x):.9g}" for x in np.ravel(v))


def _matrix(M) -> str:
    return " ".join(f"{float(x):.9g}" for x in np.asarray(M, np.float64).ravel())


def _frame(a, b, c, o) -> np.ndarray:
    """4 x 4 affine matrix with columns a, b, c and translation o."""
    M = np.eye(4)
    M[:3, 0], M[:3, 1], M[:3, 2], M[:3, 3] = a, b, c, o
    return M


def _bitmap(name: str, file: str, filter_type: str, flip: bool = True, wrap: str = "clamp") -> str:
    """A raw (linear) bitmap texture; ``flip``: looked up at (u, 1 - v), so that row 0 is v = 1."""
    to_uv = '<transform name="to_uv"><scale x="1" y="-1"/><translate x="0" y="1"/></transform>' if flip else ""
    return (f'<texture type="bitmap" name="{name}"><string name="filename" value="{file}"/><boolean name="raw" value="true"/>'
            f'<string name="filter_type" value="{filter_type}"/><string name="wrap_mode" value="{wrap}"/>{to_uv}</texture>')


def view_of(ds, view=None) -> Setup:
    """The setup a scene shows: the result's capture setup, a :class:`Setup` (new screen and
    camera), or a camera position (3,) with the capture's screen."""
    setup = Setup.from_dict(ds.attrs["setup"])
    if view is None:
        return setup
    if isinstance(view, Setup):
        return view
    E = np.asarray(view, np.float64)
    if E.shape != (3,):
        raise ValueError(f"view must be a Setup or a camera position (3,), got shape {E.shape}")
    return dataclasses.replace(setup, E=E, name=f"{setup.name}+camera")


def _profile(emission, geo: Setup, x) -> np.ndarray:
    """The monitor's angular profile N~_E((x - x0)/d) towards the sample's centre at screen points x (..., 2)."""
    x0, d = geo.foot(np.zeros((1, 3)))
    u = (np.asarray(x) - x0[0]) / d[0]
    return emission.c_E * np.exp(-0.5 * ((u[..., 0] / emission.s_x) ** 2 + ((u[..., 1] - emission.m_y) / emission.s_y) ** 2))


def _camera_xml(geo: Setup, size: float, camera: str, width: int, spp: int) -> tuple[str, int, int]:
    E = geo.E
    if camera == "rectified":
        W = H = width
        fov = math.degrees(2 * math.atan(size / (2 * E[2])))
        lookat = f'<lookat origin="{_fmt(E)}" target="{_fmt(E - [0, 0, 1])}" up="0, 1, 0"/>'
        extra = (f'<float name="principal_point_offset_x" value="{-E[0] / size:.9g}"/>'
                 f'<float name="principal_point_offset_y" value="{E[1] / size:.9g}"/>')
    else:
        W, H = width, max(1, int(round(width * 3 / 4)))
        fwd = -E / np.linalg.norm(E)
        up = np.array([0.0, 0.0, 1.0]) if abs(fwd[2]) < 0.99 else np.array([0.0, 1.0, 0.0])
        left = np.cross(up, fwd)
        left /= np.linalg.norm(left)
        up2 = np.cross(fwd, left)
        h = size / 2
        corners = np.array([[sx * h, sy * h, 0.0] for sx in (-1, 1) for sy in (-1, 1)]) - E
        tx_ = np.abs(corners @ left) / (corners @ fwd)
        ty_ = np.abs(corners @ up2) / (corners @ fwd) * (W / H)
        fov = math.degrees(2 * math.atan(1.08 * max(tx_.max(), ty_.max())))
        lookat = f'<lookat origin="{_fmt(E)}" target="0, 0, 0" up="{_fmt(up)}"/>'
        extra = ""
    xml = f'''  <sensor type="perspective">
    <float name="fov" value="{fov:.9g}"/>
    <string name="fov_axis" value="x"/>
    <float name="near_clip" value="0.01"/>
    {extra}
    <transform name="to_world">{lookat}</transform>
    <sampler type="multijitter"><integer name="sample_count" value="{spp}"/></sampler>
    <film type="hdrfilm">
      <integer name="width" value="{W}"/>
      <integer name="height" value="{H}"/>
      <string name="pixel_format" value="rgb"/>
      <rfilter type="box"/>
    </film>
  </sensor>'''
    return xml, W, H


def scene_fresnel(ds) -> str:
    """The scene's Fresnel mode by default (:data:`FRESNEL_MODES`): ``"capture"`` for a fit told it
    is a metal (``FitConfig.metal``; the capture's strength frozen, the nearest of these modes to a
    metal's nearly flat law, :func:`paper_repro.evaluate.fit_fresnel`), else ``"dielectric"``."""
    return "capture" if fit_fresnel(ds) == "conductor" else "dielectric"


def write_scene(ds, out_dir, *, fresnel: str | None = None, view=None, light=None, black_level: float = 0.0,
                emission: str = "profile", camera: str = "perspective", width: int | None = None, spp: int = 64,
                filter_type: str = "bilinear", overwrite: bool = False, ior: float | None = None) -> Path:
    """Write ``scene.xml`` and ``textures/`` for result ``ds`` into ``out_dir`` (module doc);
    returns the XML's path. ``view``: None (the capture's camera and screen), a :class:`Setup`
    or a camera position (3,). ``light``: None (the whole screen white) or a
    :class:`~paper_repro.render.Disk` (or ``(cx, cy, r)``) on black, the rest of the screen at
    ``black_level``. ``width``: image width in pixels (default: the result's resolution).
    ``filter_type``: the textures' lookup (``"bilinear"``, or ``"nearest"``: each pixel's maps
    constant over it, as the project's renderer sees them). ``ior``: with ``fresnel="dielectric"``,
    the lobes' index of refraction (default the one the result was fitted with,
    :func:`paper_repro.evaluate.relight_ior`, else 1.6488, that of :math:`F_0 = 0.06`; 1.5 for most
    plastics). ``fresnel``: default :func:`scene_fresnel`'s. Existing files of :data:`SCENE_FILES`
    are replaced only with ``overwrite``."""

    fresnel = scene_fresnel(ds) if fresnel is None else fresnel
    law = render_fresnel(fresnel, relight_ior(ds, fresnel, ior))
    if camera not in CAMERAS or emission not in EMISSIONS or filter_type not in ("bilinear", "nearest"):
        raise ValueError(f"camera must be one of {CAMERAS}, emission one of {EMISSIONS}, filter_type bilinear or nearest")
    if not (0 <= black_level < 1):
        raise ValueError(f"black_level must be in [0, 1), got {black_level}")
    lt = None if light is None else as_light(light)
    if lt is not None and not isinstance(lt, Disk):
        raise ValueError("a Mitsuba scene's light is the whole screen (None) or a Disk")
    N = ds.sizes["x"]
    width = N if width is None else int(width)
    if width < 1 or int(spp) != spp or spp < 1:
        raise ValueError(f"width and spp must be integers >= 1, got {width} and {spp}")
    geo = view_of(ds, view)
    hx, hy = geo.half_extent
    if lt is not None and (abs(lt.cx) + lt.r > hx + 1e-9 or abs(lt.cy) + lt.r > hy + 1e-9):
        raise ValueError(f"the disk ({lt.cx:g}, {lt.cy:g}, r {lt.r:g}) must lie within the screen, "
                         f"|cx| + r <= {hx:.4g} and |cy| + r <= {hy:.4g} (screen units)")
    out_dir = Path(out_dir)
    files = [out_dir / f for f in SCENE_FILES]
    tx.refuse_clash(files, out_dir, overwrite)
    (out_dir / "textures").mkdir(parents=True, exist_ok=True)
    for f in files[1:]:  # the scene's textures are all rewritten (no stale emission textures)
        f.unlink(missing_ok=True)

    em = MonitorEmission(**ds.attrs["emission"])
    size = tx.sample_size_units(ds)
    strength = {"dielectric": lambda: ds.a_s_observed.values / capture_fresnel(ds, law.ior)[..., None], "none": lambda: ds.a_s.values,
                "capture": lambda: ds.a_s_observed.values}[fresnel]()
    a1, a2 = (tx.beckmann_alpha(s) for s in tx.lobe_widths(ds.sigma.values, ds.gamma.values))
    tex = {"diffuse_x2": 2 * ds.a_d.values, "specular_x2": 2 * strength, "alpha_1": a1, "alpha_2": a2,
           "normal_tangent": tx.tangent_normal(ds.normal.values)}
    for name, img in tex.items():
        tx.write_exr(out_dir / "textures" / f"{name}.exr", img, {"comments": f"paper-repro Mitsuba scene texture {name}"})

    cond = (f'<float name="eta" value="{law.ior:.9g}"/><float name="k" value="0"/>' if fresnel == "dielectric"
            else '<string name="material" value="none"/>')
    dist = "ggx" if scene_lobe(ds) == "ggx" else "beckmann"
    lobe = lambda a: (f'<bsdf type="roughconductor"><string name="distribution" value="{dist}"/>{cond}'
                      f'{_bitmap("alpha", f"textures/{a}.exr", filter_type)}'
                      f'{_bitmap("specular_reflectance", "textures/specular_x2.exr", filter_type)}</bsdf>')
    h = size / 2
    sample = f'''  <shape type="rectangle" id="sample">
    <transform name="to_world"><scale x="{h:.9g}" y="{h:.9g}" z="1"/></transform>
    <bsdf type="normalmap" id="svbrdf">
      {_bitmap("normalmap", "textures/normal_tangent.exr", filter_type)}
      <boolean name="use_shadowing_function" value="false"/>
      <boolean name="flip_invalid_normals" value="false"/>
      <bsdf type="blendbsdf">
        <float name="weight" value="0.5"/>
        <bsdf type="diffuse">{_bitmap("reflectance", "textures/diffuse_x2.exr", filter_type)}</bsdf>
        <bsdf type="blendbsdf">
          <float name="weight" value="0.5"/>
          {lobe("alpha_1")}
          {lobe("alpha_2")}
        </bsdf>
      </bsdf>
    </bsdf>
  </shape>'''

    T0, T1, ns = geo.T[:, 0], geo.T[:, 1], geo.screen_normal
    shapes = []
    flat = emission == "flat"

    def radiance(texture: str, pts, scale) -> str:
        if flat:
            return f'<rgb name="radiance" value="{_fmt(np.asarray(scale) * em.c_E)}"/>'
        img = _profile(em, geo, pts)[..., None] * np.asarray(scale)
        tx.write_exr(out_dir / "textures" / f"{texture}.exr", img, {"comments": "emitted radiance (c_E x angular profile towards the sample's centre)"})
        return _bitmap("radiance", f"textures/{texture}.exr", "bilinear", flip=False, wrap="repeat")

    screen_level = 1.0 if lt is None else black_level
    if screen_level > 0:
        nx, ny = 64, max(2, int(round(64 / geo.aspect)))
        u, v = (np.arange(nx) + 0.5) / nx, (np.arange(ny) + 0.5) / ny  # texture row i <-> v_i (no flip)
        X, Y = np.meshgrid(-hx + 2 * hx * u, -hy + 2 * hy * v)
        M = _frame(hx * T0, hy * T1, ns, geo.t)
        shapes.append(f'''  <shape type="rectangle" id="screen">
    <transform name="to_world"><matrix value="{_matrix(M)}"/></transform>
    <bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf>
    <emitter type="area">{radiance("emission_screen", np.stack([X, Y], -1), np.full(3, screen_level))}</emitter>
  </shape>''')
    if lt is not None:
        lift = 1e-4 if screen_level > 0 else 0.0  # in front of the glowing screen, towards the sample
        M = _frame(lt.r * T0, lt.r * T1, ns, geo.to_world(np.array([lt.cx, lt.cy])) + lift * ns)
        n_rho, n_phi = 16, 64
        rho, phi = (np.arange(n_rho) + 0.5) / n_rho * lt.r, (np.arange(n_phi) + 0.5) / n_phi * 2 * math.pi
        R, P = np.meshgrid(rho, phi)  # texture (phi, rho): Mitsuba's disk uv = (r, phi / 2 pi)
        pts = np.stack([lt.cx + R * np.cos(P), lt.cy + R * np.sin(P)], -1)
        shapes.append(f'''  <shape type="disk" id="disk">
    <transform name="to_world"><matrix value="{_matrix(M)}"/></transform>
    <bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf>
    <emitter type="area">{radiance("emission_disk", pts, np.asarray(lt.color))}</emitter>
  </shape>''')

    sensor, W, H = _camera_xml(geo, size, camera, width, spp)
    size_m = tx.sample_size_m(ds)
    xml = f'''<?xml version="1.0" encoding="utf-8"?>
<!-- paper-repro: the fitted SVBRDF of sample {ds.attrs.get("capture", {}).get("sample", "?")!s} ({N} x {N} maps) under its capture screen.
     Units: world = screen units (the screen's half-width is pi; {"%.6g m" % (size_m / size) if size_m else "metres unknown"} per unit);
     sample side {size:.6g} units; radiance in the fit's units (monitor c_E = {em.c_E:.6g}).
     Fresnel: {fresnel}; emission: {emission}; camera: {camera} at E = ({_fmt(geo.E)}); light: {"whole screen" if lt is None else f"disk ({lt.cx:g}, {lt.cy:g}, r {lt.r:g})"}.
     Render: mitsuba scene.xml (variant scalar_rgb), or paper_repro.export.mitsuba.render_scene. -->
<scene version="3.0.0">
  <integrator type="direct"/>
{sensor}
{sample}
{chr(10).join(shapes)}
</scene>
'''
    path = out_dir / "scene.xml"
    path.write_text(xml)
    return path


def render_scene(path, spp: int | None = None, seed: int = 0) -> np.ndarray:
    """Render a scene file with Mitsuba 3's ``scalar_rgb`` variant: (H, W, 3) float64 linear."""
    import mitsuba as mi  # lazy: Mitsuba takes seconds to load

    mi.set_variant("scalar_rgb")
    scene = mi.load_file(str(path))
    kw = {} if spp is None else {"spp": int(spp)}
    return np.asarray(mi.render(scene, seed=seed, **kw), np.float64)[..., :3]


def render_points(path, points, origin, spp: int = 1024, seed: int = 0) -> np.ndarray:
    """Radiance (P, 3) towards ``origin`` (the camera, (3,)) of sample points ``points`` (P, 3) in
    a scene file, one Mitsuba ``radiancemeter`` along each ray from ``origin`` through a point
    (``scalar_rgb``): point samples, as the project's renderer and the simulator's photos are
    (a camera's box-filtered pixel is the mean over its area instead)."""
    import mitsuba as mi  # lazy: Mitsuba takes seconds to load

    mi.set_variant("scalar_rgb")
    scene = mi.load_file(str(path))
    o = np.asarray(origin, np.float64)
    film = {"type": "hdrfilm", "width": 1, "height": 1, "pixel_format": "rgb", "rfilter": {"type": "box"}}
    out = np.empty((len(points), 3))
    for i, p in enumerate(np.asarray(points, np.float64)):
        d = (p - o) / np.linalg.norm(p - o)
        sensor = mi.load_dict({"type": "radiancemeter", "origin": o.tolist(), "direction": d.tolist(), "film": film,
                               "sampler": {"type": "independent", "sample_count": int(spp)}})
        out[i] = np.asarray(mi.render(scene, sensor=sensor, seed=seed + i), np.float64).reshape(-1)[:3]
    return out


def scene_lobe(ds) -> str:
    """The renderer's lobe (:data:`paper_repro.render.LOBES`) that the scene's BSDF is: ``"ggx"`` for a
    result fitted with the GGX lobe, else ``"microfacet"`` (Beckmann lobes)."""
    return "ggx" if fit_lobe(ds) == "ggx" else "microfacet"


def own_rendering(ds, view=None, light=(0.0, 0.0, 0.5), fresnel: str = "dielectric", emission: str = "flat",
                  lobe: str | None = None, supersample: int = 4, black_level: float = 0.0, ior: float | None = None) -> np.ndarray:
    """The project's renderer (:func:`paper_repro.render.render_maps`) of the same maps, camera and
    light as :func:`write_scene` with ``camera="rectified"``, ``filter_type="nearest"`` and width
    N: each pixel the mean over ``supersample`` x ``supersample`` points spread over it (Mitsuba's
    box filter), its maps constant over it. ``emission="flat"``: a uniform screen (no angular
    profile), as Mitsuba's ``flat``; ``"profile"``: the monitor calibration's per-point profile.
    ``lobe``: the renderer's (default: the scene's, :func:`scene_lobe`); the scene's Fresnel law
    (:func:`render_fresnel`)."""

    setup = Setup.from_dict(ds.attrs["setup"])
    geo = view_of(ds, view)
    em = MonitorEmission(**ds.attrs["emission"])
    if emission == "flat":
        em = MonitorEmission(em.c_E, 1e6, 1e6, 0.0)
    N = ds.sizes["x"]
    size = tx.sample_size_units(ds)
    K = int(supersample)
    pitch = size / N
    off = ((np.arange(K) + 0.5) / K - 0.5) * pitch
    centre = (np.arange(N) + 0.5) * pitch - size / 2
    Yc, Xc, Oy, Ox = np.meshgrid(-centre, centre, off, off, indexing="ij")  # (N, N, K, K): row, column, sub-row, sub-column
    pts = np.stack([Xc + Ox, Yc + Oy, np.zeros_like(Xc)], -1).reshape(-1, 3)
    maps = {k: np.repeat(ds[k].values.reshape(N * N, -1), K * K, axis=0).reshape((N * N * K * K,) + ds[k].shape[2:])
            for k in MAP_NAMES}
    # fresnel="capture": paper_repro.render freezes the capture's factor on a_s, i.e. renders a_s_observed
    kw = dict(emission=em, view=geo, fresnel=render_fresnel(fresnel, relight_ior(ds, fresnel, ior)), lobe=lobe or scene_lobe(ds))
    img = render_maps(maps, pts, setup, light, **kw)
    if black_level > 0:
        glow = render_maps(maps, pts, setup, np.ones((9, 16)), **kw)
        img = (1 - black_level) * img + black_level * glow
    return img.reshape(N, N, K * K, 3).mean(2)


def round_trip(ds, out_dir, view=None, light=(0.0, 0.0, 0.5), fresnel: str = "dielectric", spp: int = 256,
               supersample: int = 4, lobe: str | None = None, emission: str = "flat", overwrite: bool = True,
               ior: float | None = None) -> dict:
    """The exported scene (rectified camera at the view's ``E``, nearest texture lookups,
    ``light`` on the view's screen) rendered by Mitsuba against :func:`own_rendering` of the same
    maps: ``{"psnr_db", "mitsuba", "own", "scene"}`` (PSNR over the image, peak = the own
    rendering's maximum)."""

    path = write_scene(ds, out_dir, fresnel=fresnel, view=view, light=light, emission=emission, camera="rectified",
                       spp=spp, filter_type="nearest", overwrite=overwrite, ior=ior)
    mit = render_scene(path)
    own = own_rendering(ds, view, light, fresnel, emission, lobe, supersample, ior=ior)
    return {"psnr_db": float(psnr(mit, own)), "mitsuba": mit, "own": own, "scene": path}


def photo_comparison(result, truth, out_dir, view: str = "rotated90", light: int = 1, spp: int = 1024, fresnel: str = "dielectric") -> dict:
    """The exported scene of ``result`` against a simulated capture's relighting photo
    (``truth.relight``, view ``view``, disk ``light`` of :data:`paper_repro.simulate.capture.LIGHTS`):
    the scene (the view's screen and disk, the monitor's profile baked, the rest of the screen at
    the simulated display's black level, nearest texture lookups) rendered by Mitsuba at the pixel
    centres seen from the view's ``E`` (:func:`render_points`: the simulator's photos sample the
    pixel centres) plus the room's ambient light added by linearity as
    :func:`paper_repro.evaluate.relight_renderings` adds it, next to that function's own
    rendering: ``{"psnr_mitsuba_db", "psnr_own_db", "mitsuba", "own", "photo"}``."""

    names = list(truth.attrs["views"])
    v = names.index(view)
    geo = Setup.from_dict(truth.attrs["views"][view])
    at = truth.attrs
    path = write_scene(result, out_dir, fresnel=fresnel, view=geo, light=tuple(at["lights"][light]), black_level=at["display"]["black_level"],
                       emission="profile", camera="rectified", spp=spp, filter_type="nearest", overwrite=True)
    N = result.sizes["x"]
    pts = SampleGrid(tx.sample_size_units(result), N).points().reshape(-1, 3)
    room = at["camera"]["ambient"] * result.attrs["emission"]["c_E"] * (result.a_d.values + 0.05 * result.a_s.values)
    mit = render_points(path, pts, geo.E, spp).reshape(N, N, 3) + room
    own = relight_renderings(result, truth, fresnel=render_fresnel(fresnel, relight_ior(result, fresnel)))[v, light]
    photo = truth.relight.values[v, light]
    return {"psnr_mitsuba_db": float(psnr(mit, photo)), "psnr_own_db": float(psnr(own, photo)), "mitsuba": mit, "own": own, "photo": photo}
