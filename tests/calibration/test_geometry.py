"""App. A geometric calibration: an honest perspective calibration photo (simulate.calibration_photo)
and the recovery of the camera position E, screen frame T and origin t from it
(geometry_calibration)."""

import dataclasses

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from paper_repro.calibration import geometry as gc, target
from paper_repro.capture.setup import SampleGrid, desktop, laptop
from paper_repro.simulate import calibration_photo as cp
from paper_repro.simulate.camera import Camera
from paper_repro.simulate.display import desktop_display, laptop_display

PIN = target.PinholeCamera()
TARGET = target.CalibrationTarget()


def perturbed():
    """The desktop with the screen turned by a few degrees and moved, and the camera moved."""
    s = desktop()
    R = Rotation.from_rotvec(np.radians([2.0, -3.0, 3.0])).as_matrix()
    return dataclasses.replace(s, T=R @ s.T, t=s.t + [0.2, -0.2, 0.15], E=s.E + [-0.4, -0.3, 0.4], name="perturbed")


CASES = {"desktop": (desktop, desktop_display), "laptop": (laptop, laptop_display), "perturbed": (perturbed, desktop_display)}


@pytest.fixture(scope="module")
def photos():
    """Calibration photos of every case (rendered once; a few seconds each)."""
    out = {}
    for i, (name, (setup, disp)) in enumerate(CASES.items()):
        s = setup()
        out[name] = (s, disp(), cp.render_calibration_photo(s, disp(), Camera(), PIN, np.random.default_rng(100 + i)))
    return out


def angle_deg(a, b):
    return np.degrees(np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1, 1)))


@pytest.mark.parametrize("name", list(CASES))
def test_calibration_recovers_the_geometry(photos, name):
    true, _, photo = photos[name]
    assert photo.shape == (PIN.height, PIN.width, 3) and np.all((photo >= 0) & (photo <= 1))
    assert photo.max() < 1.0  # the reflection is not saturated
    est, report = gc.calibrate_geometry(photo, PIN, TARGET, cp.SCREEN_SQUARE, true.aspect, true.meters_per_unit)
    e_cam = np.linalg.norm(est.E - true.E) / np.linalg.norm(true.E)
    e_normal = angle_deg(est.screen_normal, true.screen_normal)
    e_cols = [angle_deg(est.T[:, k], true.T[:, k]) for k in range(2)]
    e_origin = np.linalg.norm(est.t - true.t) / np.linalg.norm(true.t)
    print(f"{name}: camera {100 * e_cam:.3f}%, normal {e_normal:.3f} deg, T columns {e_cols[0]:.3f} {e_cols[1]:.3f} deg, "
          f"origin {100 * e_origin:.3f}%, rms {report['rms_marker_px']:.3f} / {report['rms_square_px']:.3f} px")
    assert e_cam < 0.01
    assert e_normal < 0.5 and max(e_cols) < 0.5
    assert e_origin < 0.01
    assert report["success"] and report["rms_marker_px"] < 0.2 and report["rms_square_px"] < 0.2
    assert est.aspect == true.aspect and est.meters_per_unit == true.meters_per_unit
    est.foot(np.zeros((1, 3)))  # the recovered screen faces the sample
    R_true = target.look_at(true.E)
    assert angle_deg(report["rotation"][2], R_true[2]) < 0.5


def test_initial_setup_picks_the_symmetric_solution(photos):
    """The square is 4-fold symmetric: a rough initial setup picks the screen's orientation."""
    true, _, photo = photos["perturbed"]
    est, _ = gc.calibrate_geometry(photo, PIN, TARGET, cp.SCREEN_SQUARE, true.aspect, true.meters_per_unit, initial=desktop())
    assert angle_deg(est.T[:, 0], true.T[:, 0]) < 0.5
    turned = dataclasses.replace(desktop(), T=np.c_[desktop().T[:, 1], -desktop().T[:, 0]])  # screen rotated by 90 degrees
    est90, _ = gc.calibrate_geometry(photo, PIN, TARGET, cp.SCREEN_SQUARE, true.aspect, true.meters_per_unit, initial=turned)
    assert angle_deg(est90.T[:, 0], true.T[:, 1]) < 0.5  # the 90-degree solution of the same reflection
    np.testing.assert_allclose(est90.t, est.t, atol=1e-6 * np.linalg.norm(est.t))


def test_rectify_with_the_recovered_pose(photos):
    """App. A: the calibration also rectifies the sample plane (marker ring dark, paper bright)."""
    true, _, photo = photos["desktop"]
    est, report = gc.calibrate_geometry(photo, PIN, TARGET, cp.SCREEN_SQUARE, true.aspect, true.meters_per_unit)
    grid = SampleGrid(size=6.4, resolution=64)  # 0.1 units per pixel around the origin
    rect = gc.rectify(photo, PIN, report["rotation"], est.E, grid)[..., 0]
    x, y = grid.coordinates()
    at = lambda px, py: rect[np.argmin(np.abs(y - py)), np.argmin(np.abs(x - px))]
    cx, cy = TARGET.marker_centre
    ring, paper = at(cx - 0.55, cy), at(cx - 0.2, cy - 0.2)
    assert ring < 0.2 * paper


