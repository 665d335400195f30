"""The reconstruction (Sec. 7, App. A, D, E; paper_repro.fit.reconstruction and .restarts): the
monitor calibration it starts from, the multi-resolution fit against the simulator's ground truth,
the restarts, resuming, result stores and the CLI."""

import json
import subprocess
import sys
from pathlib import Path

import jax.numpy as jnp
import numpy as np
import pytest

from paper_repro import calibration, evaluate, fit, model
from paper_repro.capture import readers, store
from paper_repro.export import textures
from paper_repro.fit import lm, results
from paper_repro.model.emission import MonitorEmission
from paper_repro.capture.setup import Setup

SMALL = fit.FitConfig(stages=((8, 12), (16, 3)), high_res=(32, 4))
"""The paper's scheme scaled down to a 32 x 32 capture (coupled 8 and 16, per pixel at 32)."""


@pytest.fixture(scope="module")
def captures(tmp_path_factory):
    from paper_repro.simulate.capture import simulate

    d = tmp_path_factory.mktemp("fit")
    return (simulate("paper", 16, progress=False, out=d / "paper_16.zarr"),
            simulate("pynchon", 32, progress=False, out=d / "pynchon_32.zarr"), d)


@pytest.fixture(scope="module")
def monitor(captures):
    paper, _, _ = captures
    return calibration.calibrate_monitor(paper, reference_albedo=0.8)


def test_monitor_calibration(monitor):
    """App. A on the white-paper capture: the scale recovers the camera's (1 / full scale = 0.667)
    and the Gaussian profile explains the data to a few percent (the simulated panel's profile
    is not Gaussian)."""
    emission, report = monitor
    assert emission.c_E == pytest.approx(1 / 1.5, rel=0.03)
    assert report["relative_rms_after"] < 0.5 * report["relative_rms_before"]
    assert report["relative_rms_after"] < 0.05


def test_reconstruction_against_ground_truth(captures, monitor, tmp_path):
    """The whole scheme on a 32 x 32 simulated PYNCHON capture (glossy, scratched, heavy tailed):
    measured normals median 0.0 / p95 < 1 degree, a_s 0.4%, log sigma 0.01, a_d 10%."""
    _, pyn, _ = captures
    emission, _ = monitor
    res = fit.reconstruct(pyn, emission, SMALL, out=tmp_path / "r.zarr", progress=False)
    m = evaluate.map_metrics({k: res[k].values for k in ("a_d", "a_s", "sigma", "normal")}, pyn)
    assert m["normal_median_deg"] < 1.5 and m["normal_p95_deg"] < 5.0
    assert m["a_s_median_rel"] < 0.05
    assert m["log_sigma_median_abs"] < 0.1
    assert m["a_d_median_rel"] < 0.3
    assert evaluate.held_out_error(res.theta.values, pyn, emission) < 0.05
    back = results.open_result(tmp_path / "r.zarr")
    assert back.attrs["stages"] == {"coupled": [[8, 12], [16, 3]], "per_pixel": [32, 4]}
    with pytest.raises(store.StoreError, match="exists"):
        fit.reconstruct(pyn, emission, SMALL, out=tmp_path / "r.zarr", progress=False)


def _started_pixels(captures, monitor):
    """PYNCHON 32's measurements, its true unknowns, the calibrated emission and the 16 pixels
    (every 64th from the 8th) that the restart tests start away from the truth."""
    _, pyn, _ = captures
    emission, _ = monitor
    return readers.measurements(pyn), evaluate.truth_theta(pyn), emission, np.arange(7, 1024, 64)


