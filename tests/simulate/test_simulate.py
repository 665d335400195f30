"""The capture simulator (paper_repro.simulate): physics sanity, quadrature convergence,
independence from the analytic model, samples, stores and the command line."""

import ast
import subprocess
import sys
from pathlib import Path

import jax.numpy as jnp
import numpy as np
import pytest

from paper_repro.capture import store
from paper_repro.capture import patterns
from paper_repro.capture.setup import desktop
from paper_repro.simulate import brdf, capture, display, render, samples
from paper_repro.simulate.camera import Camera

ROOT = Path(__file__).resolve().parents[2]


def test_simulator_does_not_import_the_analytic_model():
    """The simulator must never call the analytic model (docs/conventions.md): it shares only the
    capture's definition (:mod:`paper_repro.capture.setup`, :mod:`paper_repro.capture.patterns`),
    and no module of ``paper_repro.model`` is imported or loaded with it."""
    offenders = []
    for f in (ROOT / "paper_repro" / "simulate").rglob("*.py"):
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module is not None and "model" in node.module.split("."):
                offenders.append(f"{f.name}: {node.module}")
            elif isinstance(node, (ast.Import, ast.ImportFrom)) and any(
                    a.name in ("model", "paper_repro.model") for a in node.names) and (node.module or "") in ("", "paper_repro"):
                offenders.append(f"{f.name}: the model package")
    assert offenders == []
    assert len(list((ROOT / "paper_repro" / "simulate").glob("*.py"))) >= 6
    code = ("import sys, paper_repro.simulate.capture, paper_repro.simulate.calibration_photo; "
            "print(*sorted(m for m in sys.modules if m.startswith('paper_repro.model')))")
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert loaded == [], loaded


def test_the_simulators_smith_shadowing_is_walters():
    """The simulator's own Smith G1 (Walter et al. 2007, Eq. 27) is the one the fit's microfacet lobe uses."""
    from paper_repro.model import microfacet

    cos = np.linspace(0.01, 1.0, 200)
    for m in (0.01, 0.1, 0.5):
        np.testing.assert_array_equal(np.asarray(brdf.smith_g1(cos, m)), np.asarray(microfacet.smith_g1(cos, m)))


def test_beckmann_is_normalised_and_matches_the_half_vector_gaussian():
    """int D(h) (n.h) dw_h = 1; and in y = tan(theta_h) it is N(y; 0, sigma^2) for m = sqrt(2) sigma."""
    sigma = 0.05
    t = np.linspace(0, 0.4, 4001)  # theta_h
    h = np.stack([np.sin(t), np.zeros_like(t), np.cos(t)], -1)
    D = np.asarray(brdf.beckmann(h, np.sqrt(2) * sigma, np.sqrt(2) * sigma))
    total = np.sum(D * np.cos(t) * np.sin(t)) * (t[1] - t[0]) * 2 * np.pi
    assert total == pytest.approx(1.0, rel=1e-3)
    y = np.tan(t)
    np.testing.assert_allclose(D * np.cos(t) ** 4, np.exp(-0.5 * y**2 / sigma**2) / (2 * np.pi * sigma**2), rtol=1e-4)


def test_binary_frames_make_the_display_linear():
    disp = display.desktop_display()
    levels = np.arange(256)
    shown = disp.shown(levels)
    assert shown[0] == pytest.approx(disp.black_level)
    assert shown[-1] == pytest.approx(1.0)
    # linear in the 8-bit level up to the frame quantisation, whatever the gamma
    lin = disp.black_level + (1 - disp.black_level) * levels / 255
    assert np.max(np.abs(shown - lin)) <= 1 / disp.n_frames


def test_emission_profile_is_not_gaussian():
    """The panel's profile differs from any Gaussian (the model's assumption, Sec. 4.2)."""
    disp = display.desktop_display()
    u = np.linspace(0, 3, 50)
    e = np.asarray(disp.emission(u, np.full_like(u, disp.m_y)))
    # fit log e by a parabola in u (a Gaussian): the residual is far from zero
    coef = np.polyfit(u**2, np.log(e), 1)
    assert np.max(np.abs(np.polyval(coef, u**2) - np.log(e))) > 0.1
    lap = display.laptop_display()
    assert float(lap.emission(0.0, lap.m_y + 0.5)) < float(lap.emission(0.0, lap.m_y - 0.5))  # asymmetric


