"""The world (sky, HDRI) as a VSGL bounce source: a few directional lights sampled from it.

Cycles lights the scene from the world's radiance L(ω) in every direction; what the ground and
walls bounce of it is one-bounce indirect light like any other (docs/world_bounce.md measured it
at half of the indirect light of a sunlit interior and exterior). The sphere of directions is cut
into K cells of equal share of the world's power (``L·dω`` summed, luminance), and each cell
becomes a sun (an orthographic RSM over the scene, core.lights.sun_texel_flux): its direction the
power-weighted mean direction of the cell, its irradiance ``E = Σ L·dω`` (RGB) over the cell —
the cell's exact total, so the bounce's mean is right whatever K; K sets how finely the sky's
shadows through windows are resolved. The K suns share one light's VSGL budget (``budget_share
= 1/K``). Deterministic (no random sampling): farm frames agree.

Read worlds: a Background node fed by a constant colour or an Environment Texture (equirectangular,
its image's pixels; a Mapping/Vector input is not applied), × Strength. Anything else (Sky
Texture, procedural nodes, mixed backgrounds) is skipped with a message.
"""
from __future__ import annotations

import numpy as np

from ..core.numerics import normalize

LUMINANCE = np.array([0.21263912, 0.71516913, 0.07219276])
#: equirectangular grid for a constant world (its cells, not its values, matter)
CONSTANT_GRID = (64, 32)


def _background(world):
    """(Background node, None) or (None, reason) for the world's active output."""
    tree = getattr(world, "node_tree", None)
    if tree is None:
        return None, None
    out = next((n for n in tree.nodes if n.bl_idname == "ShaderNodeOutputWorld" and n.is_active_output), None)
    out = out or next((n for n in tree.nodes if n.bl_idname == "ShaderNodeOutputWorld"), None)
    if out is None or not out.inputs["Surface"].is_linked:
        return None, None
    node = out.inputs["Surface"].links[0].from_node
    if node.bl_idname != "ShaderNodeBackground":
        return None, f"a {node.bl_label} node"
    return node, None


def world_radiance(world, pixels):
    """``(L, message, key)``: the world's radiance on an equirectangular grid, (H, W, 3) float64
    with rows from the bottom (−Z) up, or None with the reason it is not read (None if black);
    ``key`` names L by content (the constant colour, or the image's pixel digest and the strength),
    so what is made of it is made once (pipeline._world). ``pixels(image)`` gives ``(RGBA pixels,
    digest)``: scene/cache.SceneCache.image's read, kept until an update drops the image."""
    if world is None:
        return None, None, None
    node, why = _background(world)
    if node is None:
        if why is None and getattr(world, "node_tree", None) is None:
            c = np.array(world.color[:3], float)
            return _constant(c) if c.any() else (None, None, None)
        return None, (f"the world's {why} is not read" if why else None), None
    strength = node.inputs["Strength"]
    if strength.is_linked:
        return None, "a linked Background Strength is not read", None
    s = float(strength.default_value)
    color = node.inputs["Color"]
    if not color.is_linked:
        c = np.array(color.default_value[:3], float) * s
        return _constant(c) if c.any() and s > 0 else (None, None, None)
    src = color.links[0].from_node
    if src.bl_idname != "ShaderNodeTexEnvironment" or src.image is None or src.projection != "EQUIRECTANGULAR":
        return None, f"a {src.bl_label} node as the world's colour is not read", None
    px, digest = pixels(src.image)
    px = px[..., :3].astype(np.float64)
    return (px * s, None, ("image", digest, s)) if s > 0 and px.any() else (None, None, None)


def _constant(c):
    """A constant world's (L, message, key) on the CONSTANT_GRID."""
    return np.broadcast_to(c, CONSTANT_GRID[::-1] + (3,)).copy(), None, ("constant", tuple(c))


