"""The command line with a user's data: nothing of theirs deleted or overwritten, no silent wrong
result from bad photos or damaged stores, one ``error: ...`` line (exit status 2) for every
mistake of theirs, tracebacks only for bugs. Tiny captures (16 x 16)."""

import dataclasses
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import tifffile
import xarray as xr
import yaml

from paper_repro import calibration, cli, evaluate, fit
from paper_repro.capture import manifest, photo_io, readers, store
from paper_repro.export import textures
from paper_repro.fit import reconstruction, results
from paper_repro.model.emission import MonitorEmission
from paper_repro.capture.setup import laptop

EMISSION = MonitorEmission(1 / 1.5)
"""A plausible calibration (the simulated camera's scale): these tests check safety, not accuracy."""
N = 16
FIT = ["--per-pixel-size", str(N), "--basic-restarts", "--quiet"]
"""The fit of these tests: the cheapest the command line offers."""


def run(capsys, *args) -> tuple[int, str, str]:
    """``paper-repro ARGS`` in this process: (exit status, stdout, stderr)."""
    capsys.readouterr()
    try:
        rc = cli.main([str(a) for a in args])
    except SystemExit as exc:  # argparse's --help
        rc = exc.code
    out, err = capsys.readouterr()
    return rc, out, err


def refused(capsys, *args, match: str = "") -> str:
    """Run, and check the refusal: status 2, one ``error:`` line (containing ``match``), no traceback."""
    rc, _, err = run(capsys, *args)
    lines = [line for line in err.splitlines() if line.strip()]
    assert rc == 2, err
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in err, err
    assert match.lower() in lines[0].lower(), lines[0]
    return lines[0]