@pytest.fixture(scope="module")
def convergence_case():
    st = desktop()
    disp = display.desktop_display()
    freqs = tuple(map(tuple, patterns.capture_frequencies()[1:].tolist()))
    photos = render.PhotoSet(freqs, (render.Extra("window"), render.Extra("black")))
    sig = np.array([0.004, 0.01, 0.03, 0.1, 0.3])
    P = len(sig)
    rng = np.random.default_rng(3)
    # mirror points well inside the screen: a lobe cut by the screen's edge (where the window is
    # down to 0.7%) converges at first order only
    n = np.c_[rng.normal(0, 0.03, (P, 2)), np.ones(P)]
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    surf = render.Surface(np.full((P, 3), 0.3), np.full((P, 3), 0.8), sig, np.full(P, 1.8), n, np.ones(P), np.zeros(P), np.full((P, 8), -np.pi / 2))
    pts = np.c_[rng.uniform(-0.3, 0.3, (P, 2)), np.zeros(P)]
    q = render.Quadrature()
    a = render.render(surf, pts, st, disp, photos, q, chunk=8)
    b = render.render(surf, pts, st, disp, photos, q.refined(), chunk=8)
    return a, b, len(freqs)


def _spectra(ph, F):
    z = ph[:, : 4 * F].reshape(len(ph), F, 4, 3)
    return (z[:, :, 1] - z[:, :, 3]) - 1j * (z[:, :, 0] - z[:, :, 2])


def test_quadrature_converged_down_to_sigma_0_004(convergence_case):
    """Refining every grid (twice as fine, wider) changes the measured spectra, every phase photo
    (relative to the DC) and the window photo by < 0.1% (measured 2.6e-4, 7.8e-4, 1e-5), for glossiness from 0.004 (Blinn exponent
    60 000) to 0.3."""
    a, b, F = convergence_case
    dc = np.abs(b[:, 4 * F] - b[:, 4 * F + 1])
    assert np.max(np.abs(_spectra(a, F) - _spectra(b, F)) / dc[:, None]) < 1e-3
    assert np.max(np.abs(a[:, 4 * F] - b[:, 4 * F]) / b[:, 4 * F]) < 1e-3
    # single phase photos carry the rectified patterns' kinks (harmonics 2w, 4w, ...; they cancel
    # in the combinations above): measured 7.8e-4 with the band-limited local patterns
    assert np.max(np.abs(a[:, : 4 * F] - b[:, : 4 * F]) / dc[:, None]) < 1e-3


def test_mirror_like_point_sees_the_screen_at_its_mirror_point():
    """A near-mirror (sigma = 0.004) under the window photo reflects about a_s times the
    displayed radiance at its mirror point (the narrow lobe hardly blurs it)."""
    st = desktop()
    disp = display.desktop_display()
    photos = render.PhotoSet((), (render.Extra("white"),))
    surf = render.Surface(np.zeros((1, 3)), np.ones((1, 3)), np.array([0.004]), np.array([1.01]), np.array([[0, 0, 1.0]]), np.ones(1), np.zeros(1), np.full((1, 8), -np.pi / 2))
    L = render.render(surf, np.zeros((1, 3)), st, disp, photos)[0, 0, 0]
    d = np.linalg.norm(st.t)
    # full white at the screen centre seen along the screen normal, times Fresnel/F0 at 45 deg
    expect = float(disp.emission(0.0, 0.0)) * float(brdf.schlick(np.cos(np.pi / 4)) / brdf.F0)
    assert L == pytest.approx(expect, rel=0.02)
    assert d > 0


@pytest.mark.parametrize("name", sorted(samples.GENERATORS))
def test_samples_are_seeded_and_plausible(name):
    a, b = samples.make(name, 24, seed=5), samples.make(name, 24, seed=5)
    np.testing.assert_array_equal(a.a_d, b.a_d)
    np.testing.assert_array_equal(a.height, b.height)
    assert a.a_d.shape == (24, 24, 3) and a.sigma.shape == (24, 24)
    assert np.all((a.a_d >= 0) & (a.a_d <= 1)) and np.all(a.a_s >= 0)
    assert np.all(a.sigma >= 0.002) and np.all(a.gamma >= 1)


