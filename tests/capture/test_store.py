"""paper_repro.capture.store: stores that xarray users can open as they are, with CF-style attributes."""

import warnings

import numpy as np
import pytest
import xarray as xr

from paper_repro.capture import store


@pytest.fixture(scope="module")
def capture(tmp_path_factory):
    from paper_repro.simulate.capture import simulate

    path = tmp_path_factory.mktemp("store") / "paper_8.zarr"
    simulate("paper", 8, progress=False, out=path)
    return path


def test_a_plain_open_zarr_reads_a_store_without_warnings(capture):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ds = xr.open_zarr(capture)
    assert ds.attrs["kind"] == "capture" and ds.attrs[store.COMPLETE_CHUNKS]
    assert float(ds.spectrum.isel(frequency=0, part=0).mean().compute()) > 0  # dask-backed, computed lazily


def test_variables_and_coordinates_carry_cf_units_and_long_names(capture):
    ds = xr.open_zarr(capture)
    for name in ("photos", "spectrum", "a_d", "a_s", "sigma", "gamma", "normal", "relight", "calibration"):
        assert ds[name].attrs["units"] == "1" and ds[name].attrs["long_name"], name
    assert "units" not in ds.clipped.attrs and ds.clipped.attrs["threshold"] == store.CLIP_LEVEL
    metres = ds.attrs["setup"]["meters_per_unit"]
    assert ds.x.attrs["units"] == ds.height.attrs["units"] == f"{metres:.6g} m"
    assert ds.freq_x.attrs["units"] == f"rad/({metres:.6g} m)"
    assert ds.channel.attrs["flag_meanings"] == "R G B" and list(ds.channel.values) == [0, 1, 2]
    np.testing.assert_array_equal(ds.channel.attrs["flag_values"], [0, 1, 2])
