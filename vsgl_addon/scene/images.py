"""Blender images as the scene-linear pixel arrays Cycles interpolates (scene/image.cpp)."""
from __future__ import annotations

import numpy as np


def _srgb_to_linear(c):
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def image_pixels(img, *, keep_srgb):
    """Scene-linear, alpha-associated RGBA float32 pixels of an image (rows bottom-to-top, as
    ``image.pixels``), as Cycles holds them for interpolation (scene/image.cpp): byte images tagged
    sRGB (or another display space) are decoded — but with ``keep_srgb`` 8-bit sRGB pixels stay
    encoded, for the material raster to decode after interpolation as Cycles does
    (scene/nodes/image.ImageRef.srgb_bytes); the world, read per pixel, takes them decoded. Non-Color,
    Raw and linear spaces are read as they are; float images are already scene linear. Straight
    alpha is associated; Channel Packed keeps colour and alpha apart; alpha mode None reads alpha 1."""
    w, h = img.size
    if w == 0 or h == 0:
        return np.array([[[1.0, 0.0, 1.0, 1.0]]], np.float32)       # Cycles' missing-image magenta
    px = np.empty(w * h * img.channels, np.float32)
    img.pixels.foreach_get(px)
    px = px.reshape(h, w, img.channels)
    if img.channels < 4:
        grey = img.channels < 3
        rgb = np.repeat(px[..., :1], 3, -1) if grey else px[..., :3]
        a = px[..., 1:2] if img.channels == 2 else np.ones((h, w, 1), np.float32)
        px = np.concatenate([rgb, a], -1)
    px = px.copy()
    cs = img.colorspace_settings.name
    if not img.is_float and not (keep_srgb and cs == "sRGB") and not _is_linear_space(cs):
        px[..., :3] = _srgb_to_linear(px[..., :3])
    if img.alpha_mode == "NONE":
        px[..., 3] = 1.0
    elif img.alpha_mode == "STRAIGHT" and not img.is_float:
        px[..., :3] *= px[..., 3:4]
    return px.astype(np.float32)


def _is_linear_space(name):
    """Colour spaces whose byte values are read as they are (other display spaces: as sRGB)."""
    n = name.lower()
    return n in ("non-color", "raw", "generic data") or "linear" in n or n.startswith("aces")
