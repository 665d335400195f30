"""The renderer of recovered maps (Sec. 5.3, 8, Figs. 9, 10): quadrature against brute force,
convergence for narrow lobes, Fresnel restoration, and relighting against the simulator's photos."""

import math

import numpy as np
import pytest

from paper_repro import render
from paper_repro.capture import setup as S
from paper_repro.model import fresnel
from paper_repro.model.emission import MonitorEmission

ST = S.desktop()
EM = MonitorEmission()
DISKS = [(0.0, 0.0, 0.5), (-1.3, 0.5, 0.5), (1.1, -0.6, 0.5)]  # the simulator's LIGHTS


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _normal_to(p, xt, st=ST):
    """The normal that mirrors the camera into screen point ``xt`` (the lobe's centre lands there)."""
    return _unit(_unit(st.to_world(np.asarray(xt, float)) - p) + _unit(st.E - p))


def _maps(a_d, a_s, sigma, gamma, n):
    n = np.atleast_2d(n)
    P = len(n)
    f = lambda v, shape: np.broadcast_to(np.asarray(v, float), shape).copy()
    return dict(a_d=f(a_d, (P, 3)), a_s=f(a_s, (P, 3)), sigma=f(sigma, (P,)), gamma=f(gamma, (P,)), normal=n)


def _disk_grid(disk, N):
    cx, cy, r = disk
    u = (np.arange(N) + 0.5) / N * 2 - 1
    X, Y = np.meshgrid(cx + r * u, cy + r * u)
    inside = (X - cx) ** 2 + (Y - cy) ** 2 <= r * r
    return np.stack([X[inside], Y[inside]], -1), (2 * r / N) ** 2


def _brute(p, n, disk, N, sigma=None, gamma=None, st=ST, mask=None, lobe="microfacet", law=None):
    """Eq. (1) summed over a fine uniform grid on the disk: Lambert (1/pi) or the two-lobe mixture
    with Schlick's Fresnel, in float64 numpy; ``lobe="microfacet"``: the simulator's own Beckmann
    lobes with Smith shadowing (``simulate.brdf.specular_lobe``, an implementation independent of
    the renderer's), ``"ggx"``: the simulator's exact GGX lobes, ``"blinn"``: the Blinn mixture
    (module doc of paper_repro.render), with the simulator's Fresnel ``law`` if given. ``mask(x)``
    restricts the lit area further (a rasterised light)."""
    x, dA = _disk_grid(disk, N)
    if mask is not None:
        x = x[mask(x)]
    v = st.to_world(x) - p
    D = np.linalg.norm(v, axis=-1)
    wi = v / D[:, None]
    x0, d = st.foot(p[None])
    L = np.asarray(EM.radiance(x, x0[0], d[0])) * d[0] / D**3 * dA
    cos_i = wi @ n
    if sigma is None:
        return np.sum(np.maximum(cos_i, 0) / np.pi * L)
    wo = _unit(st.E - p)
    c = math.sqrt(2 / (gamma**-2 + gamma**2))
    widths = (c * sigma / gamma, c * sigma * gamma)
    if lobe in ("microfacet", "ggx"):
        import jax.numpy as jnp

        from paper_repro.simulate import brdf  # the simulator's lobe as the reference (the renderer never imports it)

        frame = brdf.tangent_frame(jnp.asarray(n, jnp.float64))
        wo_b = jnp.broadcast_to(jnp.asarray(wo, jnp.float64), wi.shape)
        mat = brdf.Material(distribution="ggx") if lobe == "ggx" else brdf.DEFAULT
        mat = mat if law is None else brdf.Material(mat.distribution, law)
        f = sum(0.5 * np.asarray(brdf.specular_lobe(jnp.asarray(wi, jnp.float64), wo_b, frame, s, material=mat), np.float64)
                for s in widths)
        return np.sum(f * L)
    H = wi + wo
    Hl, Hn = np.linalg.norm(H, axis=-1), H @ n
    t2 = np.sum((H - Hn[:, None] * n) ** 2, -1) / Hn**2
    g = sum(0.5 * (s**-2 - 2) / (2 * np.pi) * np.exp(-0.5 * s**-2 * np.log1p(t2)) for s in widths)
    F = np.asarray(fresnel.schlick(Hl / 2)) / fresnel.F0
    return np.sum(np.where(cos_i > 0, g * F / (2 * Hl * (Hn / Hl) ** 3), 0) * L)


# --- (1) diffuse against brute force ---------------------------------------------------------------


