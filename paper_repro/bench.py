"""Benchmarks (``make bench``): speed of the analytic model, written to a JSON report.

Run as ``python -m paper_repro.bench [--size 512] [--out figures/benchmark.json]``. Timings
are wall-clock, best of ``--repeat`` runs after a warm-up (compilation excluded); ratios are
measured side by side in the same process. Not a test: machines here are noisy.

Sections of the report:

* ``model``: spectrum, compact Jacobian and full Jacobian of Eq. (10) for ``size**2`` pixels x
  33 frequencies x 3 channels, processed in chunks (goal: spectrum + Jacobian for 512x512
  pixels in <= 2 s on a 2-core CPU); also the compact Jacobian by plain forward-mode AD through
  the whole spectrum, the alternative to :func:`paper_repro.model.geometric_jacobian`'s rule.
* ``simulate``: a whole simulated capture (goals: 256x256 in <= 3 min, 1024x1024 in <= 45
  min, peak memory <= 4 GiB).
* ``analytic_vs_quadrature``: the analytic spectrum against brute-force uniform-grid integration
  of Eq. (9) at matched accuracy (the coarsest grid whose error is <= 1e-3 of the pixel's
  spectral peak, measured against the adaptive reference), per glossiness (paper Sec. 6:
  "several orders of magnitude faster"; goal >= 1000x).
* ``lm_comparison``: the per-pixel LM against optimistix's and jaxopt's (``--lm-pixels``).
* ``fit``: a whole reconstruction, first with an empty compilation cache, then warm (``--fit-capture``;
  goal at 1024 x 1024: <= 120 s with compilation, <= 8 GiB).
* ``fit_placements``: the same with other screen placements fitted jointly (``--fit-placement``), and
  the joint stage's share of the time (:mod:`paper_repro.fit.placements`, this project's extension).
* ``calibrate``: the monitor calibration of App. A at the default 400 pixels, cold, again in the
  same process and warm (``--calibrate-capture``; goals <= 60 s cold, <= 10 s warm).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from . import model
from .fit import FitConfig, initial, lm
from .capture import patterns
from .model import SPECULAR_LOBES, quadrature
from .model.emission import MonitorEmission
from .capture.setup import SampleGrid, desktop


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
            out = jnp.stack(model.geometric_spectra(q, pix, pre.frame))
            return out, out

        return jax.vmap(jax.jacfwd(per_pixel, has_aux=True))(th[:, model.Q], pre.pixels)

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
    ggx = [model.precompute(st, points[c], dtype=jnp.float32, lobe="ggx") for c in chunks]  # FitConfig.lobe = "ggx"
    out["ggx_spectrum_and_compact_jacobian_s"] = _best_time(lambda: [model.geometric_jacobian(theta[c], pre) for c, pre in zip(chunks, ggx)], repeat)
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


def bench_simulate(sample: str, size: int, keep: Path | None = None) -> dict:
    """Wall time and peak memory of one whole simulated capture (all photos, relighting views and
    the calibration photo) written to a store, in a fresh process so that its peak memory is its own.
    The store is kept in folder ``keep`` (as ``SAMPLE_SIZE.zarr``, replacing one there) if given."""

    out = f"{str(keep)!r} + '/{sample}_{size}.zarr'" if keep else "tmp.name + '/c.zarr'"
    code = (
        "import json, resource, tempfile, time\n"
        "from paper_repro.simulate.capture import simulate\n"
        "tmp = tempfile.TemporaryDirectory()\n"
        f"t0 = time.perf_counter(); ds = simulate({sample!r}, {size}, progress=False, out={out}, overwrite=True)\n"
        "print(json.dumps({'seconds': time.perf_counter() - t0, 'photos': ds.sizes['photo'], "
        "'peak_rss_gib': resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20}))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    res = json.loads(out.stdout.strip().splitlines()[-1])
    goal_s = {256: 180.0, 1024: 45 * 60.0}.get(size)
    return {"sample": sample, "size": size, **res, "goal_seconds": goal_s, "goal_peak_rss_gib": 4.0}


def _lm_problem(P: int, seed: int = 5):
    """Model-generated spectra with camera-like noise for P pixels, App. D's guess, the data and priors."""

    rng = np.random.default_rng(seed)
    pts = np.c_[rng.uniform(-0.5, 0.5, (P, 2)), np.zeros(P)]
    pre = model.precompute(desktop(), pts, MonitorEmission(0.67), dtype=jnp.float32)
    theta = model.pack(rng.uniform(0.1, 0.8, (P, 3)), rng.uniform(0.1, 0.9, (P, 3)), np.exp(rng.uniform(np.log(0.01), np.log(0.2), P)),
                       1 + np.exp(rng.normal(-1, 0.5, P)), rng.normal(0, 0.03, (P, 2))).astype(np.float32)
    Z = np.asarray(model.spectrum(jnp.asarray(theta), pre))
    Z = (Z + 5e-4 * (rng.normal(size=Z.shape) + 1j * rng.normal(size=Z.shape))).astype(np.complex64)
    data = lm.make_data(Z, scale=lm.white_dc(pre))
    return pre, data, lm.Priors.of(), jnp.asarray(initial.initial_theta(Z, pre)), theta


