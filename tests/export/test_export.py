"""The maps out into other renderers (paper_repro.export, README "Using the maps in a renderer"):
the EXR textures' conventions and headers, the GGX fit, the Mitsuba 3 scene rendered by Mitsuba
(scalar_rgb) against the project's renderer and against the simulator's photos, the glTF 2.0
material's structure, ``paper-repro export`` / ``relight``, and the per-pixel stage on a
dask.distributed cluster. One tiny simulated capture (PYNCHON 16 x 16) and its ground truth as
a result (evaluate.truth_result)."""

import json
import math
import shutil

import numpy as np
import OpenEXR
import pytest

from paper_repro import cli, evaluate, fit
from paper_repro.capture import store
from paper_repro.capture.photo_io import read_photo, write_exr
from paper_repro.export import gltf, mitsuba, textures
from paper_repro.fit import results
from paper_repro.model.emission import MonitorEmission
from paper_repro.capture.setup import Setup
from paper_repro.render import Disk, psnr
from paper_repro.simulate.capture import LIGHTS, view_setups

N = 16
EMISSION = MonitorEmission(1 / 1.5)
"""The simulated camera's scale (1 / full scale): what a monitor calibration recovers."""


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    """``cap.zarr`` (PYNCHON 16, simulated) and ``res.zarr``, its ground truth as a result."""
    from paper_repro.simulate.capture import simulate

    d = tmp_path_factory.mktemp("export")
    cap = simulate("pynchon", N, progress=False, out=d / "cap.zarr")
    store.write(evaluate.truth_result(cap, EMISSION), d / "res.zarr")
    return d


@pytest.fixture(scope="module")
def res(work):
    return results.open_result(work / "res.zarr").load()


def run(capsys, *args):
    capsys.readouterr()
    try:
        rc = cli.main([str(a) for a in args])
    except SystemExit as exc:
        rc = exc.code
    out, err = capsys.readouterr()
    return rc, out, err


def refused(capsys, *args, match=""):
    rc, _, err = run(capsys, *args)
    lines = [line for line in err.splitlines() if line.strip()]
    assert rc == 2 and len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in err, err
    assert match.lower() in lines[0].lower(), lines[0]


# --- textures ------------------------------------------------------------------------------------


def test_textures_in_renderer_conventions(res, tmp_path):
    paths = textures.export_textures(res, tmp_path)
    assert [p.name for p in paths] == [f"{k}.exr" for k in textures.TEXTURES]
    assert "glossiness" not in textures.TEXTURES and {"sigma", "gamma", "normal_tangent", "alpha_ggx"} <= set(textures.TEXTURES)
    get = lambda stem: read_photo(tmp_path / f"{stem}.exr")
    np.testing.assert_allclose(get("diffuse"), res.a_d.values, rtol=1e-6)
    np.testing.assert_allclose(get("specular"), res.a_s.values, rtol=1e-6)
    np.testing.assert_allclose(get("sigma")[..., 0], res.sigma.values, rtol=1e-6)
    np.testing.assert_allclose(get("gamma")[..., 0], res.gamma.values, rtol=1e-6)
    np.testing.assert_allclose(get("alpha_beckmann")[..., 0], math.sqrt(2) * res.sigma.values, rtol=1e-6)
    np.testing.assert_allclose(get("normal"), res.normal.values, rtol=1e-6, atol=1e-7)
    nt = get("normal_tangent")
    np.testing.assert_allclose(2 * nt - 1, res.normal.values, atol=1e-6)
    assert nt.min() >= 0 and nt.max() <= 1 and np.all(nt[..., 2] > 0.5)
    # OpenGL convention: G > 0.5 where the normal leans up the image (+y, towards row 0)
    np.testing.assert_array_equal(nt[..., 1] > 0.5, res.normal.values[..., 1] > 0)
    np.testing.assert_array_equal(get("valid")[..., 0], 1.0)
    size_m = 1.2 * Setup.from_dict(res.attrs["setup"]).meters_per_unit
    assert textures.sample_size_units(res) == pytest.approx(1.2, rel=1e-6)
    for stem in textures.TEXTURES:
        h = OpenEXR.File(str(tmp_path / f"{stem}.exr"), header_only=True).header()
        assert h["sampleSizeMeters"] == pytest.approx(size_m, rel=1e-6)
        assert h["xDensity"] == pytest.approx(N / (size_m / 0.0254), rel=1e-6)
        assert ("chromaticities" in h) == (stem in ("diffuse", "specular"))
    chroma = OpenEXR.File(str(tmp_path / "diffuse.exr"), header_only=True).header()["chromaticities"]
    np.testing.assert_allclose(chroma, (0.64, 0.33, 0.30, 0.60, 0.15, 0.06, 0.3127, 0.3290), atol=1e-6)