def tree(path: Path) -> dict:
    """Every file under ``path`` with its bytes (to check that nothing changed)."""
    return {str(p.relative_to(path)): p.read_bytes() for p in sorted(path.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    """A simulated capture ``cap.zarr`` (PYNCHON 16), another sample's ``mix.zarr``, a monitor
    calibration of their screen, and ``cap``'s photos exported to ``photos/``."""
    from paper_repro.simulate.capture import simulate

    d = tmp_path_factory.mktemp("cli")
    cap = simulate("pynchon", N, progress=False, out=d / "cap.zarr")
    simulate("mix", N, progress=False, out=d / "mix.zarr")
    calibration.save_emission(EMISSION, d / "monitor.json", setup=cap.attrs["setup"])
    photo_io.export_capture(cap, d / "photos")
    return d


def photo_copy(work: Path, dst: Path, edit=None) -> Path:
    """A copy of the exported photo folder, each photo passed through ``edit(name, image)``."""
    shutil.copytree(work / "photos", dst)
    if edit is not None:
        for p in sorted(dst.glob("*.exr")):
            photo_io.write_exr(p, edit(p.stem, photo_io.read_photo(p)))
    return dst


def with_geometry(folder: Path, change) -> Path:
    g = yaml.safe_load((folder / "geometry.yaml").read_text())
    change(g)
    (folder / "geometry.yaml").write_text(yaml.safe_dump(g))
    return folder


def copy_store(src: Path, dst: Path, edit=None, attrs=None) -> Path:
    """A copy of a capture store with variables replaced (``edit(ds) -> {name: values}``) and
    attributes changed."""
    ds = xr.open_zarr(src, consolidated=False).load()
    for k, v in ({} if edit is None else edit(ds)).items():
        ds[k] = (ds[k].dims, v, ds[k].attrs)
    ds.attrs.update(attrs or {})
    ds.attrs.pop(store.COMPLETE_CHUNKS, None)
    store.write(ds, dst)
    return dst


# --- data loss ---------------------------------------------------------------------------------


def test_overwrite_never_replaces_an_input_or_a_folder_that_is_no_store(work, tmp_path, capsys):
    before = tree(work / "photos")
    refused(capsys, "import", work / "photos", "--geometry", work / "photos" / "geometry.yaml", "--out", work / "photos", "--overwrite",
            match="input")
    assert tree(work / "photos") == before
    thesis = tmp_path / "mythesis"
    thesis.mkdir()
    (thesis / "chapter1.tex").write_text("precious")
    refused(capsys, "simulate", "mix", "--size", 8, "--out", thesis, "--overwrite", match="not a paper-repro store")
    assert (thesis / "chapter1.tex").read_text() == "precious"
    refused(capsys, "fit", work / "cap.zarr", "--monitor", work / "monitor.json", "--out", work / "cap.zarr", "--overwrite", *FIT,
            match="input")
    assert store.open_capture(work / "cap.zarr").attrs["kind"] == "capture"
    # a store of another kind is not replaced either: a capture by a result
    other = copy_store(work / "mix.zarr", tmp_path / "other.zarr")
    refused(capsys, "fit", work / "cap.zarr", "--monitor", work / "monitor.json", "--out", other, "--overwrite", *FIT, match="capture store")
    assert store.store_kind(other) == "capture"


def test_export_photos_refuses_to_overwrite_without_the_flag(work, tmp_path, capsys):
    out = tmp_path / "photos"
    out.mkdir()
    (out / "geometry.yaml").write_text("mine")
    refused(capsys, "export-photos", work / "cap.zarr", "--out", out, match="--overwrite")
    assert (out / "geometry.yaml").read_text() == "mine" and len(list(out.iterdir())) == 1
    assert run(capsys, "export-photos", work / "cap.zarr", "--out", out, "--overwrite")[0] == 0
    assert (out / "window.exr").exists() and "setup" in yaml.safe_load((out / "geometry.yaml").read_text())


def test_overwrite_onto_a_regular_file_is_refused_and_leaves_nothing(tmp_path, capsys):
    f = tmp_path / "afile"
    f.write_text("mine")
    refused(capsys, "simulate", "paper", "--size", 8, "--out", f, "--overwrite", "--quiet", match="is a file")
    assert f.read_text() == "mine" and sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


# --- silent wrong results ----------------------------------------------------------------------


@pytest.fixture(scope="module")
def clean_fit(work):
    """A result of ``cap.zarr`` fitted from nothing."""
    assert cli.main(["fit", str(work / "cap.zarr"), "--monitor", str(work / "monitor.json"), "--out", str(work / "clean.zarr"), *FIT]) == 0
    return results.open_result(work / "clean.zarr").load()


def cli_config(N: int) -> fit.FitConfig:
    """The FitConfig that :data:`FIT` gives."""
    return dataclasses.replace(fit.FitConfig(high_res=(N, fit.FitConfig().high_res[1])), lobe_fraction=None, refit_cost=None,
                               flat_restarts=False, neighbour_restarts=False)


def work_dir_of(ds, out: Path) -> fit.WorkDir:
    """The work directory that ``fit`` of ``ds`` to ``out`` (with :data:`FIT`) keeps."""
    return fit.WorkDir(out.with_name(out.name + ".partial"), fit.config_key(cli_config(N), EMISSION, readers.measurements(ds)))


def test_resume_never_reuses_the_bands_of_another_capture(work, clean_fit, tmp_path, capsys):
    # another capture of the same sample, size and seed: the same photos, 10 % brighter
    other = store.open_capture(copy_store(work / "cap.zarr", tmp_path / "brighter.zarr",
                                          lambda ds: {"photos": ds.photos.values * 1.1, "spectrum": ds.spectrum.values * 1.1}))
    out = tmp_path / "r.zarr"
    stale = work_dir_of(other, out)
    stale.open()
    theta = np.asarray(clean_fit.theta.values).reshape(N * N, -1)
    stale.save("coupled.npy", theta[::-1].copy())
    stale.save("rows_00000.npy", np.zeros_like(theta))
    stale.release()
    assert run(capsys, "fit", work / "cap.zarr", "--monitor", work / "monitor.json", "--out", out, *FIT)[0] == 0
    np.testing.assert_array_equal(results.open_result(out).theta.values, clean_fit.theta.values)
    assert not stale.path.exists()


def test_a_damaged_band_file_is_computed_again(work, clean_fit, tmp_path, capsys):
    out = tmp_path / "r.zarr"
    wd = work_dir_of(store.open_capture(work / "cap.zarr"), out)
    wd.open()
    (wd.path / "rows_00000.npy").write_bytes(b"\x93NUMPY broken")
    wd.release()
    with pytest.warns(UserWarning, match="damaged"):
        assert run(capsys, "fit", work / "cap.zarr", "--monitor", work / "monitor.json", "--out", out, *FIT)[0] == 0
    np.testing.assert_array_equal(results.open_result(out).theta.values, clean_fit.theta.values)


def test_a_second_fit_to_the_same_output_is_refused_while_the_first_runs(work, tmp_path, capsys):
    out = tmp_path / "r.zarr"
    wd = work_dir_of(store.open_capture(work / "cap.zarr"), out)
    other = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        wd.path.mkdir()
        (wd.path / "lock").write_text(str(other.pid))
        refused(capsys, "fit", work / "cap.zarr", "--monitor", work / "monitor.json", "--out", out, *FIT, match="another fit")
    finally:
        other.kill()
        other.wait()
    # the lock of a process that has ended is taken over
    assert run(capsys, "fit", work / "cap.zarr", "--monitor", work / "monitor.json", "--out", out, *FIT)[0] == 0
    assert not wd.path.exists()


def test_a_work_directory_that_is_not_a_fits_is_left_alone(work, tmp_path, capsys):
    out = tmp_path / "r.zarr"
    mine = tmp_path / "r.zarr.partial"
    mine.mkdir()
    (mine / "notes.txt").write_text("mine")
    refused(capsys, "fit", work / "cap.zarr", "--monitor", work / "monitor.json", "--out", out, *FIT, match="not a fit's work directory")
    assert (mine / "notes.txt").read_text() == "mine"


def srgb(x):
    x = np.clip(x, 0, None)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * x ** (1 / 2.4) - 0.055)


def as_tiff(folder: Path, curve=lambda x: x, planar: bool = False) -> Path:
    """Replace the folder's EXR photos by 16-bit TIFFs (through ``curve``)."""
    for p in sorted(folder.glob("*.exr")):
        img = np.round(np.clip(curve(photo_io.read_photo(p)), 0, 1) * 65535).astype(np.uint16)
        tifffile.imwrite(p.with_suffix(".tif"), np.moveaxis(img, -1, 0) if planar else img, photometric="rgb",
                         planarconfig="separate" if planar else "contig")
        p.unlink()
    return folder


def test_photos_with_a_tone_curve_are_refused(work, tmp_path, capsys):
    tone = as_tiff(photo_copy(work, tmp_path / "srgb"), srgb)
    refused(capsys, "import", tone, "--geometry", tone / "geometry.yaml", "--out", tmp_path / "s.zarr", match="linear")
    assert not (tmp_path / "s.zarr").exists()
    assert run(capsys, "import", tone, "--geometry", tone / "geometry.yaml", "--out", tmp_path / "s.zarr", "--skip-linearity-check")[0] == 0
    linear = as_tiff(photo_copy(work, tmp_path / "linear"), planar=True)  # planar RGB TIFFs read as RGB
    assert run(capsys, "import", linear, "--geometry", linear / "geometry.yaml", "--out", tmp_path / "l.zarr")[0] == 0
    np.testing.assert_allclose(store.open_capture(tmp_path / "l.zarr").photos.values, store.open_capture(work / "cap.zarr").photos.values,
                               atol=1 / 65535)


def test_hdr_exr_is_not_taken_as_saturated(work, tmp_path, capsys):
    no_level = lambda g: g.pop("clip_level")  # a camera's HDR EXR: no clip level unless the user gives one
    hdr = with_geometry(photo_copy(work, tmp_path / "hdr", lambda name, img: img * 4.0), no_level)  # values up to about 2
    assert run(capsys, "import", hdr, "--geometry", hdr / "geometry.yaml", "--out", tmp_path / "h.zarr")[0] == 0
    ds = store.open_capture(tmp_path / "h.zarr")
    assert float(ds.photos.max()) > 1.5 and not bool(ds.clipped.any()) and ds.clipped.attrs["threshold"] is None
    assert run(capsys, "import", hdr, "--geometry", hdr / "geometry.yaml", "--out", tmp_path / "c.zarr", "--clip-level", 1.0)[0] == 0
    assert bool(store.open_capture(tmp_path / "c.zarr").clipped.any())
    tif = with_geometry(as_tiff(photo_copy(work, tmp_path / "tif", lambda name, img: img * 4.0)), no_level)  # clipped at 65535
    assert run(capsys, "import", tif, "--geometry", tif / "geometry.yaml", "--out", tmp_path / "t.zarr", "--skip-linearity-check")[0] == 0
    clipped = store.open_capture(tmp_path / "t.zarr").clipped
    assert clipped.attrs["threshold"] == 1.0 and bool(clipped.any())


def test_pixels_whose_measurements_are_clipped_are_marked_invalid(work, tmp_path, capsys):
    def burn(name, img):
        img = img.copy()
        img[:3, :3] = 5.0  # a 3 x 3 corner over the clip level in every photo
        return img

    folder = photo_copy(work, tmp_path / "burnt", burn)
    assert run(capsys, "import", folder, "--geometry", folder / "geometry.yaml", "--out", tmp_path / "b.zarr", "--clip-level", 4.0)[0] == 0
    rc, out, _ = run(capsys, "fit", tmp_path / "b.zarr", "--monitor", work / "monitor.json", "--out", tmp_path / "r.zarr", *FIT)
    assert rc == 0 and "9 pixel(s) invalid" in out
    res = results.open_result(tmp_path / "r.zarr")
    expected = np.ones((N, N), bool)
    expected[:3, :3] = False
    np.testing.assert_array_equal(res.valid.values, expected)
    textures.export_textures(res, tmp_path / "tex")
    np.testing.assert_array_equal(photo_io.read_photo(tmp_path / "tex" / "valid.exr")[..., 0], expected)


@pytest.mark.parametrize("case", ["black", "constant", "swapped"])
def test_photos_that_carry_no_signal_are_refused(work, tmp_path, capsys, case):
    if case == "swapped":
        folder = photo_copy(work, tmp_path / case)
        (folder / "window.exr").rename(folder / "tmp.exr")
        (folder / "black.exr").rename(folder / "window.exr")
        (folder / "tmp.exr").rename(folder / "black.exr")
        match = "swapped"
    else:
        folder = photo_copy(work, tmp_path / case, lambda name, img: np.full_like(img, 0.0 if case == "black" else 0.3))
        match = "black" if case == "black" else "not brighter"
    refused(capsys, "import", folder, "--geometry", folder / "geometry.yaml", "--out", tmp_path / "x.zarr", match=match)


def test_two_files_for_one_photo_are_refused(work, tmp_path, capsys):
    folder = photo_copy(work, tmp_path / "dup")
    tifffile.imwrite(folder / "window.tif", np.zeros((N, N, 3), np.uint16))
    refused(capsys, "import", folder, "--geometry", folder / "geometry.yaml", "--out", tmp_path / "x.zarr", match="window.exr and window.tif")


def test_a_fresnel_law_no_material_has_is_refused(work, tmp_path, capsys):
    fit = ("fit", work / "cap.zarr", "--monitor", work / "monitor.json", "--out", tmp_path / "r.zarr", *FIT)
    refused(capsys, *fit, "--ior", 0.5, match="--ior: the material's index of refraction")
    refused(capsys, *fit, "--ior", 1.5, "--metal", match="--metal: a metal has no real index")
    assert not (tmp_path / "r.zarr").exists()


def test_a_monitor_calibration_of_another_screen_or_kind_is_refused(work, tmp_path, capsys):
    other = tmp_path / "laptop.json"
    calibration.save_emission(EMISSION, other, setup=laptop().as_dict())
    refused(capsys, "fit", work / "cap.zarr", "--monitor", other, "--out", tmp_path / "r.zarr", *FIT, match="another screen")
    unknown = tmp_path / "unrecorded.json"
    calibration.save_emission(EMISSION, unknown)
    refused(capsys, "fit", work / "cap.zarr", "--monitor", unknown, "--out", tmp_path / "r.zarr", *FIT, match="--force-monitor")
    wrong = tmp_path / "wrong.json"
    wrong.write_text(json.dumps({"kind": "result", "emission": {"c_E": 1, "s_x": 1, "s_y": 1, "m_y": 0}}))
    refused(capsys, "fit", work / "cap.zarr", "--monitor", wrong, "--out", tmp_path / "r.zarr", *FIT, match="not a monitor calibration")
    assert not (tmp_path / "r.zarr").exists()


def test_evaluate_refuses_another_samples_truth(work, tmp_path, capsys):
    store.write(evaluate.truth_result(store.open_capture(work / "cap.zarr"), EMISSION), tmp_path / "truth_fit.zarr")
    refused(capsys, "evaluate", tmp_path / "truth_fit.zarr", "--truth", work / "mix.zarr", "--no-relight", match="fitted from")
    rc, out, _ = run(capsys, "evaluate", tmp_path / "truth_fit.zarr", "--truth", work / "cap.zarr", "--no-relight")
    assert rc == 0 and json.loads(out)["normal_median_deg"] < 0.01 and json.loads(out)["invalid_pixels"] == 0


@pytest.mark.parametrize("chunk", ["clipped/c/0/0/0/0", "a_d/c/0/0/0", "relight/c/0/0/0/0/0"])
def test_a_store_with_a_missing_chunk_is_reported_damaged(work, tmp_path, capsys, chunk):
    damaged = tmp_path / "damaged.zarr"
    shutil.copytree(work / "cap.zarr", damaged)
    (damaged / chunk).unlink()
    name = chunk.split("/")[0]
    refused(capsys, "fit", damaged, "--monitor", work / "monitor.json", "--out", tmp_path / "r.zarr", *FIT, match=f"chunks missing from {name}")


EDITS = {
    "photos": lambda ds: {"photos": np.where((ds.photo_kind.values == 0)[:, None, None, None], 0.0, ds.photos.values)},
    "spectrum": lambda ds: {"spectrum": -ds.spectrum.values},
    "clipped": lambda ds: {"clipped": np.ones(ds.clipped.shape, bool)},
    "relight": lambda ds: {"relight": np.zeros(ds.relight.shape, np.float32)},
    "normal": lambda ds: {"normal": ds.normal.values * np.array([-1.0, -1.0, 1.0])},
}


@pytest.mark.parametrize("edit", [*EDITS, "setup"])
def test_data_verify_catches_any_change_and_names_it(work, tmp_path, edit):
    ds = store.open_capture(work / "cap.zarr")
    doc = {"schema_version": 1, "datasets": [manifest.entry("pynchon", N, 0, manifest.summarize(ds))]}
    (tmp_path / "m.yaml").write_text(yaml.safe_dump(doc))
    shutil.copytree(work / "cap.zarr", tmp_path / f"pynchon_{N}.zarr")
    assert manifest.verify(tmp_path / "m.yaml", tmp_path) == []
    shutil.rmtree(tmp_path / f"pynchon_{N}.zarr")
    setup = {**ds.attrs["setup"], "E": [0.0, -6.0, 7.0]}
    copy_store(work / "cap.zarr", tmp_path / f"pynchon_{N}.zarr", EDITS.get(edit), {"setup": setup} if edit == "setup" else None)
    problems = manifest.verify(tmp_path / "m.yaml", tmp_path)
    named = {p.split("variable ")[1].split()[0] for p in problems if "variable " in p}
    if edit == "setup":
        assert any("attributes differ" in p for p in problems) and not named, problems
    else:
        assert named == {edit}, problems


# --- errors that are messages ------------------------------------------------------------------


@pytest.mark.parametrize("text, match", [("setup: [1, 2", "not valid YAML"), ("", "mapping"), ("- 1\n- 2\n", "mapping"),
                                         ("setup: {T: [[1, 0], [0, 1], [0, 0]], t: [0, 3, 3]}", "lacks 'E'")])
def test_a_malformed_geometry_file_is_one_message(work, tmp_path, capsys, text, match):
    g = tmp_path / "geometry.yaml"
    g.write_text(text)
    refused(capsys, "import", work / "photos", "--geometry", g, "--out", tmp_path / "x.zarr", match=match)


def test_an_unwritable_output_is_refused_before_the_work(work, tmp_path, capsys, monkeypatch):
    (tmp_path / "afile").write_text("")
    from paper_repro.simulate import capture

    monkeypatch.setattr(capture, "simulate", lambda *a, **k: pytest.fail("simulated before checking the output"))
    refused(capsys, "simulate", "mix", "--size", 8, "--out", tmp_path / "afile" / "x.zarr", match="cannot write")
    # a disk that fills up during the write: one line, nothing left behind
    import errno

    def full(*a, **k):
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "x.zarr"))

    monkeypatch.setattr(store.xr.Dataset, "to_zarr", full)
    refused(capsys, "import", work / "photos", "--geometry", work / "photos" / "geometry.yaml", "--out", tmp_path / "x.zarr",
            match="No space left")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


