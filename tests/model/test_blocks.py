"""paper_repro.model.blocks: fixed-size pixel blocks."""

import numpy as np
import pytest

from paper_repro import model
from paper_repro.fit import lm
from paper_repro.model import blocks


def test_split_pads_the_last_block_and_join_inverts_it():
    tree = (np.arange(10.0), {"b": np.arange(20.0).reshape(10, 2)})
    parts = blocks.split(tree, block=4)
    assert [np.shape(p[0])[0] for p in parts] == [4, 4, 4]
    np.testing.assert_array_equal(parts[-1][0], [8.0, 9.0, 9.0, 9.0])  # padded with the last pixel
    back = blocks.join(parts, 10)
    np.testing.assert_array_equal(back[0], tree[0])
    np.testing.assert_array_equal(back[1]["b"], tree[1]["b"])


def test_map_blocks_equals_the_whole_array():
    x = np.random.default_rng(0).normal(size=(7, 3))
    np.testing.assert_allclose(blocks.map_blocks(lambda b: b**2, x, block=3), x**2)


def test_bad_blocks_are_refused():
    with pytest.raises(ValueError, match="leading"):
        blocks.leading((np.zeros(3), np.zeros(4)))
    with pytest.raises(ValueError, match="block holds"):
        blocks.padded(np.arange(5), block=4)


def test_precompute_in_blocks_equals_one_call():
    """model.precompute runs its geometry terms in blocks: the same numbers as unblocked."""
    import jax.numpy as jnp

    from paper_repro.model.emission import MonitorEmission
    from paper_repro.capture.setup import desktop

    setup, emission = desktop(), MonitorEmission(0.7)
    g = np.linspace(-0.5, 0.5, 40)
    pts = np.stack(np.meshgrid(g, g, [0.0]), -1).reshape(-1, 3)  # 1600 points: two blocks, the second padded
    pre = model.precompute(setup, pts, emission)
    x0, d = setup.foot(pts)
    frame = pre.frame
    we, K = model.geometry_terms(*(jnp.asarray(v) for v in (pts, x0, d)), frame, setup.aspect, emission.as_array())
    np.testing.assert_allclose(np.asarray(pre.pixels.K), np.asarray(K), rtol=1e-12, atol=1e-14)
    assert pre.pixels.K.shape[0] == 1600 and lm.white_dc(pre).shape == (1600,)