def test_ggx_alpha_is_the_least_squares_fit_of_the_two_gaussian_lobe():
    """alpha_ggx / sigma against an independent fit (scipy quad and a bounded scalar search) at a
    few kurtoses; alpha scales with sigma; the fit's relative L2 error as the docs state it."""
    from scipy.integrate import quad
    from scipy.optimize import minimize_scalar

    for gamma in (1.0, 1.5, 3.0):
        mix = lambda r: textures._mixture(r, gamma)
        f = lambda r, a: 2 * np.pi * r * (textures._ggx(r, a) - mix(r)) ** 2
        cost = lambda a: quad(f, 0, 4, args=(a,), limit=400, points=(0.1, 0.5, 1, 2))[0] + quad(f, 4, np.inf, args=(a,), limit=400)[0]
        a_ref = minimize_scalar(cost, bounds=(0.05, 3), method="bounded", options={"xatol": 1e-7}).x
        assert textures.ggx_ratio(gamma) == pytest.approx(a_ref, rel=2e-3), gamma
    assert textures.ggx_alpha(0.02, 2.0) == pytest.approx(0.02 * textures.ggx_ratio(2.0), rel=1e-12)
    np.testing.assert_allclose(textures.ggx_fit_error([1.0, 1.5, 2.0, 4.0]), [0.209, 0.070, 0.137, 0.319], atol=0.003)
    assert np.all(np.diff(textures.ggx_ratio(np.geomspace(1, 200, 50))) < 0)
    with pytest.raises(ValueError):
        textures.ggx_ratio(0.5)


# --- Mitsuba -------------------------------------------------------------------------------------


def test_mitsuba_scene_renders_what_the_project_renderer_does(res, work, tmp_path):
    """The exported scene (rectified camera at a new view's E, the rotated90 view's screen and a
    disk of the simulator's, nearest texture lookups, uniform emission) rendered by Mitsuba at
    256 spp against paper_repro.render's rendering of the same maps (its microfacet lobe, Mitsuba's Beckmann
    form; each pixel the mean of 4 x 4 points): >= 35 dB in each Fresnel mode (the residual is
    mostly Mitsuba's noise: 49 dB at 1024 spp for PYNCHON, README.md)."""
    view = view_setups(Setup.from_dict(res.attrs["setup"]))["rotated90"]
    for fresnel in mitsuba.FRESNEL_MODES:
        out = mitsuba.round_trip(res, tmp_path / fresnel, view=view, light=LIGHTS[1], fresnel=fresnel, spp=256)
        print(f"Mitsuba vs paper_repro.render, rotated90, light 1, fresnel {fresnel}: {out['psnr_db']:.2f} dB")
        assert out["psnr_db"] >= 35.0, fresnel
        assert out["mitsuba"].shape == (N, N, 3)
    xml = (tmp_path / "none" / "scene.xml").read_text()
    for needle in ('<scene version="3.0.0">', 'type="blendbsdf"', 'type="normalmap"', 'value="beckmann"', 'type="disk"',
                   'name="principal_point_offset_x"', 'type="area"'):
        assert needle in xml, needle
    # orientation: a diffuse-only copy under the whole white screen, seen by Mitsuba and by paper_repro.render
    flat = res.assign(a_s=res.a_s * 0, a_s_observed=res.a_s_observed * 0)
    path = mitsuba.write_scene(flat, tmp_path / "flat", emission="flat", camera="rectified", spp=64, filter_type="nearest")
    m = mitsuba.render_scene(path)
    own = mitsuba.own_rendering(flat, None, np.ones((9, 16)), "none", emission="flat", supersample=2)
    assert psnr(m, own) > 35.0
    assert psnr(m[::-1], own) < psnr(m, own) - 10 and psnr(m[:, ::-1], own) < psnr(m, own) - 10


