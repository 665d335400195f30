"""Fixed-size blocks of pixels: one compiled shape for every image size.

JAX compiles a program once per input shape. The fit meets many pixel counts (the coupled
stages' 32 x 32, 64 x 64 and 128 x 128 images, the per-pixel stage's bands, the refitted
subsets), so the per-pixel programs (the geometry terms of Sec. 6, the model's spectra, the
normal equations) run on blocks of :data:`BLOCK` pixels, the last block padded by repeating its
final pixel, and only the programs that couple the pixels (the smoothness priors' solve) are
compiled per image shape. A compilation of the normal equations costs about as much as running
them on a 128 x 128 image for all of a stage's iterations.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

BLOCK = 1024
"""Pixels per block (the per-pixel stage's LM, searches and refits run at this shape too;
measured as fast as one call per band of 16384 pixels)."""


def leading(tree) -> int:
    """The common leading (pixel) axis length of a pytree's arrays."""
    sizes = {np.shape(v)[0] for v in jax.tree.leaves(tree)}
    if len(sizes) != 1:
        raise ValueError(f"the arrays' leading (pixel) axes differ: {sorted(sizes)}")
    return sizes.pop()


def take(tree, idx):
    """Rows ``idx`` of every array of a pytree (gathered by numpy: no compilation per shape)."""
    return jax.tree.map(lambda v: jnp.asarray(np.asarray(v)[idx]), tree)


def padded(idx, block: int = BLOCK) -> np.ndarray:
    """``idx`` (at most ``block`` indices) padded to ``block`` by repeating its last entry."""
    idx = np.asarray(idx)
    if not 0 < len(idx) <= block:
        raise ValueError(f"a block holds 1 to {block} pixels, got {len(idx)}")
    return np.pad(idx, (0, block - len(idx)), mode="edge")


def split(tree, block: int = BLOCK) -> list:
    """The pixels of a pytree cut into blocks of ``block`` (the last padded): a list of pytrees."""
    P = leading(tree)
    return [take(tree, padded(np.arange(i, min(i + block, P)), block)) for i in range(0, P, block)]


def join(parts: list, P: int):
    """Inverse of :func:`split` for outputs: the blocks' arrays concatenated (numpy), the first ``P`` rows."""
    return jax.tree.map(lambda *v: np.concatenate([np.asarray(x) for x in v])[:P], *parts)


def map_blocks(f, tree, block: int = BLOCK):
    """``f`` (a function of one block's pytree, returning arrays with the pixel axis first)
    applied block by block to ``tree``; the outputs joined (numpy)."""
    return join([f(part) for part in split(tree, block)], leading(tree))
