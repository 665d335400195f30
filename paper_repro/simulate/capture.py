"""Whole simulated captures: a sample photographed as the paper does (Sec. 4.3, 8, App. A).

:func:`simulate` renders, for a sample from :mod:`.samples`:

* the 130 capture photos (four phases for the 32 non-zero frequencies of Sec. 8, the window and
  black photos) plus four phases for each held-out verification frequency (the grey dots of
  Fig. 2), and combines them into complex spectra (Sec. 4.3);
* the geometric calibration photo of App. A: a white square on the screen, seen in a mirror
  lying on the sample plane, beside a square marker on white paper;
* ground-truth "photographs" under white disks on black (Fig. 9) from the capture view, from
  views rotated by 90 and 180 degrees (the sample turned on the table: screen and camera rotate
  about it), and from a grazing view (Fig. 10).

Every photo is exposed by :class:`.camera.Camera` at the capture's resolution: below the
camera's 1024 photosites across the sample, each pixel is the mean of the photosites it covers.

The result is an :class:`xarray.Dataset` following :mod:`paper_repro.capture.store`'s capture schema.
"""

from __future__ import annotations

import dataclasses
import math

import dask.array as da
import numpy as np
import xarray as xr
import zarr
from tqdm.auto import tqdm

from ..capture import store
from ..capture.store import PHOTO_KINDS, SCHEMA_VERSION
from ..capture import patterns
from ..capture.setup import PRESETS, SampleGrid, Setup
from . import brdf, display as displays, render, samples
from .camera import Camera

LIGHTS = ((0.0, 0.0, 0.5), (-1.3, 0.5, 0.5), (1.1, -0.6, 0.5))
"""White disks (centre x, y and radius, screen units) for the relighting photos (Fig. 9)."""

VIEWS = ("capture", "rotated90", "rotated180", "grazing")

BLOCK = 16384
"""Pixels rendered and exposed at a time (bounds the memory of large captures)."""

RELIGHT_OMEGA_MAX = 20.0
"""Frequency the local grids resolve for disk and square images (their edges are integrated by
the global grid's exact weights, or to first order where a narrow lobe straddles one)."""


def photo_set(held_out: bool = True) -> render.PhotoSet:
    freqs = patterns.capture_frequencies()[1:]
    if held_out:
        freqs = np.concatenate([freqs, patterns.held_out_frequencies()])
    return render.PhotoSet(tuple(map(tuple, freqs.tolist())), (render.Extra("window"), render.Extra("black")))


def rotated(setup: Setup, degrees: float) -> Setup:
    """The setup seen from a sample turned by ``-degrees`` about its normal (screen and camera
    rotate about the sample by ``degrees``)."""
    a = math.radians(degrees)
    R = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
    return dataclasses.replace(setup, T=R @ setup.T, t=R @ setup.t, E=R @ setup.E, name=f"{setup.name}+rot{degrees:g}")


def grazing(setup: Setup, elevation_deg: float = 15.0) -> Setup:
    """The camera lowered to ``elevation_deg`` above the sample plane, same azimuth and distance."""
    r = np.linalg.norm(setup.E)
    az = math.atan2(setup.E[1], setup.E[0])
    el = math.radians(elevation_deg)
    E = r * np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    return dataclasses.replace(setup, E=E, name=f"{setup.name}+grazing")


def view_setups(setup: Setup) -> dict:
    return {"capture": setup, "rotated90": rotated(setup, 90), "rotated180": rotated(setup, 180), "grazing": grazing(setup)}


def surface_of(sample: samples.Sample) -> tuple[render.Surface, np.ndarray]:
    """Flattened per-pixel ground truth for the renderer, and the unit normals (N, N, 3)."""
    n = sample.size
    pitch = samples.SAMPLE_SIZE / n
    normal = brdf.normals_from_height(sample.height, pitch)
    horizon = samples.horizon_map(sample.height, pitch) if sample.shadowed else np.full((n, n, 8), -np.pi / 2)
    flat = lambda a: np.asarray(a, np.float32).reshape((n * n,) + np.shape(a)[2:])
    surf = render.Surface(flat(sample.a_d), flat(sample.a_s), flat(sample.sigma), flat(sample.gamma), flat(normal),
                          flat(sample.aniso), flat(sample.phi), flat(horizon))
    return surf, normal