def test_calibrate_checks_its_output_first_and_makes_its_folder(work, tmp_path, capsys, monkeypatch):
    (tmp_path / "afile").write_text("")
    monkeypatch.setattr(calibration, "calibrate_monitor", lambda *a, **k: pytest.fail("calibrated before checking the output"))
    refused(capsys, "calibrate", work / "cap.zarr", "--out", tmp_path / "afile" / "monitor.json", match="cannot write")
    monkeypatch.setattr(calibration, "calibrate_monitor", lambda *a, **k: (EMISSION, {"pixels": 0}))
    assert run(capsys, "calibrate", work / "cap.zarr", "--out", tmp_path / "nodir" / "monitor.json")[0] == 0
    assert calibration.load_emission(tmp_path / "nodir" / "monitor.json") == EMISSION
    refused(capsys, "calibrate", work / "cap.zarr", "--out", work / "photos" / "geometry.yaml", "--overwrite", match="not a monitor calibration")


@pytest.mark.parametrize("change, match", [
    (lambda g: g["setup"].update(T=[[-1, 0], [0, -0.7071067811865476], [0, 0.7071067811865476]]), "faces away"),
    (lambda g: g["setup"].update(t=[0, 3.0, -1.0]), "not above the sample plane"),
    (lambda g: g["setup"].update(E=[0, -6.0, -1.0]), "above the sample plane"),
    (lambda g: g.update(sample={"size_units": 0}), "size_units must be > 0"),
    (lambda g: g.update(sample={"size_units": -1.2}), "size_units must be > 0"),
])
def test_import_checks_the_geometry(work, tmp_path, capsys, change, match):
    folder = with_geometry(photo_copy(work, tmp_path / "p"), change)
    refused(capsys, "import", folder, "--geometry", folder / "geometry.yaml", "--out", tmp_path / "x.zarr", match=match)