def bench_lm(P: int = 4096, steps=(4, 8, 16), repeat: int = 2) -> dict:
    """The per-pixel LM stage on one problem (model-generated data with noise, App. D's start):
    the in-house batched step (:func:`paper_repro.fit.lm.lm_pixels`), optimistix's and jaxopt's
    Levenberg-Marquardt vmapped over pixels, each with the same residual (data x 160 and App. E's
    point priors) and the same iteration budgets. Reported: time, median final cost, and the
    share of pixels within 1% of the best cost any solver found."""

    import optimistix as optx  # lazy: benchmark only


    pre, data, pri, theta0, _ = _lm_problem(P)
    sw = jnp.sqrt(data.w)
    sq = jnp.sqrt(pri.inv_var)

    def residual(th, args):
        pix, Z, s = args
        pre1 = model.Precomputed(jax.tree.map(lambda v: v[None], pix), pre.frame)
        r = (model.spectrum(th[None], pre1, check=False)[0] - Z) * s
        return jnp.concatenate([r.real.ravel(), r.imag.ravel(), (th - pri.mu) * sq])

    args = (pre.pixels, data.Z, sw)
    cost = lambda th: jax.vmap(lambda t, a, b, c: jnp.sum(residual(t, (a, b, c)) ** 2))(th, *args)
    runs = {}
    for n in steps:
        inhouse = jax.jit(lambda th: lm.lm_pixels(th, data, pre, pri, n)[0])
        solver = optx.LevenbergMarquardt(rtol=1e-8, atol=1e-8)
        ox = jax.jit(jax.vmap(lambda th, a, b, c: optx.least_squares(residual, solver, th, args=(a, b, c), max_steps=n, throw=False).value))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import jaxopt  # lazy: benchmark only (it warns on import)

            jo_solver = jaxopt.LevenbergMarquardt(residual_fun=lambda th, a, b, c: residual(th, (a, b, c)), maxiter=n, tol=1e-12)
        jo = jax.jit(jax.vmap(lambda th, a, b, c: jo_solver.run(th, a, b, c).params))
        outs = {"in_house": lambda: inhouse(theta0), "optimistix": lambda: ox(theta0, *args), "jaxopt": lambda: jo(theta0, *args)}
        for name, fn in outs.items():
            runs[(name, n)] = (_best_time(fn, repeat), np.asarray(cost(fn())))
    best = np.min(np.stack([c for _, c in runs.values()]), axis=0)
    rows = [{"solver": k[0], "iterations": k[1], "seconds": t, "median_cost": float(np.median(c)),
             "share_within_1pct_of_best": float(np.mean(c <= best * 1.01 + 1e-6))} for k, (t, c) in runs.items()]
    return {"pixels": P, "rows": rows}