def test_sample_features():
    assert samples.make("crumpled", 64).sigma.min() == pytest.approx(0.004)
    assert samples.make("bluebook", 16).setup == "laptop"
    assert samples.make("brushed", 16).aniso.max() > 1
    assert samples.make("towel", 16).shadowed
    with pytest.raises(ValueError, match="unknown sample"):
        samples.make("velvet", 16)


def test_horizon_map_shadows_a_wall():
    h = np.zeros((16, 16))
    h[:, 10:] = 1.0  # a wall to the east (+x) of column 9
    hz = samples.horizon_map(h, pitch=0.1, n_azimuth=4)
    assert hz[8, 9, 0] > np.radians(80)  # looking east from the foot of the wall
    assert hz[8, 9, 2] == pytest.approx(0.0, abs=1e-9)  # west: flat


@pytest.fixture(scope="module")
def small_capture():
    return capture.simulate("mix", 12, seed=2, progress=False)


def test_capture_store_validates_and_round_trips(small_capture, tmp_path):
    ds = small_capture
    assert store.validate_capture(ds) == []
    assert ds.sizes["photo"] == 4 * (32 + 8) + 2  # 130 capture photos + 32 held-out phase photos
    assert int((ds.held_out == 0).sum()) == 33
    path = store.write(ds, tmp_path / "mix.zarr")
    back = store.open_capture(path)
    np.testing.assert_array_equal(back.photos.values, ds.photos.values)
    assert back.attrs["setup"]["aspect"] == pytest.approx(16 / 9)
    with pytest.raises(store.StoreError, match="exists"):
        store.write(ds, path)
    store.write(ds.assign_attrs(seed=99), path, overwrite=True)
    assert store.open_capture(path).attrs["seed"] == 99
    assert not any(p.name.startswith(".") for p in tmp_path.iterdir())  # no temporaries left


def test_streamed_store_equals_the_in_memory_capture(small_capture, tmp_path):
    """simulate(out=...) writes band by band of rows into the store: the same photos and spectra
    (same seed) as the capture built in memory; an existing store is not overwritten."""
    path = tmp_path / "mix.zarr"
    back = capture.simulate("mix", 12, seed=2, progress=False, out=path)
    for v in ("photos", "spectrum", "clipped", "relight", "calibration", "a_d"):
        np.testing.assert_array_equal(back[v].values, small_capture[v].values)
    with pytest.raises(store.StoreError, match="exists"):
        capture.simulate("mix", 12, seed=2, progress=False, out=path)


def test_phase_sums_equal_the_node_by_node_sums():
    """The local grids' phase photos by factored exponentials and one matrix product
    (:func:`render._phase_sums`) equal the direct sums over the nodes: the exact rectified phases
    where the grid resolves all ``n_max`` harmonics, the Fourier series cut after the resolved
    harmonics elsewhere (both cases occur here)."""
    photos = capture.photo_set(True)
    om = np.array(photos.frequencies, float)
    B, n, radius, n_max = 6, 19, 4.5, 12
    rng = np.random.default_rng(4)
    s = np.geomspace(0.002, 0.2, B)
    rot = lambda a: np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    A = np.stack([rot(a) @ np.diag([si, 0.6 * si]) for a, si in zip(rng.uniform(0, np.pi, B), s)])
    xs = rng.uniform(-1, 1, (B, 2))
    u = np.linspace(-radius, radius, n)
    U = np.stack(np.meshgrid(u, u), -1).reshape(-1, 2)  # rows: u_2, columns: u_1
    g = np.exp(-0.5 * np.sum(U**2, -1)) * rng.uniform(0.5, 1.5, (B, n * n))
    got = np.asarray(render._phase_sums(jnp.asarray(g.reshape(B, n, n), jnp.float32), jnp.asarray(xs, jnp.float32),
                                        jnp.asarray(A, jnp.float32), photos, radius, n_max))
    harm = np.asarray(render._resolved_harmonics(jnp.asarray(np.einsum("bij,fi->bfj", A, om)), radius, n, n_max))
    assert (harm == n_max).any() and (harm < n_max).any()
    th = (xs[:, None, :] + U @ np.swapaxes(A, 1, 2)) @ om.T  # (B, N, F)
    exact = np.maximum(np.stack([np.sin(th), np.cos(th), -np.sin(th), -np.cos(th)], -1), 0)
    k = np.arange(4)
    series = 1 / np.pi + 0.5 * np.sin(th[..., None] + k * np.pi / 2)
    for m in range(1, n_max + 1):
        on = (harm >= m)[:, None, :, None]
        series -= on * 2 / np.pi * (-1.0) ** (m * k) * np.cos(2 * m * th)[..., None] / (4 * m * m - 1)
    phases = np.where((harm == n_max)[:, None, :, None], exact, series)
    expect = np.einsum("bn,bnfk->bfk", g, phases)
    np.testing.assert_allclose(got, expect, atol=2e-5 * g.sum(-1).max())