def test_mitsuba_scene_against_the_simulators_photo(res, work, tmp_path):
    """Against the relighting photo of a new view (rotated90, light 1), the monitor's profile
    baked, the screen's black level and the room light, Mitsuba sampled at the pixel centres (as
    the simulator's photos are): within 14 dB of paper_repro.render's own PSNR against the photo and above
    35 dB (measured at 16 x 16, 1024 spp: 42.8 against 51.4 dB; what limits it: README.md)."""
    cap = store.open_capture(work / "cap.zarr")
    out = mitsuba.photo_comparison(res, cap, tmp_path, "rotated90", 1, spp=1024)
    print(f"vs the photo: Mitsuba {out['psnr_mitsuba_db']:.2f} dB, paper_repro.render {out['psnr_own_db']:.2f} dB")
    assert out["psnr_mitsuba_db"] > 35.0 and out["psnr_mitsuba_db"] > out["psnr_own_db"] - 14.0


def test_mitsuba_fresnel_modes_and_arguments(res, tmp_path):
    assert mitsuba.RENDER_FRESNEL["dielectric"].ior == pytest.approx(1.6488, abs=1e-4)  # the index of the paper's F0 = 0.06
    # the dielectric mode's strength reproduces the observed one at the capture geometry
    path = mitsuba.write_scene(res, tmp_path, fresnel="dielectric")
    s2 = read_photo(tmp_path / "textures" / "specular_x2.exr")
    np.testing.assert_allclose(s2 / 2 * mitsuba.capture_fresnel(res)[..., None], res.a_s_observed.values, rtol=1e-5)
    a1, a2 = (read_photo(tmp_path / "textures" / f"alpha_{k}.exr")[..., 0] for k in (1, 2))
    s1, s2_ = textures.lobe_widths(res.sigma.values, res.gamma.values)
    np.testing.assert_allclose(a1, math.sqrt(2) * s1, rtol=1e-6)
    np.testing.assert_allclose(a2, math.sqrt(2) * s2_, rtol=1e-6)
    assert 'type="perspective"' in path.read_text() and 'id="screen"' in path.read_text()
    with pytest.raises(store.StoreError, match="overwrite"):
        mitsuba.write_scene(res, tmp_path)
    with pytest.raises(ValueError, match="within the screen"):
        mitsuba.write_scene(res, tmp_path / "x", light=(3.0, 0.0, 0.5))
    with pytest.raises(ValueError, match="fresnel"):
        mitsuba.write_scene(res, tmp_path / "x", fresnel="schlick")
    # a plastic's index: its Fresnel in the scene, the observed strength still met at the capture
    path = mitsuba.write_scene(res, tmp_path / "ior", ior=1.5)
    assert '<float name="eta" value="1.5"/>' in path.read_text()
    told = res.assign_attrs(settings={**res.attrs["settings"], "ior": 1.5})  # a fit told the index: the scene's default
    assert '<float name="eta" value="1.5"/>' in mitsuba.write_scene(told, tmp_path / "told").read_text()
    s15 = read_photo(tmp_path / "ior" / "textures" / "specular_x2.exr")
    np.testing.assert_allclose(s15 / 2 * mitsuba.capture_fresnel(res, 1.5)[..., None], res.a_s_observed.values, rtol=1e-5)
    assert np.all(s15[res.a_s_observed.values > 0] > s2[res.a_s_observed.values > 0])  # F_1.5 < F_1.6488 at the capture
    with pytest.raises(ValueError, match="dielectric"):
        mitsuba.write_scene(res, tmp_path / "y", fresnel="none", ior=1.5)
    # a fit told it is a metal: the capture's strength frozen, the mode nearest a metal's flat law
    metal = res.assign_attrs(settings={**res.attrs["settings"], "metal": True})
    assert mitsuba.scene_fresnel(metal) == "capture" and mitsuba.scene_fresnel(res) == "dielectric"
    assert "Fresnel: capture" in mitsuba.write_scene(metal, tmp_path / "metal").read_text()
    np.testing.assert_allclose(read_photo(tmp_path / "metal" / "textures" / "specular_x2.exr") / 2, res.a_s_observed.values, rtol=1e-5)