PROCESS_IMPORTS = "from paper_repro import calibration, fit\nfrom paper_repro.capture import store\n"
"""What the code of :func:`bench_fit` and :func:`bench_calibrate` run in their processes imports."""


def _cold_and_warm(code: str) -> tuple[dict, dict]:
    """Run the Python ``code`` (which prints one JSON line last) in two fresh processes sharing an
    empty compilation cache: the first compiles (``cold``), the second loads (``warm``)."""

    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "PAPER_REPRO_JAX_CACHE": cache}
        runs = [subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env) for _ in range(2)]
    for r in runs:
        if r.returncode:
            raise RuntimeError(f"the benchmark's process failed: {(r.stderr.strip().splitlines() or ['(no output)'])[-1]}")
    cold, warm = (json.loads(r.stdout.strip().splitlines()[-1]) for r in runs)
    return cold, warm


def bench_fit(capture: str, monitor: str, per_pixel_size: int | None = None, more=(), lobe: str = FitConfig().lobe) -> dict:
    """Wall time per stage, CPU time and peak memory of a whole reconstruction, in a fresh process
    with an empty compilation cache (compilation included, as the first ``paper-repro fit`` on a
    machine pays it), then once more in another process that finds the programs in the cache
    (``warm``: every later fit of a capture of that size). ``more``: capture stores of other
    screen placements, fitted jointly (:mod:`paper_repro.fit.placements`); ``placements_share`` is
    then the joint stage's part of the total time. ``lobe``: the fit's specular lobe (``FitConfig.lobe``)."""
    code = (
        "import json, resource, time\n"
        + PROCESS_IMPORTS
        + f"ds = store.open_capture({capture!r}); em = calibration.load_emission({monitor!r})\n"
        f"cfg = fit.FitConfig(lobe={lobe!r}{'' if per_pixel_size is None else f', high_res=({per_pixel_size!r}, 4)'})\n"
        + f"more = [store.open_capture(p) for p in {[str(p) for p in more]!r}]\n"
        "res = fit.reconstruct(ds, em, cfg, progress=False, more=more)\n"
        "ru = resource.getrusage(resource.RUSAGE_SELF)\n"
        "print(json.dumps({'timings_s': res.attrs['timings_s'], 'size': ds.sizes['y'], 'stages': res.attrs['stages'], "
        "'cpu_s': ru.ru_utime + ru.ru_stime, 'peak_rss_gib': ru.ru_maxrss / 2**20}))\n"
    )
    cold, warm = _cold_and_warm(code)
    paper = {"coupled": 15 * 60.0, "per_pixel": 90 * 60.0, "upsample": 10 * 60.0, "total": 2 * 3600.0}
    report = {"capture": capture, "lobe": lobe, **cold, "warm": {k: warm[k] for k in ("timings_s", "cpu_s", "peak_rss_gib")},
              "paper_matlab_quad_core_s": paper, "goal_total_s": 120.0 if cold["size"] == 1024 and not more else None, "goal_peak_rss_gib": 8.0}
    if more:
        share = lambda t: t["placements"] / t["total"]
        report.update(placements=[str(p) for p in more], placements_share=share(cold["timings_s"]), warm_placements_share=share(warm["timings_s"]))
    return report