def test_capture_physics(small_capture):
    ds = small_capture
    photos = ds.photos.values
    assert photos.min() >= 0 and photos.max() <= 1
    win, black = photos[ds.photo_kind.values == 1][0], photos[ds.photo_kind.values == 2][0]
    assert np.all(win.mean() > 5 * black.mean())
    # the spectrum is what the phase photos combine to (Sec. 4.3)
    k = np.flatnonzero((ds.omega_x.values == 3) & (ds.omega_y.values == 0))
    z = ds.photos.values[k]
    j = int(np.flatnonzero((ds.freq_x.values == 3) & (ds.freq_y.values == 0))[0])
    np.testing.assert_allclose(ds.spectrum.values[j, ..., 0], z[1] - z[3], atol=1e-6)
    np.testing.assert_allclose(ds.spectrum.values[j, ..., 1], -(z[0] - z[2]), atol=1e-6)
    # the tape (sharp, a_s = 0.9) reflects much more of the window than the paper does
    tape = ds.sigma.values < 0.01
    assert win[tape].mean() > 1.5 * win[~tape & (ds.a_s.values[..., 0] < 0.05)].mean()


def test_camera_bins_photosites_to_the_data_resolution():
    """A capture below the camera's 1024 photosites across averages (1024 / N)^2 photosites per
    data pixel: the mean is kept, the noise drops by 1024 / N; None keeps one photosite per pixel."""
    assert Camera().at_size(256).binning == 4.0 and Camera().at_size(2048).binning == 1.0
    assert Camera(photosites_across=None).at_size(32).binning == 1.0
    value = 0.02  # a dark diffuse pixel, in photo units
    for size, expect in ((1024, 1.0), (256, 4.0)):
        cam = Camera().at_size(size)
        shots = cam.expose(np.full(200_000, value * cam.full_scale, np.float32), np.random.default_rng(size))
        assert abs(shots.mean() - value) < 1e-5
        np.testing.assert_allclose(shots.std(), cam.noise_std(value), rtol=0.02)
        np.testing.assert_allclose(cam.noise_std(value) * expect, Camera().noise_std(value), rtol=0.01)
    assert Camera().at_size(256).expose(np.float32([2.0]), np.random.default_rng(0))[0] == 1.0  # saturated


def test_invalid_store_is_reported(small_capture, tmp_path):
    bad = small_capture.drop_vars("spectrum")
    bad.to_zarr(tmp_path / "bad.zarr", zarr_format=3, consolidated=False)
    with pytest.raises(store.StoreError, match="missing variable 'spectrum'"):
        store.open_capture(tmp_path / "bad.zarr")
    with pytest.raises(store.StoreError, match="no store"):
        store.open_capture(tmp_path / "none.zarr")


def test_import_round_trip(small_capture, tmp_path):
    """simulate -> export the photos as EXR -> import: the same photos and spectra."""
    from paper_repro.capture import photo_io

    folder = photo_io.export_capture(small_capture, tmp_path / "photos")
    assert len(list(folder.glob("*.exr"))) == small_capture.sizes["photo"] + 1  # + calibration
    back = photo_io.import_capture(folder, folder / "geometry.yaml")
    assert store.validate_capture(back) == []
    np.testing.assert_array_equal(back.photos.values, small_capture.photos.values)
    np.testing.assert_allclose(back.spectrum.values, small_capture.spectrum.values, atol=1e-6)
    np.testing.assert_array_equal(back.clipped.values, small_capture.clipped.values)
    assert back.clipped.attrs == small_capture.clipped.attrs
    for c in ("freq_x", "freq_y", "held_out", "omega_x", "omega_y", "phase_k", "photo_kind"):
        np.testing.assert_array_equal(back[c].values, small_capture[c].values)
    np.testing.assert_allclose(back.x.values, small_capture.x.values, atol=1e-6)
    np.testing.assert_allclose(back.y.values, small_capture.y.values, atol=1e-6)
    assert back.attrs["setup"] == small_capture.attrs["setup"]
    assert back.attrs["photo_names"] == small_capture.attrs["photo_names"]