def test_diffuse_matches_brute_force():
    pts = np.array([[0.0, 0.0, 0.0], [0.4, -0.3, 0.0], [-0.5, 0.5, 0.0]])
    n = _unit([[0, 0, 1.0], [0.2, -0.1, 1], [-0.3, 0.2, 1]])
    for disk in DISKS:
        out = render.render_maps(_maps(1.0, 0.0, 0.1, 1.5, n), pts, ST, disk)
        ref = np.array([_brute(p, ni, disk, 1000) for p, ni in zip(pts, n)])
        np.testing.assert_allclose(out[:, 0], ref, rtol=5e-3)
        np.testing.assert_allclose(out[:, 0], ref, rtol=2e-4)  # measured: 1e-5 (the brute grid's rim)
        np.testing.assert_allclose(out, out[:, :1] * np.ones(3), rtol=1e-6)  # white light, grey albedo


# --- (2) glossy pixels: convergence and agreement ----------------------------------------------


@pytest.mark.parametrize("sigma", [0.01, 0.004])
def test_glossy_converges(sigma):
    p = np.array([0.1, -0.2, 0.0])
    spots = [(0.0, 0.0), (0.3, 0.1), (0.5, 0.0), (0.35, 0.35), (0.52, 0.0)]  # inside, on and across the rim
    n = np.stack([_normal_to(p, x) for x in spots])
    maps = _maps(0.0, 1.0, sigma, 1.3, n)
    pts = np.repeat(p[None], len(spots), 0)
    base = render.render_maps(maps, pts, ST, DISKS[0], components=True)["specular"][:, 0]
    fine = render.render_maps(maps, pts, ST, DISKS[0], quad=render.Quadrature().refined(), components=True)["specular"][:, 0]
    assert np.all(base > 0.05)
    np.testing.assert_allclose(base, fine, rtol=5e-3)
    # the narrow lobe's own grid against a brute-force sum on a fine screen grid (mirror point on the rim)
    ref = _brute(p, n[2], DISKS[0], 1500, sigma, 1.3)
    assert base[2] == pytest.approx(ref, rel=5e-3)
    # the paper's Blinn lobes by the same quadrature
    blinn = render.render_maps({k: v[2:3] for k, v in maps.items()}, pts[2:3], ST, DISKS[0], lobe="blinn",
                               components=True)["specular"][0, 0]
    assert blinn == pytest.approx(_brute(p, n[2], DISKS[0], 1500, sigma, 1.3, lobe="blinn"), rel=5e-3)


@pytest.mark.parametrize("sigma", [0.02, 0.1])
def test_ggx_lobe_is_the_simulators_ggx_lobe(sigma):
    """``lobe="ggx"`` (four Gaussians per GGX lobe) against a brute-force sum of the simulator's exact
    GGX lobes on the disk: within 1.5 % where the lobe's centre lies inside, on and outside the rim
    (measured: 0.1-1.2 %), where the Beckmann lobe of the same maps is 11-73 % off."""
    p = np.array([0.1, -0.2, 0.0])
    spots = [(0.0, 0.0), (0.5, 0.0), (0.8, 0.2)]
    n = np.stack([_normal_to(p, x) for x in spots])
    maps = _maps(0.0, 1.0, sigma, 1.2, n)
    pts = np.repeat(p[None], len(spots), 0)
    ggx = render.render_maps(maps, pts, ST, DISKS[0], lobe="ggx", components=True, dtype=np.float64)["specular"][:, 0]
    beckmann = render.render_maps(maps, pts, ST, DISKS[0], components=True, dtype=np.float64)["specular"][:, 0]
    ref = np.array([_brute(p, ni, DISKS[0], 1500, sigma, 1.2, lobe="ggx") for ni in n])
    np.testing.assert_allclose(ggx, ref, rtol=0.015)
    assert np.all(np.abs(beckmann / ref - 1) > 3 * np.abs(ggx / ref - 1))


def test_lobe_grid_and_light_nodes_agree():
    """A moderately wide lobe integrated on its own grid or over the disk's nodes: the two paths meet."""
    p = np.array([0.1, -0.2, 0.0])
    n = np.stack([_normal_to(p, x) for x in [(0.0, 0.0), (0.4, 0.0), (0.7, 0.3)]])
    maps = _maps(0.0, 1.0, 0.04, 1.2, n)
    pts = np.repeat(p[None], 3, 0)
    own = render.render_maps(maps, pts, ST, DISKS[0], quad=render.Quadrature(switch=100.0, lobe_nodes=41), components=True)
    nodes = render.render_maps(maps, pts, ST, DISKS[0], quad=render.Quadrature(switch=1e-6, disk_radial=24, disk_angular=64), components=True)
    np.testing.assert_allclose(own["specular"], nodes["specular"], rtol=3e-3)