def bench_calibrate(capture: str, n_pixels: int = 400) -> dict:
    """Wall time of the monitor calibration (App. A, :func:`paper_repro.calibration.calibrate_monitor`)
    of a white-paper capture at the default pixel count: in a fresh process with an empty
    compilation cache (``cold``, the first ``paper-repro calibrate`` on a machine), once more in
    the same process (``same_process``), and in another process that finds the compiled programs
    in the cache (``warm``)."""
    code = (
        "import json, time\n"
        + PROCESS_IMPORTS
        + f"ds = store.open_capture({capture!r}); times = []\n"
        "for _ in range(2):\n"
        f"    t = time.perf_counter(); em, rep = calibration.calibrate_monitor(ds, reference_albedo=0.8, n_pixels={n_pixels})\n"
        "    times.append(time.perf_counter() - t)\n"
        "print(json.dumps({'seconds': times, 'pixels': rep['pixels'], 'evaluations': rep['evaluations'], "
        "'jacobian_evaluations': rep['jacobian_evaluations'], 'relative_rms_after': rep['relative_rms_after']}))\n"
    )
    cold, warm = _cold_and_warm(code)
    return {"capture": capture, "pixels": cold["pixels"], "cold_s": cold["seconds"][0], "same_process_s": cold["seconds"][1],
            "warm_s": warm["seconds"][0], "evaluations": cold["evaluations"], "jacobian_evaluations": cold["jacobian_evaluations"],
            "relative_rms_after": cold["relative_rms_after"], "goal_cold_s": 60.0, "goal_warm_s": 10.0}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=512, help="pixels per side for the model throughput")
    ap.add_argument("--chunk", type=int, default=16384, help="pixels per jitted call")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", type=Path, default=Path("figures/benchmark.json"))
    ap.add_argument("--simulate-sizes", type=int, nargs="*", default=[256], help="capture sizes to simulate (1024: about 40 min)")
    ap.add_argument("--simulate-sample", default="pynchon")
    ap.add_argument("--simulate-keep", type=Path, default=None, help="folder to keep the simulated stores in")
    ap.add_argument("--lm-pixels", type=int, default=4096, help="pixels of the LM comparison (0: skip)")
    ap.add_argument("--fit-capture", default=None, help="capture store to reconstruct (e.g. data/pynchon_1024.zarr)")
    ap.add_argument("--fit-monitor", default=None, help="monitor calibration JSON for --fit-capture")
    ap.add_argument("--fit-placement", action="append", default=[], metavar="STORE",
                    help="fit --fit-capture jointly with this capture of another screen placement (repeatable), reported as fit_placements")
    ap.add_argument("--fit-lobe", choices=tuple(SPECULAR_LOBES), default=FitConfig().lobe,
                    help="the fit's specular lobe (FitConfig.lobe); another than the default is reported as fit_LOBE, "
                         "beside the default lobe's fit of the same run")
    ap.add_argument("--calibrate-capture", default=None, help="white-paper capture store to time the monitor calibration on (e.g. data/paper_128.zarr)")
    ap.add_argument("--skip", nargs="*", default=[], choices=["model", "quadrature", "simulate"], help="sections to leave out")
    args = ap.parse_args(argv)
    if args.fit_capture and not args.fit_monitor:
        ap.error("--fit-capture needs --fit-monitor: the monitor calibration JSON of its screen (e.g. results/monitor_desktop_256.json)")
    report = {"machine": {"platform": platform.platform(), "cpus": os.cpu_count(), "jax": jax.__version__, "device": str(jax.devices()[0])}}
    if "model" not in args.skip:
        report["model"] = bench_model(args.size, args.chunk, args.repeat)
    if "quadrature" not in args.skip and "model" in report:
        report["analytic_vs_quadrature"] = bench_quadrature(report["model"]["spectrum_s"] / report["model"]["pixels"])
    if "simulate" not in args.skip:
        report["simulate"] = [bench_simulate(args.simulate_sample, n, args.simulate_keep) for n in args.simulate_sizes]
    if args.lm_pixels:
        report["lm_comparison"] = bench_lm(args.lm_pixels)
    if args.fit_capture:
        other = args.fit_lobe != FitConfig().lobe
        key = ("fit_placements" if args.fit_placement else "fit") + (f"_{args.fit_lobe}" if other else "")
        report[key] = bench_fit(args.fit_capture, args.fit_monitor, more=args.fit_placement, lobe=args.fit_lobe)
        if other:  # its price: the default lobe's fit in the same run
            d = bench_fit(args.fit_capture, args.fit_monitor, more=args.fit_placement)
            report[key]["default_lobe"] = {"total_s": d["timings_s"]["total"], "warm_total_s": d["warm"]["timings_s"]["total"],
                                           "peak_rss_gib": d["peak_rss_gib"]}
    if args.calibrate_capture:
        report["calibrate"] = bench_calibrate(args.calibrate_capture)
    # Merge into an existing report (other benchmarks write their own sections).
    old = json.loads(args.out.read_text()) if args.out.exists() else {}
    old.update(report)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(old, indent=2))
    tmp.replace(args.out)
    if "model" in report:
        m = report["model"]
        print(f"model, {m['pixels']} px x {m['frequencies']} freq x 3 ch: spectrum {m['spectrum_s']:.3f} s, "
              f"+ compact Jacobian {m['spectrum_and_compact_jacobian_s']:.3f} s, + full Jacobian "
              f"{m['spectrum_and_full_jacobian_s']:.3f} s (goal {m['goal_spectrum_and_jacobian_s']:.2f} s); plain AD "
              f"{m['spectrum_and_compact_jacobian_by_plain_autodiff_s']:.3f} s")
    for r in report.get("analytic_vs_quadrature", {}).get("rows", []):
        print(f"sigma={r['sigma']:<5} brute force h={r['grid_spacing']:.4f} ({r['grid_nodes']} nodes, err {r['quadrature_rel_error']:.1e}): "
              f"{r['quadrature_s_per_pixel'] * 1e3:.2f} ms/px vs analytic {r['analytic_s_per_pixel'] * 1e6:.2f} us/px: {r['speedup']:.0f}x")
    for r in report.get("simulate", []):
        print(f"simulate {r['sample']} {r['size']}x{r['size']} ({r['photos']} photos + relighting + calibration): "
              f"{r['seconds']:.0f} s (goal {r['goal_seconds']} s), peak {r['peak_rss_gib']:.2f} GiB (goal 4)")
    for r in report.get("lm_comparison", {}).get("rows", []):
        print(f"LM {r['solver']:<10} {r['iterations']:>2} iterations: {r['seconds']:.2f} s, median cost {r['median_cost']:.3g}, "
              f"{100 * r['share_within_1pct_of_best']:.0f}% of pixels within 1% of the best")
    for key in [k for k in report if k.startswith("fit")]:
        f = report[key]
        for label, r in (("empty compilation cache", f), ("warm compilation cache", f["warm"])):
            print(f"{key} {f['size']}x{f['size']}, {label}: " + ", ".join(f"{k} {v:.1f} s" for k, v in r["timings_s"].items())
                  + f"; peak {r['peak_rss_gib']:.2f} GiB (paper: about 2 h in Matlab on a quad-core laptop)")
        if "default_lobe" in f:
            d = f["default_lobe"]
            print(f"{key}: {f['timings_s']['total'] / d['total_s']:.1f} x the default lobe's fit in the same run "
                  f"({d['total_s']:.1f} s, {d['warm_total_s']:.1f} s cached)")
        if "placements_share" in f:
            print(f"{key}: the joint stage over {1 + len(f['placements'])} screen placements takes {100 * f['placements_share']:.0f} % "
                  f"of the fit ({100 * f['warm_placements_share']:.0f} % warm)")
    if "calibrate" in report:
        c = report["calibrate"]
        print(f"monitor calibration, {c['pixels']} pixels: {c['cold_s']:.1f} s with an empty compilation cache (goal 60 s), "
              f"{c['same_process_s']:.1f} s again in the same process, {c['warm_s']:.1f} s in a process with the cache (goal 10 s)")
    print(f"report written to {args.out}")
    return report


if __name__ == "__main__":
    main()