def test_a_ggx_fit_exports_ggx_lobes(res, tmp_path):
    """A result fitted with the GGX lobe (its settings say so): the Mitsuba scene's lobes are
    ``ggx`` of the same alphas sqrt(2) sigma_l, ``alpha_ggx.exr`` is their geometric mean, and the
    scene rendered by Mitsuba matches paper_repro.render's GGX lobe (>= 35 dB at 256 spp; measured 45.8)."""
    ggx = res.copy()
    ggx.attrs = {**res.attrs, "settings": {**res.attrs.get("settings", {}), "lobe": "ggx"}}
    text = mitsuba.write_scene(ggx, tmp_path / "scene").read_text()
    assert 'value="ggx"' in text and 'value="beckmann"' not in text
    s1, s2 = textures.lobe_widths(res.sigma.values, res.gamma.values)
    a1 = read_photo(tmp_path / "scene" / "textures" / "alpha_1.exr")[..., 0]
    np.testing.assert_allclose(a1, math.sqrt(2) * s1, rtol=1e-6)
    textures.export_textures(ggx, tmp_path / "tex")
    np.testing.assert_allclose(read_photo(tmp_path / "tex" / "alpha_ggx.exr")[..., 0], np.sqrt(2 * s1 * s2), rtol=1e-6)
    view = view_setups(Setup.from_dict(res.attrs["setup"]))["rotated90"]
    out = mitsuba.round_trip(ggx, tmp_path / "trip", view=view, light=LIGHTS[1], spp=256)
    print(f"Mitsuba's ggx lobes vs paper_repro.render's, rotated90, light 1: {out['psnr_db']:.2f} dB")
    assert out["psnr_db"] >= 35.0


# --- glTF ----------------------------------------------------------------------------------------


