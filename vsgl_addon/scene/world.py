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
its image's pixels in scene linear — an 8-bit sRGB file decoded, as Cycles reads it), × Strength.
The texture's Vector input may be a Texture Coordinate's Generated direction through a Mapping
node: its Z rotation turns the map (what turning an HDRI is); the rest of a Mapping, or any other
Vector source, is not applied and a message names it. Anything else (Sky Texture, procedural
nodes, mixed backgrounds) is skipped with a message.

What is made of a world (its suns, its radiance map) is kept on the scene cache by the world's
content key (:func:`export_world`): an animation or a viewport redraw of the same world makes
nothing again.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.numerics import normalize

LUMINANCE = np.array([0.21263912, 0.71516913, 0.07219276])
#: equirectangular grid for a constant world (its cells, not its values, matter)
CONSTANT_GRID = (64, 32)
#: world_suns cuts the sphere on at most this many columns × rows of pixel blocks (a larger map:
#: blocks of b×b pixels); what it measures of a cell is still summed over the cell's every pixel
SUN_GRID = (512, 256)
#: pixels per piece when a map is read in row chunks (world_suns, Environment.radiance)
CHUNK_PIXELS = 1 << 16


@dataclass(frozen=True, eq=False)
class Environment:
    """The world's radiance as read, not yet expanded: ``pixels`` (H, W, ≥3) scene linear, rows
    from the bottom (−Z) up, × ``strength``, turned about Z: the radiance at column j is the
    pixels' at column j + ``shift`` (periodic, linearly interpolated between pixel centres, as
    Cycles' Linear interpolation). ``key`` names it by content (the constant colour, or the
    image's pixel digest, the strength and the shift)."""
    key: tuple
    pixels: np.ndarray
    strength: float
    shift: float = 0.0

    @property
    def shape(self):
        return self.pixels.shape[:2]

    def rows(self, r0, r1):
        """Radiance (r1 − r0, W, 3) float64 of rows r0 … r1 − 1."""
        px = self.pixels[r0:r1, :, :3].astype(np.float64)
        if self.shift:
            n = math.floor(self.shift)
            f = self.shift - n
            px = (1.0 - f) * np.roll(px, -n, axis=1) + f * np.roll(px, -n - 1, axis=1)
        px *= self.strength
        return px

    def radiance(self):
        """The whole map (H, W, 3) float64, filled in row chunks (one copy of the map at most)."""
        h, w = self.shape
        out = np.empty((h, w, 3))
        step = max(1, CHUNK_PIXELS // w)
        for r0 in range(0, h, step):
            out[r0:r0 + step] = self.rows(r0, min(h, r0 + step))
        return out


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


def read_world(world, pixels):
    """``(Environment or None, reason or None, warnings)`` of a world: None with the reason it is
    not read (None if black, or an image world of strength ≤ 0). ``pixels(image)`` gives
    ``(scene-linear RGBA pixels, digest)`` (scene/cache.SceneCache.image's read, kept until an
    update drops the image); ``warnings`` name what of the texture's Vector input is not applied."""
    if world is None:
        return None, None, []
    node, why = _background(world)
    if node is None:
        if why is None and getattr(world, "node_tree", None) is None:
            c = np.array(world.color[:3], float)
            return (_constant(c) if c.any() else None), None, []
        return None, (f"the world's {why} is not read" if why else None), []
    strength = node.inputs["Strength"]
    if strength.is_linked:
        return None, "a linked Background Strength is not read", []
    s = float(strength.default_value)
    color = node.inputs["Color"]
    if not color.is_linked:
        c = np.array(color.default_value[:3], float) * s
        return (_constant(c) if c.any() and s > 0 else None), None, []
    src = color.links[0].from_node
    if src.bl_idname != "ShaderNodeTexEnvironment" or src.image is None or src.projection != "EQUIRECTANGULAR":
        return None, f"a {src.bl_label} node as the world's colour is not read", []
    if s <= 0:
        return None, None, []
    px, digest = pixels(src.image)
    angle, note = _z_turn(world, src)
    # looked up along Rz(θ)ω, column u·W − ½ moves by −θW/2π (u = ½ − atan2(y, x)/2π)
    shift = (-angle * px.shape[1] / (2.0 * np.pi)) % px.shape[1]
    return Environment(("image", digest, s, shift), px, s, shift), None, [note] if note else []


def _constant(c):
    """A constant world on the CONSTANT_GRID."""
    return Environment(("constant", tuple(c)), np.broadcast_to(c, CONSTANT_GRID[::-1] + (3,)), 1.0)


def _generated(link):
    """Whether a link carries the world direction: a Texture Coordinate's Generated output (what
    Cycles feeds an unlinked Environment Texture Vector in a world)."""
    return link.from_node.bl_idname == "ShaderNodeTexCoord" and link.from_socket.identifier == "Generated"


def _z_turn(world, tex):
    """``(θ, warning or None)``: the angle about Z by which the Environment Texture's Vector input
    turns the direction it is looked up in, and what of that input VSGL does not apply. Cycles'
    Mapping (kernel/svm/mapping_util.h) with rotation R (Euler XYZ), scale S, location T: Point
    R·(S·ω) + T, Vector R·(S·ω), Normal normalize(R·(ω/S)), Texture R⁻¹·(ω − T)/S; the lookup
    normalizes, so a uniform positive S changes nothing and R = Rz(θ) turns the map by θ
    (Texture: by −θ)."""
    vec = tex.inputs["Vector"]
    if not vec.is_linked or _generated(vec.links[0]):
        return 0.0, None
    node = vec.links[0].from_node
    where = f"World '{world.name}', Environment Texture '{tex.name}':"
    unturned = "VSGL reads the map unturned"
    if node.bl_idname != "ShaderNodeMapping":
        return 0.0, f"{where} its Vector from the {node.bl_label} node '{node.name}' is not applied ({unturned})"
    src = node.inputs["Vector"]
    if not (src.is_linked and _generated(src.links[0])):
        what = (f"the {src.links[0].from_node.bl_label} node's {src.links[0].from_socket.name} output"
                if src.is_linked else "no input")
        return 0.0, (f"{where} the Mapping node '{node.name}' maps {what}, not the Texture Coordinate's "
                     f"Generated direction: not applied ({unturned})")
    if node.mute:
        return 0.0, None
    linked = [s.name for s in node.inputs[1:] if s.enabled and s.is_linked]
    if linked:
        return 0.0, f"{where} the Mapping node '{node.name}' has {', '.join(linked)} linked: not applied ({unturned})"
    rot = node.inputs["Rotation"].default_value
    sx, sy, sz = node.inputs["Scale"].default_value
    ignored = []
    if node.vector_type in ("POINT", "TEXTURE") and any(node.inputs["Location"].default_value):
        ignored.append("location")
    if rot[0] or rot[1]:
        ignored.append("X/Y rotation")
    if not sx == sy == sz > 0:
        ignored.append("non-uniform or negative scale")
    note = (f"{where} of the Mapping node '{node.name}' VSGL applies only the Z rotation, not its "
            f"{', '.join(ignored)}") if ignored else None
    return (-rot[2] if node.vector_type == "TEXTURE" else rot[2]), note


def directions(h, w):
    """Unit directions (h, w, 3) of the pixel centres of an equirectangular map (rows from −Z up)
    and their solid angles (h, w): Cycles' ``direction_to_equirectangular`` inverted,
    u = ½ − atan2(y, x)/2π, v = 1 − acos(z)/π (``kernel/camera/projection.h``)."""
    (cos_p, sin_p), (ce, se), omega = _axes(h, w)
    d = np.stack([cos_p[None, :] * ce[:, None], sin_p[None, :] * ce[:, None],
                  np.broadcast_to(se[:, None], (h, w))], -1)
    return d, np.broadcast_to(omega[:, None], (h, w))


def _axes(h, w):
    """The separable parts of :func:`directions`: (cos φ, sin φ) per column, (cos, sin) of the
    elevation per row, and each row's pixel solid angle."""
    phi = np.pi - 2.0 * np.pi * ((np.arange(w) + 0.5) / w)
    elev = np.pi * ((np.arange(h) + 0.5) / h - 0.5)
    ce = np.cos(elev)
    return (np.cos(phi), np.sin(phi)), (ce, np.sin(elev)), (2.0 * np.pi / w) * (np.pi / h) * ce


def _block_sums(env, b):
    """Sums over b×b pixel blocks (the last row and column of blocks may be smaller) of the
    map's power ``L·dω`` (RGB), its luminance and its luminance-weighted direction, read in row
    chunks: ``(row edges, column edges, power, luminance, direction)``."""
    h, w = env.shape
    (cos_p, sin_p), (ce, se), omega = _axes(h, w)
    rows, cols = np.append(np.arange(0, h, b), h), np.append(np.arange(0, w, b), w)
    power = np.zeros((len(rows) - 1, len(cols) - 1, 3))
    lum = np.zeros(power.shape[:2])
    direction = np.zeros(power.shape)
    step = b * max(1, CHUNK_PIXELS // (b * w))
    for r0 in range(0, h, step):
        r1 = min(h, r0 + step)
        k, starts = slice(r0 // b, (r1 + b - 1) // b), np.arange(0, r1 - r0, b)
        p = env.rows(r0, r1) * omega[r0:r1, None, None]
        y = p @ LUMINANCE
        power[k] = _blocks(p, starts, cols)
        lum[k] = _blocks(y, starts, cols)
        direction[k] = np.stack([_blocks(y * cos_p, starts, cols, ce[r0:r1]),
                                 _blocks(y * sin_p, starts, cols, ce[r0:r1]),
                                 _blocks(y, starts, cols, se[r0:r1])], -1)
    return rows, cols, power, lum, direction


def _blocks(a, starts, cols, row_weight=None):
    """Block sums of rows ``a`` (n, W, …): columns summed between ``cols`` edges, then the rows
    (× ``row_weight``) from each of ``starts``."""
    a = np.add.reduceat(a, cols[:-1], axis=1)
    return np.add.reduceat(a if row_weight is None else a * row_weight[:, None], starts, axis=0)


def world_suns(env, count):
    """K ≈ ``count`` sun dicts (scene/lights.py form) of an :class:`Environment`: a k-d split of
    its map into cells of equal luminance power (the longer side of each cell, in solid angle,
    halved at the line nearest its power median), each cell a sun (module docstring).

    A map of more than :data:`SUN_GRID` pixels is cut along the edges of b×b pixel blocks (b the
    least that fits the grid): its cells' power and direction are still summed over their every
    pixel, exactly — the total irradiance and each sun's are exact sums — and only the cut
    lines snap to the blocks (a cut is off the power median by at most one row or column of
    blocks). A map within the grid is cut at pixels. Memory: the block sums (≤ 7 float64 per
    block, 7 MiB) and one row chunk, however large the map."""
    h, w = env.shape
    b = max(1, math.ceil(w / SUN_GRID[0]), math.ceil(h / SUN_GRID[1]))
    rows, cols, power, lum, direction = _block_sums(env, b)
    cells = [(0, lum.shape[0], 0, lum.shape[1], lum.sum())]
    while len(cells) < count:
        # split the cell of largest power that can still be split
        best = max((c for c in cells if (c[1] - c[0]) * (c[3] - c[2]) > 1), key=lambda c: c[4], default=None)
        if best is None:
            break
        r0, r1, c0, c1, _ = best
        block = lum[r0:r1, c0:c1]
        height = (rows[r1] - rows[r0]) * np.pi / h
        width = (cols[c1] - cols[c0]) * 2.0 * np.pi / w * float(np.cos(np.pi * ((rows[r0] + rows[r1]) / 2 / h - 0.5)))
        along_rows = (height >= width and r1 - r0 > 1) or c1 - c0 == 1
        prof = block.sum(1) if along_rows else block.sum(0)
        cum = np.cumsum(prof)
        # the line nearest the median: a constant sky's equal halves must not hang on rounding
        cut = 1 + int(np.argmin(np.abs(cum[:-1] - 0.5 * cum[-1]))) if cum[-1] > 0 else prof.size // 2
        cells.remove(best)
        halves = ([(r0, r0 + cut, c0, c1), (r0 + cut, r1, c0, c1)] if along_rows
                  else [(r0, r1, c0, c0 + cut), (r0, r1, c0 + cut, c1)])
        cells += [(a, z, c, d, lum[a:z, c:d].sum()) for a, z, c, d in halves]
    (cos_p, sin_p), (ce, se), omega = _axes(h, w)
    suns = []
    for r0, r1, c0, c1, y in sorted(cells):
        e = power[r0:r1, c0:c1].sum((0, 1))
        if y > 0:
            mean = direction[r0:r1, c0:c1].sum((0, 1))
        else:     # no luminance to weight by: the cell's solid-angle mean direction
            pr, pc = slice(rows[r0], rows[r1]), slice(cols[c0], cols[c1])
            wc = omega[pr] @ ce[pr]
            mean = np.array([wc * cos_p[pc].sum(), wc * sin_p[pc].sum(), (omega[pr] @ se[pr]) * (pc.stop - pc.start)])
        if not np.any(e > 0) or not np.linalg.norm(mean) > 0:
            continue
        to_sky = normalize(mean)
        up = np.array([0.0, 0.0, 1.0]) if abs(to_sky[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        suns.append({"name": "World", "type": "SUN", "world": True, "position": np.zeros(3), "axis": -to_sky,
                     "up": up, "irradiance": e, "components": (1.0, 1.0)})
    for s in suns:
        s["budget_share"] = 1.0 / max(len(suns), 1)
    return suns


def _linear_ref(image):
    """The Environment Texture's image as the world reads it: scene linear on the CPU. The
    material raster keeps 8-bit sRGB pixels encoded for the GPU to decode after interpolation
    (scene/nodes/image.ImageRef); the world's radiance is read per pixel, so it takes them
    decoded — under a key of its own where that differs from the raster's."""
    from .nodes.image import ImageRef
    ref = ImageRef(image)
    if ref.srgb_bytes:
        ref.key, ref.srgb_bytes = ref.key + ("scene linear",), False
    return ref


def export_world(scene, count, cache, radiance_too=False):
    """``(suns, warnings, radiance, key)`` of the scene's world: ``count`` suns (0: none) and, with
    ``radiance_too``, its radiance map (H, W, 3) float64, read-only, and key (:func:`read_world`;
    the VSGL direct path's ambient light and background), else None, None.

    ``cache`` (scene/cache.SceneCache) reads the image and keeps, in ``world_source``, what is
    made of the world under its content key: while the key stays, the suns and the map are not
    made again (each export returns fresh copies of the sun dicts)."""
    if count <= 0 and not radiance_too:
        return [], [], None, None
    env, why, notes = read_world(scene.world, lambda img: cache.image(_linear_ref(img)))
    if env is None:
        return [], ([f"VSGL reads no light from the world: {why}"] if why else []), None, None
    kept = cache.world_source
    if kept.get("key") != env.key:
        kept.clear()
        kept.update(key=env.key, lit=bool(np.any(env.pixels[..., :3])))
    if not kept["lit"]:
        return [], notes, None, None
    suns = []
    if count > 0:
        if kept.get("count") != count:
            kept.update(count=count, suns=world_suns(env, count))
            for s in kept["suns"]:        # the arrays are shared by every export's copies
                for v in s.values():
                    if isinstance(v, np.ndarray):
                        v.flags.writeable = False
        suns = [dict(s) for s in kept["suns"]]
    if not radiance_too:
        return suns, notes, None, None
    if "radiance" not in kept:
        kept["radiance"] = env.radiance()
        kept["radiance"].flags.writeable = False      # shared by every snapshot of this world
    return suns, notes, kept["radiance"], env.key