@pytest.mark.parametrize("size, match", [(0, ">= 1"), (-4, ">= 1"), (5, "divides")])
def test_per_pixel_size_is_checked(work, tmp_path, capsys, size, match):
    refused(capsys, "fit", work / "cap.zarr", "--monitor", work / "monitor.json", "--out", tmp_path / "r.zarr", "--per-pixel-size", size,
            match=match)


def test_messages_say_what_is_wrong(work, tmp_path, capsys):
    folder = photo_copy(work, tmp_path / "narrow", lambda name, img: img[:, :12])
    assert "12 x 16 pixels; photos must be rectified to the square" in refused(capsys, "import", folder, "--geometry", folder / "geometry.yaml",
                                                                               "--out", tmp_path / "x.zarr")
    folder = photo_copy(work, tmp_path / "cal")
    photo_io.write_exr(folder / "calibration.exr", np.zeros((8, 8, 3)))
    refused(capsys, "import", folder, "--geometry", folder / "geometry.yaml", "--out", tmp_path / "x.zarr", match="calibration.exr: 8 x 8")
    rc, out, _ = run(capsys, "bench", "--help")
    assert rc == 0 and "--size" in out and "--repeat" in out


def test_ctrl_c_stops_a_fit_with_one_line_and_it_resumes(work, tmp_path):
    out = tmp_path / "r.zarr"
    args = ["fit", str(work / "cap.zarr"), "--monitor", str(work / "monitor.json"), "--out", str(out), *FIT]
    # python -m paper_repro with Ctrl-C's usual disposition (a test run in the background inherits SIGINT ignored)
    code = f"import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); from paper_repro.cli import main; sys.exit(main({args!r}))"
    cmd = [sys.executable, "-c", code]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    key = tmp_path / "r.zarr.partial" / "key"  # written once the work directory is set up (after its lock)
    for _ in range(600):
        if key.exists() or proc.poll() is not None:
            break
        time.sleep(0.1)
    assert proc.poll() is None, proc.communicate()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130 and err.strip() == "interrupted; rerun the same command to resume", err
    assert not out.exists() and (tmp_path / "r.zarr.partial" / "key").exists()
    assert subprocess.run(cmd, capture_output=True).returncode == 0 and store.store_kind(out) == "result"
    assert not (tmp_path / "r.zarr.partial").exists()