def test_gltf_material_is_valid_gltf_2(res, tmp_path):
    from PIL import Image

    path = gltf.write_gltf(res, tmp_path)
    assert gltf.validate(path) == []
    doc = json.loads(path.read_text())
    assert doc["asset"]["version"] == "2.0"
    prim = doc["meshes"][0]["primitives"][0]
    assert set(prim["attributes"]) == {"POSITION", "NORMAL", "TANGENT", "TEXCOORD_0"}
    buf = (tmp_path / doc["buffers"][0]["uri"]).read_bytes()
    assert len(buf) == doc["buffers"][0]["byteLength"]
    for acc in doc["accessors"]:
        view = doc["bufferViews"][acc["bufferView"]]
        size = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}[acc["type"]] * (4 if acc["componentType"] == 5126 else 2)
        assert acc.get("byteOffset", 0) + acc["count"] * size <= view["byteLength"]
        assert view["byteOffset"] + view["byteLength"] <= len(buf)
    pos = gltf._read_accessor(doc, prim["attributes"]["POSITION"], [buf])
    side = textures.sample_size_m(res)
    assert np.ptp(pos[:, 0]) == pytest.approx(side, rel=1e-6) and np.ptp(pos[:, 2]) == pytest.approx(side, rel=1e-6) and np.all(pos[:, 1] == 0)
    uv = gltf._read_accessor(doc, prim["attributes"]["TEXCOORD_0"], [buf])
    # the image's first pixel (uv 0, 0) is the sample's -x, +y corner: glTF (-side/2, 0, -side/2)
    np.testing.assert_allclose(pos[np.argmin(uv.sum(1))], [-side / 2, 0, -side / 2], rtol=1e-6)
    mat = doc["materials"][0]
    refs = [mat["pbrMetallicRoughness"]["baseColorTexture"], mat["pbrMetallicRoughness"]["metallicRoughnessTexture"], mat["normalTexture"],
            mat["extensions"]["KHR_materials_specular"]["specularColorTexture"]]
    for ref in refs:
        image = doc["images"][doc["textures"][ref["index"]]["source"]]
        assert Image.open(tmp_path / image["uri"]).size == (N, N)
    assert set(mat["extensions"]) <= set(doc["extensionsUsed"]) and mat["pbrMetallicRoughness"]["metallicFactor"] == 0
    normal = np.asarray(Image.open(tmp_path / doc["images"][doc["textures"][mat["normalTexture"]["index"]]["source"]]["uri"])) / 255
    np.testing.assert_allclose(normal, textures.tangent_normal(res.normal.values), atol=0.5 / 255 + 1e-6)
    spec = mat["extensions"]["KHR_materials_specular"]
    f0 = 0.06 * np.asarray(spec["specularColorFactor"]) * _srgb_decode(np.asarray(Image.open(tmp_path / "textures" / "specular_color.png")) / 255)
    np.testing.assert_allclose(f0, res.a_s.values, atol=0.01 * res.a_s.values.max() + 1e-4)
    # the validator catches what would break a loader
    broken = json.loads(path.read_text())
    broken["accessors"][0]["count"] = 40
    broken["materials"][0]["normalTexture"]["index"] = 9
    broken["asset"]["version"] = "1.0"
    broken["extensionsUsed"] = []
    (tmp_path / "broken.gltf").write_text(json.dumps(broken))
    problems = " ".join(gltf.validate(tmp_path / "broken.gltf"))
    for needle in ("asset.version", "runs past", "normalTexture", "extensionsUsed"):
        assert needle in problems, needle


def _srgb_decode(v):
    return np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4)


# --- the command line ----------------------------------------------------------------------------


def test_cli_export_formats(work, tmp_path, capsys):
    r = work / "res.zarr"
    assert run(capsys, "export", r, "--out", tmp_path / "exr")[0] == 0
    assert (tmp_path / "exr" / "normal_tangent.exr").exists() and not (tmp_path / "exr" / "glossiness.exr").exists()
    rc, out, _ = run(capsys, "export", r, "--out", tmp_path / "mit", "--format", "mitsuba", "--disk", -1.3, 0.5, 0.5, "--black-level", 0.002,
                     "--rectified", "--spp", 16, "--fresnel", "capture")
    assert rc == 0 and "scene.xml" in out
    assert mitsuba.render_scene(tmp_path / "mit" / "scene.xml").shape == (N, N, 3)
    assert run(capsys, "export", r, "--out", tmp_path / "gl", "--format", "gltf")[0] == 0
    assert gltf.validate(tmp_path / "gl" / "sample.gltf") == []
    refused(capsys, "export", r, "--out", tmp_path / "gl", "--format", "gltf", match="--overwrite")
    assert run(capsys, "export", r, "--out", tmp_path / "gl", "--format", "gltf", "--overwrite")[0] == 0
    refused(capsys, "export", r, "--out", tmp_path / "x", "--spp", 4, match="only apply to --format mitsuba")
    refused(capsys, "export", r, "--out", tmp_path / "x", "--format", "mitsuba", "--disk", 3, 0, 1, match="within the screen")
    refused(capsys, "export", r, "--out", tmp_path / "x", "--format", "mitsuba", "--camera", 0, 0, -1, match="above the sample plane")
    refused(capsys, "export", r, "--out", tmp_path / "x", "--format", "mitsuba", "--spp", 0, match="--spp")
    refused(capsys, "export", r, "--out", tmp_path / "x", "--format", "mitsuba", "--fresnel", "none", "--ior", 1.5, match="dielectric")
    refused(capsys, "export", r, "--out", tmp_path / "x", "--format", "mitsuba", "--ior", 0.5, match="index of refraction")
    refused(capsys, "export", r, "--out", tmp_path / "x", "--ior", 1.5, match="only apply to --format mitsuba")
    refused(capsys, "export", r, "--out", tmp_path / "x", "--format", "mitsuba", "--black-level", 0.01, match="--disk")
    refused(capsys, "export", r, "--out", r / "inside", "--format", "gltf", match="input")