def directions(h, w):
    """Unit directions (h, w, 3) of the pixel centres of an equirectangular map (rows from −Z up)
    and their solid angles (h, w): Cycles' ``direction_to_equirectangular`` inverted,
    u = ½ − atan2(y, x)/2π, v = 1 − acos(z)/π (``kernel/camera/projection.h``)."""
    u = (np.arange(w) + 0.5) / w
    v = (np.arange(h) + 0.5) / h
    phi = np.pi - 2.0 * np.pi * u
    elev = np.pi * (v - 0.5)
    ce, se = np.cos(elev)[:, None], np.sin(elev)[:, None]
    d = np.stack([np.cos(phi)[None, :] * ce, np.sin(phi)[None, :] * ce, np.broadcast_to(se, (h, w))], -1)
    omega = (2.0 * np.pi / w) * (np.pi / h) * np.broadcast_to(ce, (h, w))
    return d, omega


def world_suns(radiance, count):
    """K ≈ ``count`` sun dicts (scene/lights.py form) from an equirectangular radiance map: a k-d
    split of the map into cells of equal luminance power (the longer side of each cell, in solid
    angle, halved at its power median), each cell a sun (module docstring)."""
    h, w = radiance.shape[:2]
    d, omega = directions(h, w)
    power = radiance * omega[..., None]                      # W/m² per pixel (RGB)
    lum = power @ LUMINANCE
    cells = [(0, h, 0, w)]
    while len(cells) < count:
        # split the cell of largest power that can still be split
        best = max((c for c in cells if (c[1] - c[0]) * (c[3] - c[2]) > 1),
                   key=lambda c: lum[c[0]:c[1], c[2]:c[3]].sum(), default=None)
        if best is None:
            break
        r0, r1, c0, c1 = best
        block = lum[r0:r1, c0:c1]
        height = (r1 - r0) * np.pi / h
        width = (c1 - c0) * 2.0 * np.pi / w * float(np.cos(np.pi * ((r0 + r1) / 2 / h - 0.5)))
        along_rows = (height >= width and r1 - r0 > 1) or c1 - c0 == 1
        prof = block.sum(1) if along_rows else block.sum(0)
        cum = np.cumsum(prof)
        cut = int(np.clip(np.searchsorted(cum, 0.5 * cum[-1]) + 1, 1, prof.size - 1)) if cum[-1] > 0 else prof.size // 2
        cells.remove(best)
        if along_rows:
            cells += [(r0, r0 + cut, c0, c1), (r0 + cut, r1, c0, c1)]
        else:
            cells += [(r0, r1, c0, c0 + cut), (r0, r1, c0 + cut, c1)]
    suns = []
    for r0, r1, c0, c1 in sorted(cells):
        e = power[r0:r1, c0:c1].reshape(-1, 3).sum(0)
        wgt = lum[r0:r1, c0:c1].reshape(-1)
        dirs = d[r0:r1, c0:c1].reshape(-1, 3)
        mean = (dirs * (wgt if wgt.sum() > 0 else omega[r0:r1, c0:c1].reshape(-1))[:, None]).sum(0)
        if not np.any(e > 0) or not np.linalg.norm(mean) > 0:
            continue
        to_sky = normalize(mean)
        up = np.array([0.0, 0.0, 1.0]) if abs(to_sky[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        suns.append({"name": "World", "type": "SUN", "world": True, "position": np.zeros(3), "axis": -to_sky,
                     "up": up, "irradiance": e, "components": (1.0, 1.0)})
    for s in suns:
        s["budget_share"] = 1.0 / max(len(suns), 1)
    return suns


def export_world(scene, count, pixels, radiance_too=False):
    """``(suns, warnings, radiance, key)`` of the scene's world: ``count`` suns (0: none) and, with
    ``radiance_too``, its radiance map and key (:func:`world_radiance`; the VSGL direct path's
    ambient light and background), else None, None."""
    if count <= 0 and not radiance_too:
        return [], [], None, None
    radiance, why, key = world_radiance(scene.world, pixels)
    if radiance is None:
        return [], ([f"VSGL reads no light from the world: {why}"] if why else []), None, None
    suns = world_suns(radiance, count) if count > 0 else []
    return (suns, [], radiance, key) if radiance_too else (suns, [], None, None)