def test_temporaries_of_killed_runs_are_removed_and_failures_leave_nothing(work, tmp_path, capsys, monkeypatch):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    leftover = tmp_path / f".x.zarr.tmp-{dead.pid}-0123abcd"
    leftover.mkdir()
    alive = tmp_path / f".x.zarr.tmp-{os.getpid()}-0123abcd"  # a write in progress: kept
    alive.mkdir()
    assert run(capsys, "simulate", "paper", "--size", 8, "--out", tmp_path / "x.zarr", "--quiet")[0] == 0
    assert not leftover.exists() and alive.exists()
    refused(capsys, "patterns", "--width", 64, "--height", 36, "--out", tmp_path / "pat", "--frames", -3, match="--frames")
    assert not (tmp_path / "pat").exists()

    def bug(*a, **k):
        raise RuntimeError("a bug")

    monkeypatch.setattr(reconstruction, "fit_pixels", bug)  # where reconstruct looks it up
    with pytest.raises(RuntimeError, match="a bug"):  # a bug keeps its traceback
        cli.main(["fit", str(work / "cap.zarr"), "--monitor", str(work / "monitor.json"), "--out", str(tmp_path / "r.zarr"), *FIT])
    assert not (tmp_path / "r.zarr.partial").exists() and not (tmp_path / "r.zarr").exists()


