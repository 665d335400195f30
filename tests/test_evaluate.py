"""paper_repro.evaluate against a user's own ground truth: a folder of EXR maps (TRUTH_FILES)."""

import json

import numpy as np
import pytest

from paper_repro import cli, evaluate, render
from paper_repro.capture import photo_io, store
from paper_repro.model.emission import MonitorEmission


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    """A 16 x 16 simulated capture, its truth maps as a result store, and those maps as EXR files
    (gamma 1 everywhere, two regions)."""
    from paper_repro.simulate.capture import simulate

    d = tmp_path_factory.mktemp("truth")
    cap = simulate("mix", 16, progress=False, out=d / "cap.zarr")
    store.write(evaluate.truth_result(cap, MonitorEmission(1 / 1.5)), d / "result.zarr")
    maps = d / "maps"
    maps.mkdir()
    for var, file in evaluate.TRUTH_FILES.items():
        if var == "gamma":
            photo_io.write_exr(maps / file, np.ones((16, 16)))
        elif var == "region":
            photo_io.write_exr(maps / file, (np.arange(16)[None, :] >= 8).repeat(16, 0).astype(np.float32))
        else:
            photo_io.write_exr(maps / file, cap[var].values)
    return d


def test_user_truth_folder_scores_like_the_simulated_truth(fitted, capsys):
    assert cli.main(["evaluate", str(fitted / "result.zarr"), "--truth", str(fitted / "maps")]) == 0
    m = json.loads(capsys.readouterr().out)
    assert m["normal_median_deg"] < 0.01 and m["a_d_median_rel"] < 1e-6 and m["a_s_median_rel"] < 1e-6
    assert m["a_s_observed_median_rel"] > 0.01  # the observed strength carries the capture's Fresnel factor
    assert sorted(m["regions"]) == ["0", "1"] and m["regions"]["1"]["a_d_median_rel"] < 1e-6
    assert "held_out_median_rel" not in m  # no capture, no held-out spectra


def test_user_truth_folder_errors_name_the_file(fitted, tmp_path, capsys):
    import shutil

    bad = tmp_path / "maps"
    shutil.copytree(fitted / "maps", bad)
    (bad / "normal.exr").unlink()
    assert cli.main(["evaluate", str(fitted / "result.zarr"), "--truth", str(bad)]) == 2
    assert "needs normal.exr" in capsys.readouterr().err
    n = store.open_capture(fitted / "cap.zarr").normal.values
    photo_io.write_exr(bad / "normal.exr", (n + 1) / 2)  # an encoded normal map
    assert cli.main(["evaluate", str(fitted / "result.zarr"), "--truth", str(bad)]) == 2
    assert "not encoded (n + 1) / 2" in capsys.readouterr().err


def test_reference_photos_in_a_truth_folder_are_scored(fitted, tmp_path, capsys):
    """references.yaml lists photos with their camera and disk: the result relit as each was taken
    against it, as `relight --compare` scores it; a photo of the simulator's relighting set scores
    what evaluate's own relit PSNR gives for that view and light."""
    import shutil

    import yaml

    from paper_repro.simulate.capture import LIGHTS

    cap = store.open_capture(fitted / "cap.zarr")
    truth = tmp_path / "maps"
    shutil.copytree(fitted / "maps", truth)
    view = list(cap.attrs["views"]).index("grazing")  # the capture's screen, another camera
    photo_io.write_exr(truth / "grazing.exr", cap.relight.values[view, 1])
    at = cap.attrs
    entry = {"file": "grazing.exr", "camera": list(at["views"]["grazing"]["E"]), "disk": list(LIGHTS[1]),
             "black_level": at["display"]["black_level"], "ambient": at["camera"]["ambient"]}
    (truth / "references.yaml").write_text(yaml.safe_dump({"photos": [entry]}))
    assert cli.main(["evaluate", str(fitted / "result.zarr"), "--truth", str(truth)]) == 0
    db = json.loads(capsys.readouterr().out)["reference_psnr_db"]["grazing.exr"]
    res = evaluate.truth_result(cap, MonitorEmission(1 / 1.5))  # what result.zarr holds
    own = evaluate.relight_renderings(res, cap)[view, 1]
    assert db == pytest.approx(evaluate.render.psnr(own, cap.relight.values[view, 1]), abs=0.05)
    (truth / "references.yaml").write_text(yaml.safe_dump({"photos": [{**entry, "camera": [0, 0, -1]}]}))
    assert cli.main(["evaluate", str(fitted / "result.zarr"), "--truth", str(truth)]) == 2
    assert "photo 1: camera must be X Y Z above the sample plane" in capsys.readouterr().err
    (truth / "references.yaml").write_text(yaml.safe_dump({"photos": [{**entry, "file": "missing.exr"}]}))
    assert cli.main(["evaluate", str(fitted / "result.zarr"), "--truth", str(truth)]) == 2
    assert "no such photo" in capsys.readouterr().err


