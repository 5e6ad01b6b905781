"""The frame's results as pass arrays: Depth and Normal of the camera raster, the indirect and
direct passes, and the culling statistics."""
from __future__ import annotations

import numpy as np

from ..core import culling, shading


def surface_passes(pos, nrm, valid, snapshot, origin):
    """(Depth, Normal, covered pixel count) of the camera raster; positions are frame-local."""
    n = valid.shape[0]
    depth = np.full((n, 1), 1e10, np.float32)
    normal = np.zeros((n, 3), np.float32)
    cam = snapshot.camera
    eye = (cam["position"] - origin).astype(np.float32)
    depth[valid, 0] = (pos[valid] - eye) @ np.asarray(cam["forward"], np.float32)
    normal[valid] = nrm[valid]
    return depth, normal, int(valid.sum())


class Passes(dict):
    """Pass arrays by name. ``Combined`` and ``VSGL Indirect`` are formed from the diffuse and
    glossy passes on access and not stored, so a 4K frame never holds every pass at once."""

    def __missing__(self, key):
        if key not in ("Combined", "VSGL Indirect") or "VSGL Diffuse" not in self:
            raise KeyError(key)
        total = self["VSGL Diffuse"] + self["VSGL Glossy"]
        if key == "VSGL Indirect":
            return total
        combined = np.ones((total.shape[0], 4), np.float32)
        combined[:, :3] = total
        return combined

    def get(self, key, default=None):
        try:
            return self[key]
        except KeyError:
            return default


def passes(diffuse, glossy, surface, w, h, extra=None):
    """Pass arrays (w·h, channels), float32, rows bottom-to-top; ``surface`` is
    :func:`surface_passes` of the camera raster, or None (no camera); ``extra``: the direct
    path's ``VSGL Direct`` and ``Combined`` (stored: they replace the derived Combined)."""
    if surface is None:
        depth, normal = np.full((w * h, 1), 1e10, np.float32), np.zeros((w * h, 3), np.float32)
    else:
        depth, normal, _ = surface
    return Passes({"VSGL Diffuse": np.asarray(diffuse, np.float32), "VSGL Glossy": np.asarray(glossy, np.float32),
                   "Depth": depth, "Normal": normal, **(extra or {})})


def culling_stats(tiles):
    """A frame's tile culling in its statistics: the share of pairs it would keep, the share
    shaded (all where culling was not worth it), the per-pixel error bound and L_ref."""
    used = culling.worth_it(tiles)
    return {"cull_would_keep": tiles.kept_fraction, "kept_pairs": tiles.kept_fraction if used else 1.0,
            "cull_error_bound": float(tiles.error_bound.max(initial=0.0)) if used else 0.0,
            "cull_reference": tiles.reference}
