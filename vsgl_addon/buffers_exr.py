"""The frame's VSGL inputs — camera G-buffer and every RSM face — as one multi-part EXR (OpenEXR).

Part ``camera``: ``P.{X,Y,Z}`` position, ``N.*`` normal, ``V.*`` direction to the eye,
``albedo.{R,G,B}``, ``specular.*``, ``alpha`` (GGX), ``valid``. Parts ``rsm<i>``: the same plus
``flux.*`` (incident W per texel) and ``to_light.*``. Positions are in the frame's local
coordinates; the string attribute ``vsgl`` (JSON) holds the origin and shapes. Rows are stored
top-to-bottom as EXR expects. :func:`read` rebuilds the core arrays, for offline experiments.
"""
from __future__ import annotations

import json

import numpy as np

from .core.principled import Principled
from .core.shading import GBuffer
from .core.vsgl import RSM


def _vec(prefix, arr, h, w, names="XYZ"):
    a = np.asarray(arr, np.float32).reshape(h, w, -1)[::-1]
    return {f"{prefix}.{c}": np.ascontiguousarray(a[..., i]) for i, c in enumerate(names)}


def _scalar(name, arr, h, w):
    return {name: np.ascontiguousarray(np.asarray(arr, np.float32).reshape(h, w)[::-1])}


def write(path, origin, gbuf, rsms, width, height):
    import OpenEXR
    parts = []
    meta = {"origin": [float(x) for x in origin], "camera": [width, height],
            "rsms": [list(r.shape) for r in rsms], "components": [list(r.components) for r in rsms]}
    # parts of one file share the display window (the union of every part's size)
    dw = max([width] + [r.shape[1] for r in rsms]), max([height] + [r.shape[0] for r in rsms])
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage,
              "vsgl": json.dumps(meta),
              "displayWindow": (np.array([0, 0], np.int32), np.array([dw[0] - 1, dw[1] - 1], np.int32))}
    if gbuf is not None:
        h, w = height, width
        ch = {}
        ch.update(_vec("P", gbuf.position, h, w))
        ch.update(_vec("N", gbuf.normal, h, w))
        ch.update(_vec("V", gbuf.view, h, w))
        ch.update(_vec("albedo", gbuf.albedo, h, w, "RGB"))
        ch.update(_vec("specular", gbuf.specular, h, w, "RGB"))
        ch.update(_scalar("alpha", gbuf.alpha, h, w))
        ch.update(_scalar("coat", gbuf.coat, h, w))
        ch.update(_scalar("coat_alpha", gbuf.coat_alpha, h, w))
        ch.update(_scalar("valid", gbuf.valid, h, w))
        ch.update(_material(gbuf.material, h, w))
        if gbuf.fresnel is not None:
            for c in range(5):
                ch.update(_scalar(f"fresnel.{c}", gbuf.fresnel[:, c], h, w))
        parts.append(OpenEXR.Part(dict(header), ch, "camera"))
    for i, r in enumerate(rsms):
        h, w = r.shape
        ch = {}
        ch.update(_vec("P", r.position, h, w))
        ch.update(_vec("N", r.normal, h, w))
        ch.update(_vec("albedo", r.albedo, h, w, "RGB"))
        ch.update(_vec("specular", r.specular, h, w, "RGB"))
        ch.update(_scalar("alpha", r.alpha, h, w))
        ch.update(_vec("flux", r.flux, h, w, "RGB"))
        ch.update(_vec("to_light", r.to_light, h, w))
        ch.update(_scalar("valid", r.valid, h, w))
        ch.update(_material(r.material, h, w))
        parts.append(OpenEXR.Part(dict(header), ch, f"rsm{i}"))
    if not parts:
        raise ValueError("nothing to export: no camera and no VSGL-casting light")
    with OpenEXR.File(parts) as f:
        f.write(str(path))


def _material(material, h, w):
    """The raw Principled inputs (``principled.Principled.packed``) as channels ``material.00…15``."""
    if material is None:
        return {}
    packed = material.packed()
    out = {}
    for c in range(packed.shape[1]):
        out.update(_scalar(f"material.{c:02d}", packed[:, c], h, w))
    return out


def _get_material(ch):
    if "material.00" not in ch:
        return None
    return Principled.unpacked(np.stack([_get1(ch, f"material.{c:02d}") for c in range(16)], -1))


def _get(ch, prefix, names="XYZ"):
    planes = [np.asarray(ch[f"{prefix}.{c}"].pixels, np.float64)[::-1] for c in names]
    return np.stack(planes, -1).reshape(-1, len(names))


def _get1(ch, name):
    return np.asarray(ch[name].pixels, np.float64)[::-1].reshape(-1)


def read(path):
    """``(origin, gbuffer or None, [RSM, …])`` from a file written by :func:`write`."""
    import OpenEXR
    gbuf, rsms, origin = None, [], None
    with OpenEXR.File(str(path), separate_channels=True) as f:
        for part in f.parts:
            ch = part.channels
            meta = json.loads(part.header["vsgl"])
            origin = np.array(meta["origin"])
            if part.name() == "camera":
                gbuf = GBuffer(_get(ch, "P"), _get(ch, "N"), _get(ch, "V"), _get(ch, "albedo", "RGB"),
                               _get(ch, "specular", "RGB"), _get1(ch, "alpha"), _get1(ch, "valid") > 0.5,
                               _get1(ch, "coat"), _get1(ch, "coat_alpha"), _get_material(ch),
                               np.stack([_get1(ch, f"fresnel.{c}") for c in range(5)], -1)
                               if "fresnel.0" in ch else None)
            else:
                shape = ch["alpha"].pixels.shape
                comps = meta.get("components", [])
                rsms.append(RSM(_get(ch, "P"), _get(ch, "N"), _get(ch, "albedo", "RGB"),
                                _get(ch, "specular", "RGB"), _get1(ch, "alpha"), _get(ch, "flux", "RGB"),
                                _get(ch, "to_light"), tuple(shape), _get1(ch, "valid") > 0.5,
                                material=_get_material(ch),
                                components=tuple(comps[len(rsms)]) if len(rsms) < len(comps) else (1.0, 1.0)))
    return origin, gbuf, rsms