def test_truth_theta_carries_the_samples_own_fresnel(fitted, tmp_path):
    """The truth's observed specular strength is rho_s F(theta)/F(1) of the sample's own Fresnel
    law at the capture geometry: Schlick's with F0 = 0.06 for the paper's samples, the exact
    dielectric's for PLASTIC, whose truth's maps then relight its capture view as its photos show
    it (measured at 16 x 16: 40.9 dB, against 25.1 dB with Schlick's factor), and relit by the
    renderer's exact dielectric of its index its grazing view too (37.5 dB, against 29.8 with Schlick's);
    the per-pixel fit from the truth told that index (``FitConfig.ior``) draws its law across the lobe
    and relights every view better (measured: capture / rot 90 / rot 180 / grazing 43.2 / 37.8 /
    44.7 / 35.6 -> 48.2 / 48.8 / 49.3 / 38.0 dB)."""
    from paper_repro import model
    from paper_repro.capture.readers import sample_points, setup_of
    from paper_repro.model import fresnel
    from paper_repro.simulate import brdf
    from paper_repro.simulate.capture import simulate

    def cos_view(ds):
        n = ds.normal.values.reshape(-1, 3)
        return np.sum(n * setup_of(ds).view_direction(sample_points(ds).reshape(-1, 3)), -1)

    mix = store.open_capture(fitted / "cap.zarr")
    assert evaluate.sample_material(mix) == brdf.DEFAULT
    schlick = np.asarray(fresnel.restore(mix.a_s.values.reshape(-1, 3), cos_view(mix)[:, None]))
    np.testing.assert_allclose(evaluate.truth_theta(mix)[:, model.A_S], schlick, rtol=1e-6)

    pla = simulate("plastic", 16, progress=False, out=tmp_path / "plastic.zarr")
    assert evaluate.sample_material(pla).fresnel == brdf.Fresnel.dielectric(1.5)
    c = cos_view(pla)
    exact = pla.a_s.values.reshape(-1, 3) * (np.asarray(brdf.fresnel_dielectric(c, 1.5)) / 0.04)[:, None]
    theta = evaluate.truth_theta(pla)
    np.testing.assert_allclose(theta[:, model.A_S], exact, rtol=1e-5)
    emission = MonitorEmission(1 / 1.5)
    by_schlick = theta.copy()
    by_schlick[:, model.A_S] = np.asarray(fresnel.restore(pla.a_s.values.reshape(-1, 3), c[:, None]))
    own, schlick_db = (evaluate.relight_psnr(evaluate.truth_result(pla, emission, t, "ggx"), pla, emission)["capture"]["min"]
                       for t in (theta, by_schlick))
    assert own > 38.0 and own > schlick_db + 10.0
    # new views in the sample's own law: the renderer's exact dielectric of PLASTIC's index
    assert evaluate.sample_fresnel(pla) == render.Dielectric(1.5)
    truth = evaluate.truth_result(pla, emission, theta, "ggx")
    grazing = {f: evaluate.psnr_table(evaluate.relight_renderings(truth, pla, fresnel=f, emission=emission), pla)["grazing"]["min"]
               for f in (render.Dielectric(1.5), True)}
    print(f"PLASTIC 16 x 16, truth's maps at grazing: dielectric 1.5 {grazing[render.Dielectric(1.5)]:.1f} dB, Schlick {grazing[True]:.1f} dB")
    assert grazing[render.Dielectric(1.5)] > grazing[True] + 5.0
    # the fit told the index (FitConfig.ior) draws that law across the lobe too: its from-truth floor rises
    floors = {ior: evaluate.from_truth(pla, emission, lobe="ggx", ior=ior)["relight_psnr_db"] for ior in (None, 1.5)}
    assert floors[1.5]["capture"] > floors[None]["capture"] + 3.0 and all(floors[1.5][v] > floors[None][v] + 1.0 for v in floors[None])