def test_restarts_catch_the_diffuse_for_tail_trade(captures, monitor):
    """PYNCHON at 256 ended 439 pixels at a_d = 2 (the bound), their lobe narrowed and its tail
    traded for diffuse: hundreds of times the truth's cost, yet under 2 % of the data
    unexplained. Started there (every other pixel at the truth), the per-pixel stage flags them
    by a_d > 1 (and by their cost against the median pixel's, and by the 0.2 % of their data
    left unexplained) and the restarts bring them back, with or without the neighbour restarts;
    with the three flags and the neighbour restarts (every neighbour is at the truth here) off,
    most stay at the bound."""
    m, truth, emission, idx = _started_pixels(captures, monitor)
    start = truth.copy()
    start[idx, :3], start[idx, 3:6], start[idx, 6], start[idx, 7] = 2.0, 0.85 * truth[idx, 3:6], truth[idx, 6] - 0.75, -2.6
    err = lambda cfg: evaluate.relative_errors(fit.fit_pixels(m, start, 4, emission, cfg)[idx, :3], truth[idx, :3])
    for cfg in (fit.FitConfig(), fit.FitConfig(refit_albedo=np.inf, neighbour_restarts=False)):
        assert np.max(err(cfg)) < 0.06  # measured: 0.050 at most (the others under 0.037)
    assert np.median(err(fit.FitConfig(refit_albedo=np.inf, refit_cost=None, lobe_fraction=None, neighbour_restarts=False))) > 1.0


def test_restarts_catch_the_tail_for_diffuse_trade(captures, monitor):
    """CRUMPLED's tape at 256 ended pixels with no diffuse and a wide, heavy-tailed lobe: 1-2 % of
    the data unexplained, under the ``refit_fraction`` flag, at thousands of times the truth's
    cost. Started there (every other pixel at the truth), the per-pixel stage flags them by their
    cost against the median pixel's (``refit_cost`` = 30; and by the 0.2 % ``lobe_fraction``)
    and the restarts bring them back, with or without the neighbour restarts; without those
    flags and the neighbour restarts (every neighbour is at the truth here) most keep a_d = 0."""
    m, truth, emission, idx = _started_pixels(captures, monitor)
    start = truth.copy()
    start[idx, :3], start[idx, 6], start[idx, 7] = 0.0, truth[idx, 6] + np.log(5.0), lm.BOUNDS[model.LOG_GAMMA_M1][1]
    err = lambda cfg: evaluate.relative_errors(fit.fit_pixels(m, start, 4, emission, cfg)[idx, :3], truth[idx, :3])
    for cfg in (fit.FitConfig(), fit.FitConfig(flat_restarts=False, neighbour_restarts=False)):
        assert np.max(err(cfg)) < 0.2
    assert np.median(err(fit.FitConfig(refit_cost=None, lobe_fraction=None, neighbour_restarts=False))) > 0.9


def test_lobe_search_catches_a_weak_wide_lobe_traded_for_diffuse(captures, monitor):
    """TILE's grout at 256 (a_d 0.7, a weak wide lobe: a_s 0.053, sigma 0.25) ended with the lobe
    traded for diffuse (a_d 0.85, a_s 0.01, sigma 0.09): 0.2-0.5 % of the data unexplained, at a
    fraction of the median pixel's cost. Such pixels put into PYNCHON's data (the model's spectra
    of the grout plus the capture's own noise and model gap) and started there: the lobe search
    where more than ``lobe_fraction`` = 0.2 % is unexplained brings a_d back, with or without the
    neighbour restarts; without it and them (every neighbour is at the truth here) they stay
    traded."""
    m, truth, emission, idx = _started_pixels(captures, monitor)
    theta = truth.copy()
    theta[idx] = model.pack(np.array([0.7, 0.68, 0.6]), np.full(3, 0.053), 0.25, 1.6, np.zeros(2))
    spectrum = lambda t: np.asarray(model.spectrum(jnp.asarray(t, jnp.float32), fit.precomputed(m, emission, fit.FitConfig()))).reshape(m.Z.shape)
    grout = m._replace(Z=m.Z + spectrum(theta) - spectrum(truth))
    start = theta.copy()
    start[idx] = model.pack(np.array([0.846, 0.836, 0.749]), np.full(3, 0.011), 0.086, 2.1, np.zeros(2))
    err = lambda cfg: evaluate.relative_errors(fit.fit_pixels(grout, start, 4, emission, cfg)[idx, :3], theta[idx, :3])
    for cfg in (fit.FitConfig(), fit.FitConfig(neighbour_restarts=False)):
        assert np.median(err(cfg)) < 0.15
    assert np.median(err(fit.FitConfig(lobe_fraction=None, neighbour_restarts=False))) > 0.25


