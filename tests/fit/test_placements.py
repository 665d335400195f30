"""paper_repro.fit.placements: a second screen placement separates a weak wide lobe from the diffuse
term, which one placement cannot; the joint objective adds the placements' data terms; captures
that are not placements of one camera's view are refused."""

import dataclasses
import json
from pathlib import Path

import jax.numpy as jnp
import numpy as np
import pytest
import xarray as xr

from paper_repro import model
from paper_repro.capture import patterns
from paper_repro.capture.readers import Measurements
from paper_repro.errors import UserError
from paper_repro.fit import FitConfig, lm, placements, uncertainty
from paper_repro.fit.stages import precomputed
from paper_repro.model.emission import MonitorEmission
from paper_repro.capture.setup import Setup, desktop, turned_screen


@pytest.fixture(scope="module")
def two_placements():
    """256 pixels of weak wide lobes over diffuse (a_s 0.03-0.08, sigma 0.15-0.3), the analytic
    model's noisy spectra under the desktop screen and under it turned by 90 degrees."""
    rng = np.random.default_rng(3)
    P = 256
    pts = np.c_[rng.uniform(-0.5, 0.5, (P, 2)), np.zeros(P)]
    pres = tuple(model.precompute(s, pts, MonitorEmission(0.7), dtype=jnp.float32) for s in (desktop(), turned_screen(desktop(), 90.0)))
    theta = model.pack(rng.uniform(0.3, 0.6, (P, 3)), rng.uniform(0.03, 0.08, (P, 3)), rng.uniform(0.15, 0.3, P), rng.uniform(1.2, 1.6, P),
                       rng.normal(0, 0.03, (P, 2))).astype(np.float32)
    datas = []
    for pre in pres:
        Z = np.asarray(model.spectrum(jnp.asarray(theta), pre))
        Z = (Z + 5e-4 * (rng.normal(size=Z.shape) + 1j * rng.normal(size=Z.shape))).astype(np.complex64)
        datas.append(lm.make_data(Z, scale=lm.white_dc(pre)))
    return theta, tuple(datas), pres


def test_a_second_placement_pins_the_diffuse_specular_trade(two_placements):
    """From a start along the trade (a_d 30 % high, a_s 70 % low), LM on one placement stays off;
    on two it finds the albedos. The Laplace error bars of a_d shrink alike."""
    theta, datas, pres = two_placements
    pri = lm.Priors.of()
    start = theta.copy()
    start[:, model.A_D] *= 1.3
    start[:, model.A_S] *= 0.3
    err = lambda t: float(np.median(np.abs(t[:, model.A_D] / theta[:, model.A_D] - 1)))
    one = np.asarray(lm.lm_pixels(jnp.asarray(start), datas[0], pres[0], pri, 20)[0])
    two = np.asarray(lm.lm_pixels(jnp.asarray(start), datas, pres, pri, 20)[0])
    assert err(one) > 0.10 and err(two) < 0.05, (err(one), err(two))
    std = [np.median(uncertainty.laplace(theta, d, p, pri, np.ones((len(theta), 3)))["a_d_std"]) for d, p in ((datas[0], pres[0]), (datas, pres))]
    assert std[1] < 0.3 * std[0], std


