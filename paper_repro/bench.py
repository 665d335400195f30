"""Benchmarks (``make bench``): speed of the analytic model, written to a JSON report.

Run as ``python -m paper_repro.bench [--size 512] [--out figures/benchmark.json]``. Timings
are wall-clock, best of ``--repeat`` runs after a warm-up (compilation excluded); ratios are
measured side by side in the same process. Not a test: machines here are noisy.

Sections of the report:

* ``model``: spectrum, compact Jacobian and full Jacobian of Eq. (10) for ``size**2`` pixels x
  33 frequencies x 3 channels, processed in chunks (issue goal: spectrum + Jacobian for 512x512
  pixels in <= 2 s on a 2-core CPU); also the compact Jacobian by plain forward-mode AD through
  the whole spectrum, the alternative to :func:`paper_repro.model.geometric_jacobian`'s rule.
* ``simulate``: a whole simulated capture (issue goals: 256x256 in <= 3 min, 1024x1024 in <= 45
  min, peak memory <= 4 GiB).
* ``analytic_vs_quadrature``: the analytic spectrum against brute-force uniform-grid integration
  of Eq. (9) at matched accuracy (the coarsest grid whose error is <= 1e-3 of the pixel's
  spectral peak, measured against the adaptive reference), per glossiness (paper Sec. 6:
  "several orders of magnitude faster"; goal >= 1000x).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from . import model, patterns, quadrature
from .setup import SampleGrid, desktop


def _best_time(fn, repeat: int) -> float:
    jax.block_until_ready(fn())  # warm-up / compile
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        jax.block_until_ready(fn())
        best = min(best, time.perf_counter() - t0)
    return best


def random_theta(n: int, seed: int = 0) -> np.ndarray:
    """Plausible unknowns: albedos in [0, 1], sigma log-uniform in [0.004, 0.3], gamma - 1 around
    e^-1 (App. E's prior mean), normals with 0.1 spread (App. E's prior)."""
    rng = np.random.default_rng(seed)
    return model.pack(
        rng.uniform(0, 1, (n, 3)),
        rng.uniform(0, 1, (n, 3)),
        np.exp(rng.uniform(np.log(0.004), np.log(0.3), n)),
        1 + np.exp(rng.normal(-1, 0.5, n)),
        rng.normal(0, 0.1, (n, 2)),
    )


def bench_model(size: int, chunk: int, repeat: int) -> dict:
    st = desktop()
    points = SampleGrid(1.2, size).points().reshape(-1, 3)
    n = len(points)
    theta = jnp.asarray(random_theta(n), dtype=jnp.float32)
    chunks = [slice(i, min(i + chunk, n)) for i in range(0, n, chunk)]
    t0 = time.perf_counter()
    pres = [model.precompute(st, points[c], dtype=jnp.float32) for c in chunks]
    jax.block_until_ready(pres)
    t_pre = time.perf_counter() - t0

    def run(fn):
        return lambda: [fn(theta[c], pre) for c, pre in zip(chunks, pres)]

    @jax.jit
    def autodiff_jacobian(th, pre):  # the alternative: forward-mode AD through the whole spectrum
        def per_pixel(q, pix):
            out = jnp.stack(model._geometric_spectra(q, pix, pre.frame))
            return out, out

        return jax.vmap(jax.jacfwd(per_pixel, has_aux=True))(th[:, 6:], pre.pixels)

    out = {
        "pixels": n,
        "frequencies": int(pres[0].frame.omega.shape[0]),
        "channels": 3,
        "chunk": chunk,
        "dtype": "float32",
        "precompute_s": t_pre,
        "spectrum_s": _best_time(run(model.spectrum), repeat),
        "spectrum_and_compact_jacobian_s": _best_time(run(model.geometric_jacobian), repeat),
        "spectrum_and_full_jacobian_s": _best_time(run(model.spectrum_and_jacobian), repeat),
        "spectrum_and_compact_jacobian_by_plain_autodiff_s": _best_time(run(autodiff_jacobian), repeat),
    }
    out["goal_spectrum_and_jacobian_s"] = 2.0 * n / 512**2
    out["pixels_per_s_spectrum"] = n / out["spectrum_s"]
    return out


def bench_quadrature(per_pixel_analytic_s: float, n_pixels: int = 8, tol: float = 1e-3) -> dict:
    st = desktop()
    omega = patterns.capture_frequencies()
    rng = np.random.default_rng(1)
    rows = []
    for sigma in (0.01, 0.03, 0.1, 0.3):
        pts = np.c_[rng.uniform(-0.5, 0.5, (n_pixels, 2)), np.zeros(n_pixels)]
        thetas = model.pack(rng.uniform(0.2, 0.8, (n_pixels, 3)), rng.uniform(0.1, 0.5, (n_pixels, 3)), sigma, 1.5, rng.normal(0, 0.05, (n_pixels, 2)))
        with jax.enable_x64(True):
            refs = [np.asarray(quadrature.adaptive_spectrum(th, p, st, omega)) for th, p in zip(thetas, pts)]
            pre = model.precompute(st, pts, dtype=jnp.float64)
            Za = np.asarray(model.spectrum(thetas, pre))
        err_analytic = max(np.abs(z - r).max() / np.abs(r).max() for z, r in zip(Za, refs))
        h = 0.8
        while True:
            thetas32 = jnp.asarray(thetas, jnp.float32)
            Zu = np.asarray(quadrature.uniform_spectrum(thetas32, pts, st, omega, h))
            err = max(np.abs(z - r).max() / np.abs(r).max() for z, r in zip(Zu, refs))
            if err <= tol or h < 0.003:
                break
            h /= 2
        t = _best_time(lambda: quadrature.uniform_spectrum(thetas32, pts, st, omega, h), 3) / n_pixels
        xs, ys = quadrature.uniform_axes(st, h)
        rows.append({
            "sigma": sigma, "gamma": 1.5, "grid_spacing": h, "grid_nodes": int(len(xs) * len(ys)),
            "quadrature_rel_error": float(err), "analytic_rel_error_float64": float(err_analytic),
            "quadrature_s_per_pixel": t, "analytic_s_per_pixel": per_pixel_analytic_s,
            "speedup": t / per_pixel_analytic_s,
        })
    return {"tolerance": tol, "rows": rows, "min_speedup": min(r["speedup"] for r in rows), "goal_speedup": 1000.0}


def bench_simulate(sample: str, size: int) -> dict:
    """Wall time and peak memory of one whole simulated capture (all photos, relighting views and
    the calibration photo) written to a store, in a fresh process so that its peak memory is its own."""
    import subprocess
    import sys

    code = (
        "import json, resource, tempfile, time\n"
        "from paper_repro.simulate.capture import simulate\n"
        "tmp = tempfile.TemporaryDirectory()\n"
        f"t0 = time.perf_counter(); ds = simulate({sample!r}, {size}, progress=False, out=tmp.name + '/c.zarr')\n"
        "print(json.dumps({'seconds': time.perf_counter() - t0, 'photos': ds.sizes['photo'], "
        "'peak_rss_gib': resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20}))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    res = json.loads(out.stdout.strip().splitlines()[-1])
    goal_s = {256: 180.0, 1024: 45 * 60.0}.get(size)
    return {"sample": sample, "size": size, **res, "goal_seconds": goal_s, "goal_peak_rss_gib": 4.0}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=512, help="pixels per side for the model throughput")
    ap.add_argument("--chunk", type=int, default=16384, help="pixels per jitted call")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", type=Path, default=Path("figures/benchmark.json"))
    ap.add_argument("--simulate-sizes", type=int, nargs="*", default=[256], help="capture sizes to simulate (1024: about 40 min)")
    ap.add_argument("--simulate-sample", default="pynchon")
    args = ap.parse_args(argv)
    report = {
        "machine": {"platform": platform.platform(), "cpus": os.cpu_count(), "jax": jax.__version__, "device": str(jax.devices()[0])},
        "model": bench_model(args.size, args.chunk, args.repeat),
    }
    per_pixel = report["model"]["spectrum_s"] / report["model"]["pixels"]
    report["analytic_vs_quadrature"] = bench_quadrature(per_pixel)
    report["simulate"] = [bench_simulate(args.simulate_sample, n) for n in args.simulate_sizes]
    # Merge into an existing report (other benchmarks write their own sections).
    old = json.loads(args.out.read_text()) if args.out.exists() else {}
    old.update(report)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(old, indent=2))
    tmp.replace(args.out)
    m, q = report["model"], report["analytic_vs_quadrature"]
    print(f"model, {m['pixels']} px x {m['frequencies']} freq x 3 ch: spectrum {m['spectrum_s']:.3f} s, "
          f"+ compact Jacobian {m['spectrum_and_compact_jacobian_s']:.3f} s, + full Jacobian "
          f"{m['spectrum_and_full_jacobian_s']:.3f} s (goal {m['goal_spectrum_and_jacobian_s']:.2f} s); plain AD "
          f"{m['spectrum_and_compact_jacobian_by_plain_autodiff_s']:.3f} s")
    for r in q["rows"]:
        print(f"sigma={r['sigma']:<5} brute force h={r['grid_spacing']:.4f} ({r['grid_nodes']} nodes, err {r['quadrature_rel_error']:.1e}): "
              f"{r['quadrature_s_per_pixel'] * 1e3:.2f} ms/px vs analytic {r['analytic_s_per_pixel'] * 1e6:.2f} us/px: {r['speedup']:.0f}x")
    for r in report["simulate"]:
        print(f"simulate {r['sample']} {r['size']}x{r['size']} ({r['photos']} photos + relighting + calibration): "
              f"{r['seconds']:.0f} s (goal {r['goal_seconds']} s), peak {r['peak_rss_gib']:.2f} GiB (goal 4)")
    print(f"report written to {args.out}")
    return report


if __name__ == "__main__":
    main()