def test_screen_image_matches_disk():
    """The same disk as an LCD image (mip-mapped on the lobe grids, cell averages for Lambert):
    Lambert as for the exact disk; lobes across the rim as a brute-force sum over the raster."""
    H, W = 540, 960
    cx = ((np.arange(W) + 0.5) / W * 2 - 1) * math.pi
    cy = (1 - (np.arange(H) + 0.5) / H * 2) * math.pi / ST.aspect
    X, Y = np.meshgrid(cx, cy)
    img = ((X - 0.2) ** 2 + (Y - 0.1) ** 2 <= 0.25).astype(float)
    p = np.array([0.1, -0.2, 0.0])
    spots, sigmas = [(0.2, 0.1), (0.7, 0.1), (0.2, 0.58), (0.5, 0.5)], [0.01, 0.01, 0.004, 0.05]
    n = np.stack([_normal_to(p, x) for x in spots] + [_unit([0.1, 0.1, 1])])
    maps = _maps(0.5, 1.0, sigmas + [0.3], 1.5, n)
    pts = np.repeat(p[None], len(n), 0)
    disk = render.render_maps(maps, pts, ST, render.Disk(0.2, 0.1, 0.5), components=True)
    image = render.render_maps(maps, pts, ST, img, components=True)
    np.testing.assert_allclose(image["diffuse"], disk["diffuse"], rtol=2e-3)
    np.testing.assert_allclose(image["specular"][[0, 4]], disk["specular"][[0, 4]], rtol=2e-3)  # inside; wide lobe

    def raster(x):  # the LCD image: the pixel under x
        col = np.clip(np.floor((x[:, 0] + math.pi) / (2 * math.pi) * W), 0, W - 1).astype(int)
        row = np.clip(np.floor((math.pi / ST.aspect - x[:, 1]) / (2 * math.pi / ST.aspect) * H), 0, H - 1).astype(int)
        return img[row, col] > 0

    for i in (1, 2, 3):  # across the rim, where the raster's pixel steps count (2% at sigma = 0.004)
        ref = _brute(p, n[i], (0.2, 0.1, 0.52), 1500, sigmas[i], 1.5, mask=raster)
        assert image["specular"][i, 0] == pytest.approx(ref, rel=6e-3)  # measured: 0.1-0.4%


# --- (3) Fresnel ------------------------------------------------------------------------------------


def test_conductor_fresnel_is_schlicks_curve_with_the_pixels_own_f0():
    """``fresnel="conductor"``: at the capture camera the lobe renders as with Schlick's F0 = 0.06
    (what the fit saw; within 0.2 %, measured 0.03 %), at a grazing view (theta_d 60 degrees) it is the
    simulator's lobe with Schlick's Fresnel of F0 = 0.9 by brute force (within 1 %, measured 0.5 %),
    where F0 = 0.06's rise makes it 1.5 times brighter."""
    from paper_repro.simulate import brdf
    from paper_repro.simulate.capture import grazing

    view = grazing(ST, 15.0)
    p = np.array([0.0, 0.0, 0.0])
    f0 = 0.9
    kw = dict(lobe="ggx", components=True, dtype=np.float64)

    def maps_of(n):  # the fit's a_s of what the capture camera saw of the pixel
        cos_c = float(n @ _unit(ST.E - p))
        return _maps(0.0, float(fresnel.cancel(f0 + (1 - f0) * (1 - cos_c) ** 5, cos_c)), 0.01, 1.3, n)

    at = {f: render.render_maps(maps_of(_normal_to(p, (0.0, 0.0))), p[None], ST, DISKS[0], fresnel=f, **kw)["specular"][0, 0]
          for f in (True, "conductor")}
    assert at["conductor"] == pytest.approx(at[True], rel=2e-3)
    n = _normal_to(p, (0.0, 0.0), view)
    new = {f: render.render_maps(maps_of(n), p[None], ST, DISKS[0], view=view, fresnel=f, **kw)["specular"][0, 0]
           for f in (True, "conductor")}
    ref = f0 * _brute(p, n, DISKS[0], 1500, 0.01, 1.3, st=view, lobe="ggx", law=brdf.Fresnel.schlick(f0))
    assert new["conductor"] == pytest.approx(ref, rel=0.01)
    assert new[True] > 1.4 * new["conductor"]


