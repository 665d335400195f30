"""paper_repro.accuracy: the accuracy goals applied to a table row."""

import json

from paper_repro import accuracy


def _row(a_d=0.04, grazing=31.0):
    psnr = {"capture": 40.0, "rotated90": 33.0, "grazing": grazing}
    return {"normal_median_deg": 1.0, "normal_p95_deg": 3.0, "a_d_median_rel": a_d, "a_s_median_rel": 0.1,
            "relight_psnr_db": {v: {"min": p} for v, p in psnr.items()}, "truth_psnr_db": psnr,
            "from_truth": {"a_d_median_rel": 0.01, "a_s_median_rel": 0.01, "relight_psnr_db": {v: p + 1 for v, p in psnr.items()}}}


def test_goals_met_and_the_marks():
    assert all(accuracy.goals_met(_row()).values())
    missed = accuracy.goals_met(_row(a_d=0.2, grazing=20.0))
    assert not missed["a_d_median_rel"] and not missed["psnr_new_views_db"] and missed["psnr_capture_db"]
    line = accuracy.format_row("mix", _row(a_d=0.2, grazing=20.0))
    assert "a_d 0.200*" in line and "40.0/33.0/20.0*" in line and "normals 1.000 " in line
    assert "from truth 41.0/34.0/21.0)" in line


def test_a_run_keeps_the_rows_of_other_runs(tmp_path):
    """Rows of an earlier report at the same size stay beside a run's (the placement rows come
    from their own runs); a report of another size is not mixed in."""
    out = tmp_path / "accuracy.json"
    assert accuracy.previous_rows(out, 256) == {}
    rows = {"mix": _row(), "mix+tilt-25+tilt20": _row(grazing=45.0)}
    out.write_text(json.dumps(accuracy.report(rows, 256)))
    assert set(accuracy.previous_rows(out, 256)) == set(rows)
    assert accuracy.previous_rows(out, 128) == {}
    assert accuracy.report(rows, 256)["goals_met"]["mix+tilt-25+tilt20"]["psnr_new_views_db"]