def calibration_surface(n: int) -> render.Surface:
    """App. A's calibration scene: a mirror (left) and a black square marker on white paper (right)."""
    X, Y = np.meshgrid((np.arange(n) + 0.5) / n * 2 - 1, -((np.arange(n) + 0.5) / n * 2 - 1))
    mirror = (X < -0.05) & (np.abs(Y) < 0.8) & (X > -0.9)
    ring = (np.maximum(np.abs(X - 0.5), np.abs(Y)) < 0.3) & (np.maximum(np.abs(X - 0.5), np.abs(Y)) > 0.2)
    a_d = np.where(mirror, 0.0, np.where(ring, 0.03, 0.8))
    a_s = np.where(mirror, 1.0, 0.0)
    P = n * n
    f = lambda a: np.asarray(a, np.float32).reshape(P, *np.shape(a)[2:])
    return render.Surface(f(np.repeat(a_d[..., None], 3, -1)), f(np.repeat(a_s[..., None], 3, -1)), np.full(P, 0.002, np.float32),
                          np.full(P, 1.01, np.float32), np.tile(np.float32([0, 0, 1]), (P, 1)), np.ones(P, np.float32),
                          np.zeros(P, np.float32), np.full((P, 8), -np.pi / 2, np.float32))


def simulate(name: str, size: int, seed: int = 0, quad: render.Quadrature = render.Quadrature(), progress: bool = True,
             camera: Camera = Camera(), held_out: bool = True, out=None, overwrite: bool = False,
             setup: Setup | None = None, noise_seed: int | None = None) -> xr.Dataset:
    """Simulate the capture of sample ``name`` at ``size`` x ``size`` pixels (see module doc).

    ``setup``: the screen and camera placement, by default the sample's preset (Sec. 8); the
    relighting views are derived from it (:func:`view_setups`). ``noise_seed``: the camera noise's
    seed, by default derived from ``seed`` (a second capture of the same sample, e.g. with the
    screen elsewhere, takes another one: its noise is then independent).

    Without ``out`` the Dataset is returned in memory. With ``out`` (a path) it is written as a
    capture store atomically (:func:`paper_repro.capture.store.atomic`), the photos and spectra band by
    band of ``store.CHUNK`` rows as they are rendered (memory bounded by one band), and the
    opened store is returned."""

    sample = samples.make(name, size, seed)
    camera = camera.at_size(size)
    setup = PRESETS[sample.setup]() if setup is None else setup
    disp = displays.laptop_display() if sample.setup == "laptop" else displays.desktop_display()
    disp = displays.with_profile(disp, sample.emission)
    material = sample.material
    grid = SampleGrid(samples.SAMPLE_SIZE, size)
    points = grid.points().reshape(-1, 3)
    P = len(points)
    surf, normal = surface_of(sample)
    photos = photo_set(held_out)
    lights = render.PhotoSet((), tuple(render.Extra("disk", l) for l in LIGHTS))
    calib = render.PhotoSet((), (render.Extra("square", (0.0, 0.0, math.pi / setup.aspect / 4)),))
    views = view_setups(setup)
    rng = np.random.default_rng(seed + 1_000_003 if noise_seed is None else noise_seed)
    bar = tqdm(total=P * (2 + len(views)), desc=f"simulate {name} {size}x{size}", unit="px", disable=not progress)
    tick = bar.update
    ambient = camera.ambient * (surf.a_d + 0.05 * surf.a_s)  # constant over the photos: cancels (Sec. 4.3)

    # Relighting and calibration photos (small: kept in memory).
    relight = np.empty((len(views), len(LIGHTS), P, 3), np.float32)
    # disks and squares carry no fine sinusoids: the local grids need not resolve 57 rad per unit
    quad_lit = dataclasses.replace(quad, omega_max=RELIGHT_OMEGA_MAX)
    lw = render.weights_for(lights, disp, quad_lit)
    for v, vs in enumerate(views.values()):
        relight[v] = camera.expose(render.render(surf, points, vs, disp, lights, quad_lit, lw, progress=tick, material=material) + ambient[:, None, :], rng).transpose(1, 0, 2)
    cal = render.render(calibration_surface(size), points, setup, disp, calib, quad_lit, render.weights_for(calib, disp, quad_lit), progress=tick)
    calibration = camera.expose(cal[:, 0, :] + camera.ambient * 0.8, rng)
    del cal

    F = len(photos.frequencies)
    freqs = np.array([(0, 0)] + list(photos.frequencies))
    shape = {"photos": (photos.n_photos, size, size, 3), "spectrum": (len(freqs), size, size, 3, 2), "clipped": (len(freqs), size, size, 3)}
    ds = _dataset(name, sample, size, seed, setup, disp, camera, quad, photos, views, grid, normal, relight, calibration, freqs, shape)
    groups = store.photo_groups(ds)

    weights = render.weights_for(photos, disp, quad)

    def bands(put):
        """Render the capture photos band by band of rows, in blocks of pixels, and ``put`` them."""
        rows = max(1, min(size, store.CHUNK))
        for y0 in range(0, size, rows):
            y1 = min(y0 + rows, size)
            lo, hi = y0 * size, y1 * size
            shots = np.empty((hi - lo, photos.n_photos, 3), np.float32)
            for i in range(lo, hi, BLOCK):
                sl = slice(i, min(i + BLOCK, hi))
                part = render.Surface(*(v[sl] for v in surf))
                rad = render.render(part, points[sl], setup, disp, photos, quad, weights, progress=tick, material=material)
                shots[sl.start - lo : sl.stop - lo] = camera.expose(rad + ambient[sl, None, :], rng)
                del rad
            z = shots[:, : 4 * F].reshape(-1, F, 4, 3)
            Z = np.concatenate([patterns.combine_dc(shots[:, 4 * F], shots[:, 4 * F + 1])[:, None],
                                patterns.combine_phases(z[:, :, 0], z[:, :, 1], z[:, :, 2], z[:, :, 3])], axis=1)  # (B, F+1, 3)
            band = lambda a: a.reshape((y1 - y0, size) + a.shape[1:])
            shots = band(shots).transpose(2, 0, 1, 3)
            put(slice(y0, y1), {"photos": shots, "spectrum": band(np.stack([Z.real, Z.imag], -1).astype(np.float32)).transpose(2, 0, 1, 3, 4),
                                "clipped": store.clipped_measurements(shots, groups)})

    if out is None:
        arrays = {k: np.empty(v, bool if k == "clipped" else np.float32) for k, v in shape.items()}

        def put(ys, parts):
            for k, v in parts.items():
                arrays[k][:, ys] = v

        bands(put)
        bar.close()
        return ds.assign({k: (ds[k].dims, v, ds[k].attrs) for k, v in arrays.items()})

    with store.atomic(out, overwrite) as tmp:
        ds = store.describe(ds)
        ds.to_zarr(tmp, mode="w-", zarr_format=3, encoding=store.encoding(ds), consolidated=False, compute=False)
        group = zarr.open_group(tmp, mode="r+", zarr_format=3)

        def put(ys, parts):
            for k, v in parts.items():
                group[k][:, ys] = v

        bands(put)
    bar.close()
    return store.open_capture(out)


