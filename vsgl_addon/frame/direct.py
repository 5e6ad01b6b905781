"""The VSGL direct path's inputs: the frame's lights as direct-light samples (each light kind's,
frame/lights.py), its RSM faces as their shadow maps, and the world as ambient light — plain data
for core/direct.py and gpu/direct.py.

Point, spot and sun lights are one sample each. An area emitter (an area light or an emissive
patch, frame/emitters.py) is cut into its pieces, and each piece into ``side × side`` elements on
a grid of its rectangle (core.lights.rectangle_half_sides), so a big light gives soft light and
highlights of its shape; an element is shadowed through its piece's faces (rasterized from the
piece's eye). The world's suns are not direct samples: the world lights receivers as ambient
light (core/direct.ambient). A face rasterized once per receiver class is one shadow map.
"""
from __future__ import annotations

import numpy as np

from ..core import direct as core_direct
from ..core.direct import Samples, ShadowFaces
from ..scene.cache import content_digest
from .lights import kind_of, texel_size


def shadow_faces(faces):
    """The indices of ``faces`` that serve as shadow maps — one per (light, piece, view) — and, per
    light and piece, the range of those among them: ``(indices, {(id(light), id(piece)): (first,
    count)})``."""
    picked, ranges, seen = [], {}, set()
    for i, f in enumerate(faces):
        light = f["light"]
        if not kind_of(light).shadow_maps:
            continue
        key = (id(light), id(f.get("piece")))
        view = (key, np.asarray(f["view_proj"]).tobytes())
        if view in seen:
            continue
        seen.add(view)
        first, count = ranges.get(key, (len(picked), 0))
        if count and first + count != len(picked):     # faces of one light are contiguous
            raise ValueError("RSM faces of one light are not contiguous")
        ranges[key] = (first, count + 1)
        picked.append(i)
    return picked, ranges


def shadow_maps(faces, picked, depth):
    """:class:`core.direct.ShadowFaces` of the picked faces with their depths (tile textures)."""
    n = len(picked)
    vp = np.zeros((n, 4, 4))
    eye, axis = np.zeros((n, 3)), np.zeros((n, 3))
    texel, ortho, front = np.zeros(n), np.zeros(n, bool), np.zeros(n, bool)
    for j, i in enumerate(picked):
        f = faces[i]
        vp[j] = f["view_proj"]
        eye[j] = f["eye"]
        axis[j] = f["axis"]
        ortho[j] = f["ortho"]
        front[j] = f.get("front_half", False)
        texel[j] = texel_size(f)
    return ShadowFaces(vp, eye, ortho, axis, texel, front, list(depth))


def samples(lights, ranges, origin, side):
    """:class:`core.direct.Samples` of the lights (each kind's ``direct_samples``), frame-local;
    ``ranges`` from :func:`shadow_faces`, ``side`` the elements per side of each area piece. A light
    with shadows off (Blender's ``use_shadow``) looks up no shadow faces."""
    rows = []
    for light in lights:
        shadowed = light.get("shadow", True)

        def faces_of(piece=None, light=light, shadowed=shadowed):
            first, count = ranges.get((id(light), id(piece)), (0, 0))
            return (first, count if shadowed else 0)
        rows += kind_of(light).direct_samples(light, faces_of, origin, side)
    return Samples.of(rows)


def world_light(snapshot):
    """``(radiance, entry)`` of the snapshot's world, or None: ``entry["sh"]`` its SH irradiance
    coefficients (core/direct.world_sh), made once per map (by its content key,
    SceneSnapshot.world_key; a snapshot without one: its pixels' digest) and kept on the scene cache
    with the GPU textures (backend.GLSL.direct)."""
    if snapshot.world is None:
        return None
    radiance = snapshot.world
    key = snapshot.world_key or ("pixels", content_digest(radiance))
    kept = {} if snapshot.cache is None else snapshot.cache.world
    if kept.get("key") != key:
        from ..scene.world import directions
        kept.clear()
        kept.update(key=key, sh=core_direct.world_sh(radiance, *directions(*radiance.shape[:2])))
    return radiance, kept