def test_flat_restarts_catch_a_normal_started_far_off(captures, monitor):
    """CRUMPLED's tape at 256 had pixels whose coupled-stage normal was 0.45 from the truth,
    outside the restart grid around it. Started there (normal x + 0.45, every other pixel at the
    truth), the restarts around the start miss them; the normal searches around the flat normal
    (``flat_restarts``, for starts farther than 0.125 from it) find them. (So would the neighbour
    restarts here, every neighbour being at the truth: they are off in the control.)"""
    m, truth, emission, idx = _started_pixels(captures, monitor)
    start = truth.copy()
    start[idx, model.N_X] += 0.45
    err = lambda cfg: np.abs(fit.fit_pixels(m, start, 4, emission, cfg)[idx, 8:10] - truth[idx, 8:10]).max(-1)
    assert np.median(err(fit.FitConfig(flat_restarts=False, neighbour_restarts=False))) > 0.1
    assert np.max(err(fit.FitConfig())) < 0.01


def _stored_pixels(name):
    """Pixels stored in ``tests/data/NAME`` (their measurements, coupled-stage starts ``start``
    and ``truth``): the file, its :class:`paper_repro.capture.readers.Measurements` and the monitor's emission."""
    f = np.load(Path(__file__).resolve().parents[1] / "data" / name)
    m = readers.Measurements(f["Z"], f["mask"], f["points"], f["frequencies"], Setup.from_dict(json.loads(str(f["setup"]))))
    return f, m, MonitorEmission(**json.loads(str(f["emission"])))


def test_restarts_try_both_orders_where_one_ends_a_lobe_at_the_bound():
    """Four near-mirror pixels of BLUEBOOK's 128 fit (a_s 0.92-1.18, sigma 0.008-0.012; their
    measurements and coupled-stage starts stored in ``tests/data``), started with a_d at its
    bound 2 and the normal up to 0.1 off: more LM before the restarts walks the first two to the
    a_s bound 3, restarts from the first round's fit walk the last two there (a basin the
    restarts, which keep the lobe's shape, do not leave; in the grazing view such a pixel took
    BLUEBOOK 128 to 7.9 dB). Trying the other order where the first leaves a pixel unexplained
    brings all four off the bound, and the last two to their truth."""
    f, m, emission = _stored_pixels("bluebook_128_restart_pixels.npz")
    theta = fit.fit_pixels(m, f["start"], 4, emission, fit.FitConfig())
    a_s = theta[:, model.A_S].max(-1)
    assert a_s.max() < 2.0
    assert np.max(evaluate.relative_errors(theta[2:, model.A_S], f["truth"][2:, model.A_S])) < 0.1


def test_still_flagged_pixels_start_from_their_neighbours_fits():
    """A 6 x 5 patch of ECO's 256 fit (measurements and coupled-stage starts stored in
    ``tests/data``) across a debossed letter's wall, truth normal n_x 0.36: the coupled stages
    smoothed its middle column to n_x -0.11, outside the restarts' grid, while the column beside
    it reaches the wall's normal by its own restarts. Five of those six pixels (a near-mirror
    lobe, sigma 0.03-0.05) were fitted at the a_s bound 3 with 73-89 % of their data unexplained,
    the worst of the 50 pixels that carried 70 % of the squared error of ECO's capture-view
    relighting (41.9 dB; 47.0 with this restart). Started from the neighbours' fits, they reach
    the wall's normal too."""
    f, m, emission = _stored_pixels("eco_256_wall_patch.npz")
    err = lambda cfg: np.abs(fit.fit_pixels(m, f["start"], 4, emission, cfg)[:, 8:10] - f["truth"][:, 8:10]).max(-1).reshape(6, 5)
    assert np.min(err(fit.FitConfig(neighbour_restarts=False))[:5, 2]) > 0.4
    assert np.max(err(fit.FitConfig())) < 0.01