def test_cli_relight_and_its_psnr(work, res, tmp_path, capsys):
    cap = store.open_capture(work / "cap.zarr")
    grazing = np.asarray(cap.attrs["views"]["grazing"]["E"])
    write_exr(tmp_path / "photo.exr", cap.relight.values[3, 1])
    args = ["relight", work / "res.zarr", "--disk", *LIGHTS[1], "--camera", *grazing, "--black-level", 0.002, "--ambient", 0.002,
            "--out", tmp_path / "r.exr", "--compare", tmp_path / "photo.exr"]
    rc, out, _ = run(capsys, *args)
    assert rc == 0, out
    db = float(out.split("PSNR against")[1].split(":")[1].split("dB")[0])
    own = evaluate.relight_renderings(res, cap)[3, 1]  # the same rendering, as evaluate makes it
    assert db == pytest.approx(psnr(own, cap.relight.values[3, 1]), abs=0.02)
    np.testing.assert_allclose(read_photo(tmp_path / "r.exr"), own, rtol=2e-4, atol=1e-6)
    for mode in ("none", "capture"):
        assert run(capsys, *args[:-4], "--out", tmp_path / f"{mode}.exr", "--fresnel", mode)[0] == 0
    assert run(capsys, *args[:-4], "--out", tmp_path / "d.exr", "--fresnel", "dielectric", "--ior", 1.5)[0] == 0
    np.testing.assert_allclose(read_photo(tmp_path / "d.exr"), evaluate.relight_result(res, Disk(*LIGHTS[1]), grazing, "dielectric", None, 0.002, 0.002,
                                                                                      1.5), rtol=2e-4, atol=1e-6)
    refused(capsys, *args[:-4], "--out", tmp_path / "s.exr", "--ior", 1.5, match="dielectric")
    told = res.assign_attrs(settings={**res.attrs["settings"], "ior": 1.5})  # a fit told the index: its relighting's default
    for fresnel in ("dielectric", None):
        np.testing.assert_allclose(evaluate.relight_result(told, Disk(*LIGHTS[1]), grazing, fresnel, None, 0.002, 0.002),
                                   read_photo(tmp_path / "d.exr"), rtol=2e-4, atol=1e-6)
    metal = res.assign_attrs(settings={**res.attrs["settings"], "metal": True})  # a fit told it is a metal: the conductor's
    assert evaluate.fit_fresnel(metal) == "conductor" and evaluate.fit_fresnel(res) == "schlick"
    np.testing.assert_allclose(evaluate.relight_result(metal, Disk(*LIGHTS[1]), grazing, None, None, 0.002, 0.002),
                               evaluate.relight_result(res, Disk(*LIGHTS[1]), grazing, "conductor", None, 0.002, 0.002), rtol=1e-6)
    refused(capsys, *args[:-4], "--out", tmp_path / "s.exr", "--fresnel", "dielectric", "--ior", 0.5, match="index of refraction")
    refused(capsys, *args, match="--overwrite")
    assert run(capsys, *args, "--overwrite")[0] == 0
    refused(capsys, *args[:-4], "--out", tmp_path / "photo.exr", "--overwrite", match="not a rendering")
    refused(capsys, *args[:-4], "--out", tmp_path / "r.png", match="IMG.exr")
    write_exr(tmp_path / "small.exr", np.zeros((8, 8, 3)))
    refused(capsys, *args[:-4], "--out", tmp_path / "s.exr", "--compare", tmp_path / "small.exr", match="resolution")
    refused(capsys, *args[:-4], "--out", tmp_path / "s.exr", "--compare", tmp_path / "missing.exr", match="no such photo")
    refused(capsys, "relight", work / "res.zarr", "--disk", 0, 0, -1, "--out", tmp_path / "s.exr", match="radius")
    refused(capsys, "relight", work / "res.zarr", "--disk", 0, 0, 1, "--camera", 0, 0, 0, "--out", tmp_path / "s.exr", match="above")