def test_simulated_photo_geometry():
    """look_at and the pinhole projection agree with the plane intersection of pixel rays."""
    s = desktop()
    R = target.look_at(s.E)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_allclose(PIN.project(np.zeros(3), R, s.E), PIN.principal_point, atol=1e-9)
    u, v = np.array([10.5, 200.25]), np.array([30.0, 220.75])
    q = target.plane_points(PIN, R, s.E, u, v)
    np.testing.assert_allclose(q[:, 2], 0, atol=1e-9)
    np.testing.assert_allclose(PIN.project(q, R, s.E), np.stack([u, v], -1), atol=1e-9)
    with pytest.raises(ValueError, match="marker must not overlap"):
        target.CalibrationTarget(marker_centre=(0.0, 0.0))


def test_bad_input(photos):
    true, disp, photo = photos["desktop"]
    args = (PIN, TARGET, cp.SCREEN_SQUARE, true.aspect, true.meters_per_unit)
    with pytest.raises(ValueError, match="shape"):
        gc.calibrate_geometry(photo[None], *args)
    with pytest.raises(ValueError, match="pixels"):
        gc.calibrate_geometry(photo[:100], *args)
    nan = photo.copy()
    nan[5, 5, 1] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        gc.calibrate_geometry(nan, *args)
    with pytest.raises(ValueError, match="screen_square"):
        gc.calibrate_geometry(photo, PIN, TARGET, (0.0, 0.0, -1.0), true.aspect, true.meters_per_unit)
    with pytest.raises(ValueError, match="does not fit on the screen"):
        gc.calibrate_geometry(photo, PIN, TARGET, (0.0, 1.5, 1.0), true.aspect, true.meters_per_unit)
    R = target.look_at(true.E)
    uv = PIN.project(np.c_[TARGET.marker_corners(), np.zeros(8)], R, true.E)
    (u0, v0), (u1, v1) = np.floor(uv.min(0)).astype(int) - 3, np.ceil(uv.max(0)).astype(int) + 3
    no_marker = photo.copy()
    no_marker[v0:v1, u0:u1] = np.median(photo[v0:v1, u0:u1], axis=(0, 1))  # covered by paper
    with pytest.raises(ValueError, match="marker not found"):
        gc.calibrate_geometry(no_marker, *args)
    no_square = photo.copy()
    no_square[photo > 0.1] = 0.001  # the screen is off
    with pytest.raises(ValueError, match="not visible in the mirror"):
        gc.calibrate_geometry(no_square, *args)
    # a small mirror that cuts the square's reflection: an honest photo of it
    small = dataclasses.replace(TARGET, mirror_half=(0.6, 1.6))
    cut = cp.render_calibration_photo(true, disp, Camera(), PIN, np.random.default_rng(7), target=small, supersample=3, edge_supersample=3)
    with pytest.raises(ValueError, match="not fully visible in the mirror"):
        gc.calibrate_geometry(cut, PIN, small, cp.SCREEN_SQUARE, true.aspect, true.meters_per_unit)


def test_cli_calibrate_photo_writes_the_import_geometry(photos, tmp_path, capsys):
    """``paper-repro calibrate --photo`` on an EXR of the calibration photo writes the geometry
    YAML's ``setup`` (what ``paper-repro import`` reads) within the accuracy of the library call;
    it refuses to overwrite, and says what is missing."""
    import yaml

    from paper_repro import cli
    from paper_repro.capture.photo_io import write_exr
    from paper_repro.capture.setup import Setup

    true, _, photo = photos["perturbed"]
    exr, out = tmp_path / "calibration.exr", tmp_path / "geometry.yaml"
    write_exr(exr, photo)
    args = ["calibrate", "--photo", str(exr), "--focal", str(PIN.focal), "--aspect", str(true.aspect),
            "--meters-per-unit", str(true.meters_per_unit), "--out", str(out)]
    assert cli.main(args) == 0
    est = Setup.from_dict(yaml.safe_load(out.read_text())["setup"])
    assert np.linalg.norm(est.E - true.E) / np.linalg.norm(true.E) < 0.01
    assert angle_deg(est.screen_normal, true.screen_normal) < 0.5
    assert est.aspect == true.aspect and est.meters_per_unit == true.meters_per_unit
    capsys.readouterr()
    before = out.read_text()
    assert cli.main(args) == 2 and out.read_text() == before  # exists: not overwritten
    assert "exists" in capsys.readouterr().err
    assert cli.main(["calibrate", "--photo", str(exr), "--out", str(tmp_path / "g2.yaml")]) == 2
    assert "--aspect" in capsys.readouterr().err
    assert cli.main(["calibrate", "--out", str(tmp_path / "g3.yaml")]) == 2
    assert "either" in capsys.readouterr().err