def test_neighbour_restarts_also_untangle_a_lobe_traded_for_diffuse():
    """A 6 x 6 patch of TILE's 256 fit (measurements and coupled-stage starts stored in
    ``tests/data``): a tile's edge (columns 0-1, a_s 0.53, sigma 0.05) and its grout (columns
    2-5, a_d 0.66, a weak wide lobe, a_s 0.053, sigma 0.25), started where the coupled stages of
    a fit with App. C's lobe left it (the lobe and the diffuse traded: a_d 0.40-0.84, sigma
    0.07-0.34). With App. C's lobe the restarts without the neighbour ones at
    ``neighbour_fraction`` leave the trade (median a_d error over 10 %) and the neighbour restarts
    bring it under 5 %; with the microfacet lobe both end under 5.5 % (measured 5.3 % and under
    5 %)."""
    f, m, emission = _stored_pixels("tile_256_grout_patch.npz")
    a_d = lambda t: t[:, model.A_D].mean(-1).reshape(6, 6)[:, 2:]
    err = lambda cfg: np.median(np.abs(a_d(fit.fit_pixels(m, f["start"], 4, emission, cfg)) / a_d(f["truth"]) - 1))
    paper = dict(lobe="app_c")
    assert err(fit.FitConfig(neighbour_fraction=None, neighbour_passes=1, **paper)) > 0.1
    assert err(fit.FitConfig(**paper)) < 0.05
    assert err(fit.FitConfig(neighbour_fraction=None, neighbour_passes=1)) < 0.055
    assert err(fit.FitConfig()) < 0.05


def test_code_fingerprint_covers_the_modules_a_fit_imports():
    """Every ``paper_repro`` module that importing the fit imports is among :data:`FIT_SOURCES`'
    files, whose source the result stores' ``code`` attribute hashes."""
    code = "import sys, paper_repro.fit; print(*sorted(m.__file__ for n, m in sys.modules.items() if n.startswith('paper_repro.')))"
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    files = set(fit.fit_source_files())
    assert len(loaded) > 20 and {Path(f).resolve() for f in loaded} <= files
    assert len(fit.code_fingerprint()) == 16


def test_interrupted_fit_resumes_from_saved_bands(captures, monitor, tmp_path):
    """Bands of the per-pixel stage already in the work directory are not fitted again."""
    _, pyn, _ = captures
    emission, _ = monitor
    cfg = fit.FitConfig(stages=((8, 2),), high_res=(32, 1), chunk=512)  # bands of 16 rows
    work = tmp_path / "work"
    first = fit.reconstruct(pyn, emission, cfg, work_dir=work, progress=False)
    bands = sorted(work.glob("rows_*.npy"))
    assert len(bands) == 2 and (work / "coupled.npy").exists()
    marked = np.load(bands[1])
    marked[:, 6] = np.log(0.123)  # as if the interrupted run had written this
    np.save(bands[1], marked)
    again = fit.reconstruct(pyn, emission, cfg, work_dir=work, progress=False)
    np.testing.assert_allclose(again.sigma.values[16:], 0.123, rtol=1e-5)
    np.testing.assert_array_equal(again.sigma.values[:16], first.sigma.values[:16])


def test_saturated_measurements_are_masked(captures):
    """Measurements with a clipped photo are masked: found in the photos, or read from the
    store's ``clipped`` (the simulator's is what the photos give) where it was made at the fit's
    threshold."""
    _, pyn, _ = captures
    assert "clipped" in pyn
    np.testing.assert_array_equal(readers.measurements(pyn).mask, readers.measurements(pyn.drop_vars("clipped")).mask)
    photos = pyn.photos.values.copy()
    photos[-2, 3, 4, 1] = 1.0  # the window photo clipped at one pixel, green
    edited = pyn.drop_vars("clipped").assign(photos=(pyn.photos.dims, photos))
    m = readers.measurements(edited)
    assert not m.mask[3, 4, 0, 1] and m.mask[3, 4, 0, 0] and m.mask[3, 4, 1:].all()
    assert m.mask.sum() == m.mask.size - 1
    dims = ("frequency", "y", "x", "channel")
    stored = store.clipped_measurements(photos, store.photo_groups(edited))
    np.testing.assert_array_equal(readers.measurements(edited.assign(clipped=(dims, stored, {"threshold": store.CLIP_LEVEL}))).mask, m.mask)
    # the store's mask is trusted (its clip level comes from the photos' data type, at import); a
    # fit asked for another clip level recomputes it (one that says nothing is clipped here)
    blank = np.zeros_like(stored)
    assert readers.measurements(edited.assign(clipped=(dims, blank, {"threshold": 0.5}))).mask.all()
    at_level = fit.FitConfig(saturation=store.CLIP_LEVEL)
    np.testing.assert_array_equal(readers.measurements(edited.assign(clipped=(dims, blank, {"threshold": 0.5})), at_level.saturation).mask, m.mask)