def _dataset(name, sample, size, seed, setup, disp, camera, quad, photos, views, grid, normal, relight, calibration, freqs, shape):
    """The capture Dataset with its photos and spectra still to be filled (lazy zeros)."""

    F = len(photos.frequencies)
    n_capture = len(patterns.capture_frequencies())
    img = lambda a: a.reshape((size, size) + a.shape[1:])
    xs, ys = grid.coordinates()
    kinds = ["phase"] * (4 * F) + ["window", "black"]
    chunks = lambda shp: tuple(min(store.CHUNK, n) if i in (1, 2) else n for i, n in enumerate(shp))
    lazy = {k: da.zeros(v, dtype=bool if k == "clipped" else np.float32, chunks=chunks(v)) for k, v in shape.items()}
    return xr.Dataset(
        {
            "photos": (("photo", "y", "x", "channel"), lazy["photos"]),
            "spectrum": (("frequency", "y", "x", "channel", "part"), lazy["spectrum"]),
            "clipped": store.clipped_variable(lazy["clipped"]),
            "a_d": (("y", "x", "channel"), sample.a_d.astype(np.float32)),
            "a_s": (("y", "x", "channel"), sample.a_s.astype(np.float32)),
            "sigma": (("y", "x"), sample.sigma.astype(np.float32)),
            "gamma": (("y", "x"), sample.gamma.astype(np.float32)),
            "normal": (("y", "x", "component"), normal.astype(np.float32)),
            "height": (("y", "x"), sample.height.astype(np.float32)),
            "aniso": (("y", "x"), sample.aniso.astype(np.float32)),
            "phi": (("y", "x"), sample.phi.astype(np.float32)),
            "relight": (("view", "light", "y", "x", "channel"), relight.reshape(len(views), len(LIGHTS), size, size, 3)),
            "calibration": (("y", "x", "channel"), img(calibration)),
        },
        coords={
            "photo": np.arange(photos.n_photos),
            "photo_kind": ("photo", np.array([PHOTO_KINDS[k] for k in kinds], np.int8)),
            "omega_x": ("photo", np.array([w[0] for w in photos.frequencies for _ in range(4)] + [0, 0], np.int32)),
            "omega_y": ("photo", np.array([w[1] for w in photos.frequencies for _ in range(4)] + [0, 0], np.int32)),
            "phase_k": ("photo", np.array(list(range(4)) * F + [-1, -1], np.int8)),
            "frequency": np.arange(len(freqs)),
            "freq_x": ("frequency", freqs[:, 0].astype(np.int32)),
            "freq_y": ("frequency", freqs[:, 1].astype(np.int32)),
            "held_out": ("frequency", (np.arange(len(freqs)) >= n_capture).astype(np.int8)),
            "x": ("x", xs.astype(np.float32)),
            "y": ("y", ys.astype(np.float32)),
            "channel": np.arange(3),
            "component": np.arange(3),
            "part": np.arange(2),
            "view": np.arange(len(views)),
            "light": np.arange(len(LIGHTS)),
        },
        attrs=capture_attrs(name, sample, size, seed, setup, disp, camera, quad, photos, views),
    )


def capture_attrs(name, sample, size, seed, setup, disp, camera, quad, photos, views) -> dict:
    """The capture's attributes; ``material`` (:meth:`.brdf.Material.as_dict`) only for samples
    outside the default family (Beckmann, Schlick F0 = 0.06, equal lobes)."""
    extra = {} if sample.material == brdf.DEFAULT else {"material": sample.material.as_dict()}
    return {
        "schema_version": SCHEMA_VERSION,
        "kind": "capture",
        "sample": name,
        "description": sample.description,
        "size": size,
        "seed": seed,
        "sample_size_units": samples.SAMPLE_SIZE,
        "units": "photos: camera value in [0, 1] (1 = saturated); x, y: world units (screen half-width = pi); height: world units",
        "setup": setup.as_dict(),
        "display": dataclasses.asdict(disp),
        "camera": dataclasses.asdict(camera),
        "quadrature": {k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(quad).items()},
        "photo_names": photos.names(),
        "views": {k: v.as_dict() for k, v in views.items()},
        "lights": [list(l) for l in LIGHTS],
        "generator": "paper_repro.simulate.capture.simulate",
        **extra,
    }