def test_dielectric_fresnel_is_the_exact_dielectrics_change_from_the_capture():
    """``fresnel=Dielectric(ior)``: at the capture camera the lobe renders the strength the fit
    saw (as Schlick's mode, within 0.2 %; measured 0.02 %), at a grazing view the simulator's lobe
    with the exact dielectric Fresnel of index 1.5 by brute force (within 1 %; measured 0.5 %), which
    Schlick's at F0 = 0.06 misses by 30 %."""
    from paper_repro.render.fresnel import Dielectric
    from paper_repro.simulate import brdf
    from paper_repro.simulate.capture import grazing

    with pytest.raises(ValueError, match="index of refraction"):
        Dielectric(0.8)
    law, ior, a_1 = brdf.Fresnel.dielectric(1.5), 1.5, 0.5
    view = grazing(ST, 15.0)
    p = np.array([0.0, 0.0, 0.0])
    kw = dict(lobe="ggx", components=True, dtype=np.float64)

    def maps_of(n):  # the fit's a_s of what the capture camera saw of a lobe of strength a_1 at normal incidence
        cos_c = float(n @ _unit(ST.E - p))
        return _maps(0.0, float(fresnel.cancel(a_1 * float(law.factor(cos_c)), cos_c)), 0.01, 1.3, n)

    modes = (True, Dielectric(ior))
    at = [render.render_maps(maps_of(_normal_to(p, (0.0, 0.0))), p[None], ST, DISKS[0], fresnel=f, **kw)["specular"][0, 0] for f in modes]
    assert at[1] == pytest.approx(at[0], rel=2e-3)
    n = _normal_to(p, (0.0, 0.0), view)
    new = [render.render_maps(maps_of(n), p[None], ST, DISKS[0], view=view, fresnel=f, **kw)["specular"][0, 0] for f in modes]
    ref = a_1 * _brute(p, n, DISKS[0], 1500, 0.01, 1.3, st=view, lobe="ggx", law=law)
    assert new[1] == pytest.approx(ref, rel=0.01)
    assert abs(new[0] / ref - 1) > 0.2


def test_fresnel_at_grazing_view():
    from paper_repro.simulate.capture import grazing  # geometry only: the renderer itself never imports simulate

    view = grazing(ST, 15.0)
    p = np.array([0.0, 0.0, 0.0])
    n = _normal_to(p, (0.0, 0.0), view)
    maps = _maps(0.3, 0.5, 0.01, 1.3, n)
    parts = {f: render.render_maps(maps, p[None], ST, DISKS[0], view=view, fresnel=f, components=True) for f in (True, False, "capture")}
    cos_v, cos_c = float(n @ _unit(view.E - p)), float(n @ _unit(ST.E - p))
    ratio = float(fresnel.schlick(cos_v)) / fresnel.F0
    assert ratio > 1.4  # theta_d = 60 degrees: Schlick's rise is clearly visible (Fig. 10)
    spec = {f: v["specular"][0] for f, v in parts.items()}
    np.testing.assert_allclose(spec[True] / spec[False], ratio, rtol=1e-2)
    np.testing.assert_allclose(spec[True] / spec["capture"], float(fresnel.schlick(cos_v) / fresnel.schlick(cos_c)), rtol=1e-2)
    np.testing.assert_allclose(parts[True]["diffuse"], parts[False]["diffuse"])  # Lambert is untouched
    # at the capture view, restoring Fresnel gives back the capture strength (fit's cancel/restore)
    n_c = _normal_to(p, (0.0, 0.0))
    m_c = _maps(0.3, 0.5, 0.01, 1.3, n_c)
    a, b = (render.render_maps(m_c, p[None], ST, DISKS[0], fresnel=f, components=True)["specular"] for f in (True, "capture"))
    np.testing.assert_allclose(a, b, rtol=2e-3)


# --- API details ------------------------------------------------------------------------------------