def test_result_store_and_textures(captures, monitor, tmp_path):
    _, pyn, _ = captures
    emission, _ = monitor
    res = fit.reconstruct(pyn, emission, fit.FitConfig(stages=(), high_res=(32, 1)), progress=False)
    paths = textures.export_textures(res, tmp_path / "tex")
    from paper_repro.export.textures import UNCERTAINTY_TEXTURES

    # the maps of TEXTURES and, since the fit computed them (FitConfig.uncertainty), the uncertainty maps
    assert all(k in res for k in UNCERTAINTY_TEXTURES)
    assert sorted(p.name for p in paths) == sorted(f"{k}.exr" for k in {**textures.TEXTURES, **UNCERTAINTY_TEXTURES})
    from paper_repro.capture.photo_io import read_photo

    np.testing.assert_allclose(read_photo(tmp_path / "tex" / "diffuse.exr"), res.a_d.values, rtol=1e-6)
    with pytest.raises(store.StoreError, match="overwrite"):
        textures.export_textures(res, tmp_path / "tex")
    bad = res.assign(sigma=res.sigma * np.nan)
    assert any("NaN" in p for p in results.validate_result(bad))


def test_cli_calibrate_fit_evaluate_export(captures, tmp_path, capsys):
    import json

    from paper_repro import cli

    paper, pyn, d = captures
    mon = tmp_path / "monitor.json"
    assert cli.main(["calibrate", str(d / "paper_16.zarr"), "--out", str(mon), "--reference-albedo", "0.8"]) == 0
    assert calibration.load_emission(mon).c_E == pytest.approx(1 / 1.5, rel=0.03)
    assert cli.main(["fit", str(d / "pynchon_32.zarr"), "--monitor", str(mon), "--out", str(tmp_path / "r.zarr"), "--per-pixel-size", "32",
                     "--basic-restarts", "--quiet"]) == 0
    attrs = results.open_result(tmp_path / "r.zarr").attrs
    settings = attrs["settings"]
    assert attrs["code"] == fit.code_fingerprint()
    assert settings["refit_cost"] is None and not settings["flat_restarts"] and settings["high_res"][0] == 32
    capsys.readouterr()
    assert cli.main(["evaluate", str(tmp_path / "r.zarr"), "--truth", str(d / "pynchon_32.zarr"), "--no-relight"]) == 0
    metrics = json.loads(capsys.readouterr().out)
    assert metrics["normal_median_deg"] < 1.5
    assert cli.main(["export", str(tmp_path / "r.zarr"), "--out", str(tmp_path / "tex")]) == 0
    assert cli.main(["fit", str(d / "pynchon_32.zarr"), "--monitor", str(tmp_path / "missing.json"), "--out", str(tmp_path / "r2.zarr")]) == 2


def test_truth_floors(captures, monitor):
    """The ground truth as theta round-trips to the truth's maps; rendered by the fit's model it
    matches the simulated relighting photos at the capture view (the renderer's floor); the
    per-pixel stage started at it ends near the truth, with a_d's error set by the noise
    (measured at 32 x 32, 32 x 32 photosites binned per pixel: a_d 0.009, a_s 0.002)."""
    _, pyn, _ = captures
    emission, _ = monitor
    tr = evaluate.truth_result(pyn, emission)
    for k in ("a_d", "a_s", "sigma", "normal"):
        np.testing.assert_allclose(tr[k].values, pyn[k].values, rtol=1e-4, atol=1e-5)
    assert evaluate.relight_psnr(tr, pyn, emission)["capture"]["min"] > 38.0
    floor = evaluate.from_truth(pyn, emission, iterations=4)
    assert floor["normal_median_deg"] < 0.5 and floor["a_s_median_rel"] < 0.02
    assert 0.002 < floor["a_d_median_rel"] < 0.03


