"""paper_repro.bench: the timed processes of the fit and calibration benchmarks import what they
use, and a failing process is reported with its error."""

import pytest

from paper_repro import bench


def test_the_benchmark_processes_import_the_library():
    namespace = {}
    exec(bench.PROCESS_IMPORTS, namespace)
    assert {"calibration", "fit", "store"} <= set(namespace)
    assert callable(namespace["store"].open_capture) and callable(namespace["fit"].reconstruct)


def test_a_failing_benchmark_process_says_why(tmp_path):
    with pytest.raises(RuntimeError, match="no store at .*missing.zarr"):
        bench.bench_calibrate(str(tmp_path / "missing.zarr"))


def test_a_fit_benchmark_without_its_monitor_is_a_usage_error(tmp_path, capsys):
    with pytest.raises(SystemExit):
        bench.main(["--skip", "model", "quadrature", "simulate", "--lm-pixels", "0", "--fit-capture", str(tmp_path / "c.zarr"),
                    "--out", str(tmp_path / "b.json")])
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert "--fit-capture needs --fit-monitor" in err and not (tmp_path / "b.json").exists()
