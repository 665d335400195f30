"""paper_repro.accuracy: the accuracy goals applied to a table row."""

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