@pytest.mark.parametrize("name", ["towel", "brushed"])
def test_failure_cases_fail_as_fig11_describes(name, monitor, tmp_path):
    """Fig. 11 (Sec. 8.2), at 64 x 64. The towel (no specular lobe, its pile shadows the screen
    light) fits well enough at the capture view but not at the view turned by 90 degrees, its
    shadowing mistaken for specularity (measured at 64 x 64: 39.8 / 27.9 dB,
    a_s up to 0.19). The
    brushed metal's isotropic sigma lands between its lobe's widths across and along the
    brushing (0.0075, 0.12), and its highlight is wrong from every view (measured: 16.1 / 9.3
    dB)."""
    from paper_repro.simulate.capture import simulate

    emission, _ = monitor
    ds = simulate(name, 64, progress=False, out=tmp_path / f"{name}.zarr")
    res = fit.reconstruct(ds, emission, out=tmp_path / "r.zarr", progress=False)
    psnr = {v: np.mean(p["per_light"]) for v, p in evaluate.relight_psnr(res, ds, emission).items()}
    if name == "towel":
        assert float(ds.a_s.max()) == 0.0
        assert float(res.a_s.values.mean(-1).max()) > 0.1
        assert psnr["capture"] > 35.0 and psnr["rotated90"] < min(30.0, psnr["capture"] - 8.0)
    else:
        s, k = float(np.median(ds.sigma)), float(np.median(ds.aniso))
        assert s / k < float(np.median(res.sigma)) < s * k
        assert psnr["capture"] < 25.0 and psnr["rotated90"] < 20.0


def test_the_ggx_lobe_fits_a_ggx_material(monitor, tmp_path):
    """PLASTIC (GGX lobes, exact dielectric Fresnel of index 1.5) at 16 x 16, relit in its own law:
    the "ggx" lobe against the default Beckmann one, same capture and stages (measured: a_d 0.023
    vs 0.074, grazing 37.5 vs 28.8 dB): the Beckmann lobe's missing tail is fitted as diffuse
    albedo; and the "ggx" lobe told the index (``FitConfig.ior``), whose Fresnel law across the
    lobe is then the sample's (measured: a_d 0.013, capture / rot 90 / rot 180 / grazing 43.6 /
    37.1 / 41.9 / 37.5 -> 51.3 / 48.0 / 52.6 / 40.2 dB)."""
    from paper_repro.simulate.capture import simulate

    emission, _ = monitor
    ds = simulate("plastic", 16, progress=False, out=tmp_path / "plastic.zarr")
    out = {}
    for name, lobe, ior in (("microfacet", "microfacet", None), ("ggx", "ggx", None), ("ior", "ggx", 1.5)):
        res = fit.reconstruct(ds, emission, fit.FitConfig(stages=((8, 12),), high_res=(16, 4), lobe=lobe, ior=ior), progress=False)
        assert results.render_lobe(res) == lobe and evaluate.fit_ior(res) == ior
        out[name] = (evaluate.map_metrics({k: res[k].values for k in ("a_d", "a_s", "sigma", "normal")}, ds)["a_d_median_rel"],
                     {v: p["min"] for v, p in evaluate.relight_psnr(res, ds, emission).items()})
    (ad_b, ps_b), (ad_g, ps_g), (ad_i, ps_i) = out["microfacet"], out["ggx"], out["ior"]
    assert ad_g < 0.04 and ad_g < 0.5 * ad_b and ad_i < 0.04
    assert ps_g["grazing"] > ps_b["grazing"] + 4.0
    assert ps_i["capture"] > ps_g["capture"] + 5.0 and all(ps_i[v] > ps_g[v] + 2.0 for v in ps_g)


def test_a_metal_fitted_as_one(monitor, tmp_path):
    """COPPER (GGX lobes, copper's conductor Fresnel, no diffuse) at 16 x 16, the per-pixel stage
    started at the truth (the data's floor; relit as a metal): told it is a metal
    (``FitConfig.metal``), the fit carries a nearly flat Fresnel law across the lobe, as copper's
    is, in place of Schlick's at F0 = 0.06, and the grazing view gains (measured 20.4 -> 24.5 dB)
    with no view losing (capture 43.7 -> 44.5 dB)."""
    from paper_repro.simulate.capture import simulate

    emission, _ = monitor
    ds = simulate("copper", 16, progress=False, out=tmp_path / "copper.zarr")
    floors = {metal: evaluate.from_truth(ds, emission, lobe="ggx", metal=metal)["relight_psnr_db"] for metal in (False, True)}
    assert floors[True]["grazing"] > floors[False]["grazing"] + 2.0, floors
    assert all(floors[True][v] > floors[False][v] - 0.2 for v in floors[False]), floors