def test_api_shapes_views_and_errors(tmp_path):
    grid = S.SampleGrid(1.2, 4)
    pts = grid.points()
    n = np.broadcast_to([0.0, 0.0, 1.0], (4, 4, 3))
    maps = (np.full((4, 4, 3), 0.5), np.full((4, 4, 3), 0.2), np.full((4, 4), 0.05), np.full((4, 4), 1.5), n)
    out = render.render_maps(maps, pts, ST, DISKS[0])
    assert out.shape == (4, 4, 3) and np.all(out > 0)
    moved = render.render_maps(maps, pts, ST, DISKS[0], view=ST.E + np.array([1.0, 0.0, 0.0]))
    assert not np.allclose(moved, out)
    same = render.render_maps(maps, pts, ST, render.Disk(0.0, 0.0, 0.5, color=(1.0, 0.5, 0.0)))
    np.testing.assert_allclose(same[..., 1], 0.5 * out[..., 1], rtol=1e-6)
    np.testing.assert_allclose(same[..., 2], 0.0, atol=1e-12)
    with pytest.raises(ValueError, match="gamma"):
        render.render_maps(dict(zip(render.MAP_NAMES, (maps[0], maps[1], maps[2], np.full((4, 4), 0.5), n))), pts, ST, DISKS[0])
    with pytest.raises(ValueError, match="fresnel"):
        render.render_maps(maps, pts, ST, DISKS[0], fresnel="yes")
    with pytest.raises(ValueError, match="pixels"):
        render.render_maps(maps, pts[:2], ST, DISKS[0])
    srgb = render.to_srgb(np.array([0.0, 0.0031308, 0.5, 2.0]))
    np.testing.assert_allclose(srgb, [0.0, 0.0031308 * 12.92, 1.055 * 0.5 ** (1 / 2.4) - 0.055, 1.0], rtol=1e-6)
    ref = np.array([0.0, 0.5, 1.0])
    assert render.psnr(ref + 0.01, ref) == pytest.approx(40.0)
    assert render.psnr(ref, ref) == math.inf
    render.write_exr(tmp_path / "r.exr", out)
    assert (tmp_path / "r.exr").stat().st_size > 0


# --- (4) against the simulator's relighting photos ----------------------------------------------------


def test_relighting_against_simulator():
    """Ground-truth maps rendered with this renderer (Blinn + Schlick, Gaussian emission) against
    the simulator's photos (Beckmann + Smith, rational LCD emission, camera noise). The screen's
    black level and the room's ambient light are added by linearity (they are part of the photos)."""
    from paper_repro.simulate.capture import simulate

    ds = simulate("pynchon", 24, progress=False, held_out=False)  # the relight photos do not depend on held_out
    at = ds.attrs
    mk = lambda s: S.Setup(T=s["T"], t=s["t"], E=s["E"], aspect=s["aspect"], meters_per_unit=s["meters_per_unit"], name=s["name"])
    setup, views = mk(at["setup"]), {k: mk(v) for k, v in at["views"].items()}
    X, Y = np.meshgrid(ds["x"].values, ds["y"].values)
    pts = np.stack([X, Y, np.zeros_like(X)], -1)
    maps = {k: ds[k].values for k in render.MAP_NAMES}
    full, ambient, black = at["camera"]["full_scale"], at["camera"]["ambient"], at["display"]["black_level"]
    room = ambient * (maps["a_d"] + 0.05 * maps["a_s"])
    results = {}
    for v, (name, view) in enumerate(views.items()):
        glow = render.render_maps(maps, pts, setup, np.ones((9, 16)), view=view)  # the whole screen at white
        for li, light in enumerate(at["lights"]):
            rad = render.render_maps(maps, pts, setup, tuple(light), view=view)
            photo = ((1 - black) * rad + black * glow + room) / full  # camera units (simulate/camera.py)
            ref = ds["relight"].values[v, li]
            results[name, li] = render.psnr(photo, ref)
            assert photo.mean() == pytest.approx(float(ref.mean()), rel=0.06)
    print("\nPSNR (dB) per view x light:", {f"{k[0]}/{k[1]}": round(v, 1) for k, v in results.items()})
    for (name, _), value in results.items():
        # measured: capture, rotated90, rotated180 42-51 dB; grazing 27-33 dB (no highlight reaches the
        # camera there, so the peak is a diffuse pixel and the Blinn vs Beckmann+Smith tails dominate)
        assert value >= (24.0 if name == "grazing" else 38.0), (name, value)


def test_renderer_does_not_import_the_simulator():
    """The renderer is the fit's side of the gap: it must not use the simulator's BRDF."""
    import subprocess
    import sys

    code = "import sys, paper_repro.render; assert not any(m.startswith('paper_repro.simulate') for m in sys.modules)"
    subprocess.run([sys.executable, "-c", code], check=True)
