"""The Principled BSDF tables (core/principled_tables) as the one RGBA32F texture the GLSL twin
``shaders/principled.glsl`` reads: rows 0–31 (E, s5, t6, E_avg) over (r, μ); rows 32–287, columns
0–15, (s, s_lobe) over (r, μ) per IOR slice z."""
from __future__ import annotations

import numpy as np

from ..core.principled_tables import E_SIZE, S_SIZE, tables
from . import textures

WIDTH, HEIGHT = E_SIZE, E_SIZE + S_SIZE * S_SIZE


def lut_pixels():
    """(HEIGHT·WIDTH, 4) float32, row-major (texel (x, y) at row y)."""
    t = tables()
    out = np.zeros((HEIGHT, WIDTH, 4), np.float32)
    out[:E_SIZE, :, 0] = t["E"].T            # tables are [r, μ]; texel x = r, y = μ
    out[:E_SIZE, :, 1] = t["s5"].T
    out[:E_SIZE, :, 2] = t["t6"].T
    out[:E_SIZE, :, 3] = t["E_avg"][None, :]
    s = t["s"].reshape(S_SIZE * S_SIZE, S_SIZE)          # [z·16 + μ, r]
    sl = t["s_lobe"].reshape(S_SIZE * S_SIZE, S_SIZE)
    out[E_SIZE:, :S_SIZE, 0] = s
    out[E_SIZE:, :S_SIZE, 1] = sl
    return out.reshape(-1, 4)


def lut_texture():
    return textures.upload(lut_pixels(), WIDTH, HEIGHT)