def test_the_joint_objective_adds_the_data_terms(two_placements):
    theta, datas, pres = two_placements
    pri = lm.Priors.of()
    prior = np.asarray(lm.prior_cost(jnp.asarray(theta), pri))
    c1, g1, H1 = (np.asarray(v, np.float64) for v in lm.normal_equations(jnp.asarray(theta), datas[0], pres[0], pri))
    c2, g2, H2 = (np.asarray(v, np.float64) for v in lm.normal_equations(jnp.asarray(theta), datas[1], pres[1], pri))
    c, g, H = (np.asarray(v, np.float64) for v in lm.normal_equations(jnp.asarray(theta), datas, pres, pri))
    np.testing.assert_allclose(c, c1 + c2 - prior, rtol=1e-4)
    np.testing.assert_allclose(H, H1 + H2 - np.diag(np.asarray(pri.inv_var)), rtol=1e-4, atol=1e-3)
    g_prior = (theta - np.asarray(pri.mu)) * np.asarray(pri.inv_var)
    np.testing.assert_allclose(g, g1 + g2 - g_prior, rtol=1e-4, atol=1e-3)
    np.testing.assert_allclose(np.asarray(lm.pixel_costs(jnp.asarray(theta), datas, pres, pri)), c, rtol=1e-4)
    with pytest.raises(ValueError, match="tuples of equal length"):
        lm.normal_equations(jnp.asarray(theta), datas, pres[:1], pri)
    # the searches' exact albedos minimise the joint cost for the given lobe and normal
    t, cost = (np.asarray(v) for v in lm.best_albedos(jnp.asarray(theta[:, model.Q]), datas, pres, pri))
    np.testing.assert_allclose(cost, np.asarray(lm.pixel_costs(jnp.asarray(t), datas, pres, pri)), rtol=1e-3)
    assert np.all(cost <= c * (1 + 1e-4))
    energy = [np.sum(np.asarray(d.w) * np.abs(np.asarray(d.Z)) ** 2, axis=(1, 2)) for d in datas]
    left = [f * e for f, e in zip((np.asarray(lm.data_fraction(jnp.asarray(theta), d, p)) for d, p in zip(datas, pres)), energy)]
    np.testing.assert_allclose(np.asarray(lm.data_fraction(jnp.asarray(theta), datas, pres)), sum(left) / sum(energy), rtol=1e-4)


def test_refine_stops_each_pixel_once_it_has_converged():
    """The joint LM runs in rounds of ``placements.ROUND`` steps: with an infinite tolerance every
    pixel stops after the first round (the result of one round, exactly); with the default one it
    ends where the pixels that never stop end (the a_d-a_s trade resolved alike)."""
    rng = np.random.default_rng(4)
    n, em = 12, MonitorEmission(0.7)
    g = np.linspace(-0.4, 0.4, n)
    points = np.stack(np.broadcast_arrays(g[None, :], g[:, None], 0.0 * g[:, None]), -1)
    theta = model.pack(rng.uniform(0.3, 0.6, (n * n, 3)), rng.uniform(0.03, 0.08, (n * n, 3)), rng.uniform(0.15, 0.3, n * n),
                       rng.uniform(1.2, 1.6, n * n), rng.normal(0, 0.03, (n * n, 2))).astype(np.float32)
    ms = []
    for setup in (desktop(), turned_screen(desktop(), 90.0)):
        m = Measurements(np.zeros(0), np.zeros(0), points, patterns.capture_frequencies(), setup)
        Z = np.asarray(model.spectrum(jnp.asarray(theta), precomputed(m, em, FitConfig())))
        Z = (Z + 5e-4 * (rng.normal(size=Z.shape) + 1j * rng.normal(size=Z.shape))).astype(np.complex64)
        ms.append(m._replace(Z=Z.reshape(n, n, *Z.shape[1:]), mask=np.ones(Z.shape, bool).reshape(n, n, *Z.shape[1:])))
    start = theta.copy()
    start[:, model.A_D] *= 1.3
    start[:, model.A_S] *= 0.3
    run = lambda iterations, tolerance: placements.refine(ms, start, iterations, em, FitConfig(placement_tolerance=tolerance), rows=n)
    np.testing.assert_array_equal(run(3 * placements.ROUND, np.inf), run(placements.ROUND, 0.0))
    err = lambda t: float(np.median(np.abs(t[:, model.A_D] / theta[:, model.A_D] - 1)))
    stopping, never = run(60, FitConfig().placement_tolerance), run(60, -np.inf)
    assert err(stopping) < 0.05 and abs(err(stopping) - err(never)) < 0.01, (err(stopping), err(never))


