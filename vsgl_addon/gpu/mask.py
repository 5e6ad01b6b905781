"""The tiles' VSGL keep mask on the GPU: what the culling kernel writes (gpu/cull.py) and the
culled shading kernel reads (gpu/shade.py), or the numpy backend's decision uploaded."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import textures


@dataclass
class Mask:
    """The tiles' keep bits on the GPU: ``words`` mask texels (64 VSGLs each) per tile, tile t's
    word q at ``TAB_AT(t·words + q, 0, width, height)``."""
    texture: object
    width: int
    height: int
    words: int
    tiles_x: int


def mask_words(k):
    """Mask texels per tile for ``k`` VSGLs (64 VSGLs, four 16-bit words, a texel)."""
    return max(1, -(-int(k) // 64))


def mask_texture(tc):
    """Upload a :class:`core.culling.TileCulling`'s keep mask (the numpy backend's decision)."""
    words = tc.mask_words()
    tex, w, h = textures.pack_table([words.reshape(-1, 4)])   # word i at TAB_AT(i, 0, w, h)
    return Mask(tex, w, h, words.shape[1], tc.tiles[0])


def unpack_mask(words, n_tiles, k):
    """(n_tiles, K) bool keep mask of ``n_tiles·⌈K/64⌉`` mask texels (float32 16-bit words)."""
    q = mask_words(k)
    vals = np.asarray(words[:n_tiles * q], np.float64).astype(np.uint32).reshape(n_tiles, q, 4)
    bits = (vals[..., None] >> np.arange(16, dtype=np.uint32)) & 1
    return bits.reshape(n_tiles, q * 64)[:, :k].astype(bool)
