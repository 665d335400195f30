"""The figures' workspace (paper_repro.pipeline): made on demand, cached, remade when stale."""

import os

import numpy as np
import pytest
import zarr

from paper_repro import pipeline
from paper_repro.pipeline import Workspace


def test_workspace_from_env(monkeypatch, tmp_path):
    monkeypatch.setenv("PAPER_REPRO_SIZE", "24")
    monkeypatch.setenv("PAPER_REPRO_DATA", str(tmp_path / "d"))
    monkeypatch.setenv("PAPER_REPRO_RESULTS", str(tmp_path / "r"))
    ws = Workspace.from_env()
    assert ws.size == 24 and ws.capture_path("mix") == tmp_path / "d" / "mix_24.zarr"
    assert ws.result_path("mix") == tmp_path / "r" / "mix_24.zarr"
    for bad in ("big", "4", "-3"):
        monkeypatch.setenv("PAPER_REPRO_SIZE", bad)
        with pytest.raises(ValueError, match="PAPER_REPRO_SIZE"):
            Workspace.from_env()


def test_placements_name_their_files(tmp_path):
    """A fit with other screen placements carries each one's name (a number: an azimuth)."""
    ws = Workspace(16, tmp_path / "d", tmp_path / "r")
    assert ws.key("mix", (90, "tilt-25")) == "mix+screen90+tilt-25"
    assert ws.placement_path("mix", "tilt-25") == tmp_path / "d" / "mix_16_tilt-25.zarr"
    assert ws.result_path("mix", (90.0,)) == tmp_path / "r" / "mix+screen90_16.zarr"


def test_a_workspace_told_the_fresnel_law_keys_its_fits_apart(tmp_path):
    """``known_fresnel``: an exact dielectric sample is told its index, a conductor that it is a
    metal, the others nothing; their fits are kept apart (``+ior``, ``+metal``)."""
    ws = Workspace(16, tmp_path / "d", tmp_path / "r", lobe="ggx", known_fresnel=True)
    assert (ws.config("plastic").ior, ws.config("plastic").metal) == (1.5, False)
    assert (ws.config("copper").ior, ws.config("copper").metal) == (None, True)
    assert (ws.config("satin").ior, ws.config("satin").metal) == (None, False)
    assert [ws.key(n) for n in ("plastic", "copper", "satin")] == ["plastic+ggx+ior", "copper+ggx+metal", "satin+ggx"]
    assert Workspace(16, tmp_path / "d", tmp_path / "r").key("copper") == "copper"


def test_screens_of_the_samples():
    ws = Workspace()
    assert ws.screen("bluebook") == "laptop" and ws.screen("mix") == "desktop"
    assert set(pipeline.CALIBRATION) == {"desktop", "laptop"}


def test_made_once_and_remade_when_stale(tmp_path):
    ws = Workspace(16, tmp_path / "data", tmp_path / "results")
    metrics = ws.metrics("pynchon")
    assert metrics["normal_median_deg"] < 5 and set(metrics["relight_psnr_db"]) == {"capture", "rotated90", "rotated180", "grazing"}
    r = ws.renders("pynchon")
    truth = ws.capture("pynchon")
    assert r["fresnel"].shape == truth.relight.shape and r["capture_fresnel"].shape == truth.relight.shape
    assert all(np.isfinite(v).all() and (v >= 0).all() for v in r.values())
    # at the capture view, Schlick frozen at n . omega_o differs from the half-vector one only a little
    assert np.median(np.abs(r["capture_fresnel"][0] / r["fresnel"][0] - 1)) < 0.05
    made = {p: p.stat().st_mtime_ns for p in (ws.result_path("pynchon") / "zarr.json", ws.metrics_path("pynchon"), ws.renders_path("pynchon"))}
    ws.metrics("pynchon")
    assert {p: p.stat().st_mtime_ns for p in made} == made, "nothing is remade when nothing changed"
    assert ws.result_stale("pynchon") is None
    later = max(made.values()) + 10**9
    os.utime(ws.monitor_path("desktop"), ns=(later, later))  # a newer calibration: the fit is stale
    assert ws.result_stale("pynchon") == "older than its capture or calibration"
    os.utime(ws.monitor_path("desktop"), ns=(made[ws.result_path("pynchon") / "zarr.json"],) * 2)
    zarr.open_group(str(ws.result_path("pynchon")), mode="r+").attrs["code"] = "0" * 16  # other fitting code
    assert ws.result_stale("pynchon") == "other code"
    ws.metrics("pynchon")  # the fit, its metrics and its renderings are made again
    assert all(p.stat().st_mtime_ns > made[p] for p in made) and ws.result_stale("pynchon") is None
    # a capture simulated with another camera (here: one photosite per data pixel) is simulated again
    group = zarr.open_group(str(ws.capture_path("pynchon")), mode="r+")
    group.attrs["camera"] = {**group.attrs["camera"], "photosites_across": None, "binning": 1.0}
    assert ws.capture("pynchon").attrs["camera"] == ws._camera()