def _capture(setup, n=4, shift=0.0):
    c = np.arange(n) + shift
    return xr.Dataset(coords={"x": c, "y": -c}, attrs={"setup": setup.as_dict()})


def test_only_a_moved_screen_makes_a_placement():
    base = _capture(desktop())
    placements.check_placements(base, [_capture(turned_screen(desktop(), 90.0))])
    cases = {"the screen where the capture has it": _capture(desktop()),
             "only the screen may move": _capture(dataclasses.replace(turned_screen(desktop(), 90.0), E=desktop().E * 1.1)),
             "pixels": _capture(turned_screen(desktop(), 90.0), n=5),
             "another part of the sample plane": _capture(turned_screen(desktop(), 90.0), shift=0.5),
             "another screen": _capture(dataclasses.replace(turned_screen(desktop(), 90.0), aspect=1.6))}
    for message, other in cases.items():
        with pytest.raises(UserError, match=message):
            placements.check_placements(base, [other])


def test_the_joint_stage_restarts_what_it_leaves_unexplained():
    """A 6 x 6 patch of MIX at 256 (its three captures stored in ``tests/data``: the screen in
    place, tilted 25 degrees towards the normal and 20 away), started at the one-placement fit:
    at a mirror stripe's steep edge (a_s 0.9, sigma 0.006, n_y -0.22) the capture's mirror
    direction misses the screen, and that fit has a_s near 0. The tilted screen shows the lobe,
    yet the joint LM alone leaves two pixels without it; the restarts of the joint stage find all."""
    f = np.load(Path(__file__).resolve().parents[1] / "data" / "mix_256_tilted_patch.npz")
    ms = [Measurements(f[f"Z{k}"], f[f"mask{k}"], f["points"], f["frequencies"], Setup.from_dict(json.loads(str(f[f"setup{k}"]))))
          for k in range(3)]
    emission = MonitorEmission(**json.loads(str(f["emission"])))
    a_s_error = lambda cfg: np.abs(placements.refine(ms, f["start"], 60, emission, cfg, rows=6)[:, model.A_S] - f["truth"][:, model.A_S]).max(-1)
    assert np.sort(a_s_error(FitConfig(refit_fraction=None)))[-2] > 0.5
    assert a_s_error(FitConfig()).max() < 0.05


def test_facing_drops_the_captures_a_steep_facet_sees_below_its_tangent_plane():
    """Three pixels at the sample's centre, the screen in place (A), tilted 25 degrees towards the
    normal (B) and 20 away (C): flat, a facet sloping away from the screen (n_y/n_z = -0.6: A and
    C partly below its tangent plane, B not) and a steeper one (-3: every screen partly below)."""
    setups = [desktop(), turned_screen(desktop(), 0.0, -25.0), turned_screen(desktop(), 0.0, 20.0)]
    pts = np.zeros((1, 3, 3))
    ms = [Measurements(np.zeros((1, 3, 2, 3), np.complex64), np.ones((1, 3, 2, 3), bool), pts, np.zeros((2, 2)), s) for s in setups]
    slopes = np.array([[0.0, 0.0], [0.0, -0.6], [0.0, -3.0]])
    theta = np.asarray(model.pack(np.zeros((3, 3)), np.zeros((3, 3)), np.full(3, 0.1), np.full(3, 1.3), slopes))
    n = np.asarray(model.unpack(jnp.asarray(theta))[4])
    below = np.stack([placements.below_horizon(m, n) for m in ms])
    assert below[:, 0].max() == 0 and below[1, 1] == 0 and min(below[0, 1], below[2, 1]) > 0.1 and below[:, 2].min() > 0.5
    kept = np.stack([m.mask[0, :, 0, 0] for m in placements.facing(ms, theta, FitConfig())])
    np.testing.assert_array_equal(kept, [[True, False, True], [True, True, True], [True, False, True]])
    assert all(m.mask.all() for m in placements.facing(ms, theta, FitConfig(horizon_fraction=None)))