def test_import_reports_bad_photos(small_capture, tmp_path):
    from paper_repro.capture import photo_io

    def fresh(name):
        return photo_io.export_capture(small_capture, tmp_path / name)

    f = fresh("missing")
    (f / "w+040+000_k2.exr").unlink()
    with pytest.raises(photo_io.ImportError_, match=r"missing: w\+040\+000_k2"):
        photo_io.import_capture(f, f / "geometry.yaml")
    f = fresh("extra")
    photo_io.write_exr(f / "w+050+000_k0.exr", np.zeros((12, 12, 3)))
    with pytest.raises(photo_io.ImportError_, match=r"unexpected photo\(s\) w\+050\+000_k0"):
        photo_io.import_capture(f, f / "geometry.yaml")
    f = fresh("size")
    photo_io.write_exr(f / "window.exr", np.zeros((10, 12, 3)))
    with pytest.raises(photo_io.ImportError_, match="window.exr: 12 x 10 pixels"):
        photo_io.import_capture(f, f / "geometry.yaml")
    f = fresh("nan")
    img = np.full((12, 12, 3), 0.1, np.float32)
    img[3, 4, 1] = np.nan
    photo_io.write_exr(f / "black.exr", img)
    with pytest.raises(photo_io.ImportError_, match="black.exr: contains NaN"):
        photo_io.import_capture(f, f / "geometry.yaml")
    f = fresh("tiff8")
    import tifffile

    (f / "window.exr").unlink()
    tifffile.imwrite(f / "window.tif", np.zeros((12, 12, 3), np.uint8))
    with pytest.raises(photo_io.ImportError_, match="window.tif: 8-bit"):
        photo_io.import_capture(f, f / "geometry.yaml")
    f = fresh("gamma")
    (f / "geometry.yaml").write_text((f / "geometry.yaml").read_text().replace("encoding: linear", "encoding: srgb"))
    with pytest.raises(photo_io.ImportError_, match="must be linear"):
        photo_io.import_capture(f, f / "geometry.yaml")


def test_import_accepts_16_bit_tiff(small_capture, tmp_path):
    import tifffile

    from paper_repro.capture import photo_io

    f = photo_io.export_capture(small_capture, tmp_path / "tiff")
    img = small_capture.photos.values[-2]  # window
    (f / "window.exr").unlink()
    tifffile.imwrite(f / "window.tif", np.round(img * 65535).astype(np.uint16))
    back = photo_io.import_capture(f, f / "geometry.yaml")
    np.testing.assert_allclose(back.photos.values[-2], img, atol=1 / 65535)


def test_cli_simulate_import_and_verify(tmp_path, monkeypatch):
    from paper_repro import cli
    from paper_repro.capture import manifest

    out = tmp_path / "paper_8.zarr"
    assert cli.main(["simulate", "paper", "--size", "8", "--out", str(out), "--quiet"]) == 0
    assert cli.main(["simulate", "paper", "--size", "8", "--out", str(out), "--quiet"]) == 2  # no silent overwrite
    with pytest.raises(SystemExit):  # argparse rejects unknown samples
        cli.main(["simulate", "velvet", "--size", "8", "--out", str(tmp_path / "v.zarr")])
    assert cli.main(["export-photos", str(out), "--out", str(tmp_path / "ph")]) == 0
    assert cli.main(["import", str(tmp_path / "ph"), "--geometry", str(tmp_path / "ph" / "geometry.yaml"), "--out", str(tmp_path / "imp.zarr")]) == 0
    # a manifest entry with the right statistics verifies; a wrong one does not
    ds = store.open_capture(out)
    good = manifest.entry("paper", 8, 0, manifest.summarize(ds))
    bad = manifest.entry("paper", 8, 0, {**manifest.summarize(ds), "mean_dc": [0.0, 0.0, 0.0]})
    import yaml

    for e, n_problems in ((good, 0), (bad, 1)):
        (tmp_path / "m.yaml").write_text(yaml.safe_dump({"schema_version": 1, "datasets": [e]}))
        assert len(manifest.verify(tmp_path / "m.yaml", tmp_path)) == n_problems
    assert manifest.verify(tmp_path / "m.yaml", tmp_path, size=16) == [f"{tmp_path / 'm.yaml'} lists no datasets of size 16"]