def test_every_argument_has_help():
    parser = cli._parser()
    subs = [a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction"][0]
    for name, p in subs.choices.items():
        for action in p._actions:
            if action.__class__.__name__ in ("_HelpAction", "_SubParsersAction"):
                continue
            assert action.help, f"{name} {action.dest}"


# --- a cluster -----------------------------------------------------------------------------------


def test_per_pixel_stage_on_a_dask_cluster(work, tmp_path, capsys):
    """fit.reconstruct with a dask.distributed client of a LocalCluster (two worker processes of
    one thread each: two threads fitting at once in one process hang in JAX on this CPU) gives
    the threaded default's maps; ``fit --scheduler`` connects to it; a bad address is one error."""
    import jax
    from distributed import Client, LocalCluster

    cap = store.open_capture(work / "cap.zarr")
    cfg = fit.FitConfig(stages=(), high_res=(N, 1), chunk=4 * N, refit_fraction=None, lobe_fraction=None, refit_cost=None,
                        flat_restarts=False, neighbour_restarts=False)  # four bands of four rows
    threaded = fit.reconstruct(cap, EMISSION, cfg, progress=False)
    x64 = bool(jax.config.jax_enable_x64)
    # the workers take this process's x64 setting (tests/conftest.py) from their environment, as does one their nanny restarts
    env = {"JAX_ENABLE_X64": "1" if x64 else "0"}
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, env=env) as cluster, Client(cluster) as client:
        assert set(client.run(lambda: bool(jax.config.jax_enable_x64)).values()) == {x64}
        distributed = fit.reconstruct(cap, EMISSION, cfg, progress=False, client=client)
        for k in ("theta", "a_d", "a_s", "sigma", "gamma", "normal"):
            np.testing.assert_allclose(distributed[k].values, threaded[k].values, rtol=1e-6, atol=1e-7, err_msg=k)
        mon = tmp_path / "monitor.json"
        from paper_repro import calibration

        calibration.save_emission(EMISSION, mon, setup=cap.attrs["setup"])
        rc, out, err = run(capsys, "fit", work / "cap.zarr", "--monitor", mon, "--out", tmp_path / "r.zarr", "--per-pixel-size", N,
                           "--basic-restarts", "--quiet", "--scheduler", cluster.scheduler_address)
        assert rc == 0, err
        assert results.open_result(tmp_path / "r.zarr").sizes["y"] == N
    refused(capsys, "fit", work / "cap.zarr", "--monitor", mon, "--out", tmp_path / "r2.zarr", "--scheduler", "localhost", match="scheduler")
    shutil.rmtree(tmp_path / "r.zarr")


def test_uncertainty_maps_are_exported_where_the_result_holds_them(res, tmp_path):
    from paper_repro.capture.photo_io import read_photo
    from paper_repro.export import textures

    rng = np.random.default_rng(3)
    like = lambda k: res.a_d if k in ("a_d_std", "a_s_std", "a_d_a_s_corr") else res.sigma  # per channel or per pixel
    with_unc = res.assign({k: (like(k).dims, rng.uniform(0, 1, like(k).shape).astype(np.float32)) for k in textures.UNCERTAINTY_TEXTURES})
    paths = textures.export_textures(with_unc, tmp_path / "tex")
    assert {p.stem for p in paths} == set(textures.TEXTURES) | set(textures.UNCERTAINTY_TEXTURES)
    np.testing.assert_allclose(read_photo(tmp_path / "tex" / "a_d_std.exr"), with_unc.a_d_std.values, rtol=1e-6)
    np.testing.assert_allclose(read_photo(tmp_path / "tex" / "normal_std_deg.exr")[..., 0], with_unc.normal_std_deg.values, rtol=1e-6)
    assert {p.stem for p in textures.export_textures(res, tmp_path / "plain")} == set(textures.TEXTURES)