def test_a_store_missing_an_attribute_is_a_message_and_bugs_keep_their_traceback(work, tmp_path, capsys, monkeypatch):
    res = evaluate.truth_result(store.open_capture(work / "cap.zarr"), EMISSION)
    del res.attrs["emission"]
    res.to_zarr(tmp_path / "r.zarr", zarr_format=3, consolidated=False)
    refused(capsys, "evaluate", tmp_path / "r.zarr", "--truth", work / "cap.zarr", "--no-relight", match="missing attribute 'emission'")
    monkeypatch.setattr(evaluate, "evaluate", lambda *a, **k: {}["no such key"])
    store.write(evaluate.truth_result(store.open_capture(work / "cap.zarr"), EMISSION), tmp_path / "ok.zarr")
    with pytest.raises(KeyError):
        cli.main(["evaluate", str(tmp_path / "ok.zarr"), "--truth", str(work / "cap.zarr")])


def test_a_second_screen_placement_is_simulated_fitted_and_checked(work, tmp_path, capsys):
    """``simulate --screen-azimuth`` / ``--screen-tilt`` and ``fit --placement``: the joint fit
    records the placements and keeps its uncertainty maps; a tilt below the sample plane, a capture
    with the screen in the same place, or another camera's, is refused with one line."""
    second, third = tmp_path / "cap_screen90.zarr", tmp_path / "cap_tilt-25.zarr"
    assert run(capsys, "simulate", "pynchon", "--size", N, "--screen-azimuth", 90, "--noise-seed", 5, "--out", second, "--quiet")[0] == 0
    assert run(capsys, "simulate", "pynchon", "--size", N, "--screen-tilt", -25, "--noise-seed", 6, "--out", third, "--quiet")[0] == 0
    assert store.open_capture(second).attrs["setup"]["name"] == "desktop+screen90"
    assert store.open_capture(third).attrs["setup"]["name"] == "desktop+tilt-25"
    refused(capsys, "simulate", "pynchon", "--size", N, "--screen-tilt", 40, "--out", tmp_path / "low.zarr", "--quiet",
            match="below the sample plane")
    out = tmp_path / "joint.zarr"
    rc, text, _ = run(capsys, "fit", work / "cap.zarr", "--placement", second, "--placement", third, "--monitor", work / "monitor.json",
                      "--out", out, *FIT)
    assert rc == 0, text
    res = results.open_result(out)
    assert [p["name"] for p in res.attrs["placements"]] == ["desktop+screen90", "desktop+tilt-25"] and "placements" in res.attrs["timings_s"]
    assert np.isfinite(res.a_d_std.values).all()
    refused(capsys, "fit", work / "cap.zarr", "--placement", work / "mix.zarr", "--monitor", work / "monitor.json", "--out", tmp_path / "r.zarr",
            *FIT, match="the screen where the capture has it")
    refused(capsys, "fit", work / "cap.zarr", "--placement", second, "--monitor", work / "monitor.json", "--out", second, "--overwrite", *FIT,
            match="input")


def test_the_cli_offers_every_lobe_and_fresnel_mode():
    """The fit's and the relighting's choices are the library's (the parser lists them by hand)."""
    import argparse

    from paper_repro import cli, evaluate, model, render

    sub = next(a for a in cli._parser()._actions if isinstance(a, argparse._SubParsersAction)).choices
    choices = lambda cmd, opt: set(next(a for a in sub[cmd]._actions if opt in a.option_strings).choices)
    assert choices("fit", "--lobe") == set(model.SPECULAR_LOBES)
    assert choices("relight", "--lobe") == set(render.LOBES)
    assert choices("relight", "--fresnel") == set(evaluate.RELIGHT_FRESNEL)
