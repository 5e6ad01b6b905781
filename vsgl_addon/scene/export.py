"""Evaluated depsgraph → :class:`SceneSnapshot` of plain numpy arrays.

The only module that reads ``bpy`` data for a frame. Meshes are taken after modifiers and with
instancing resolved (``depsgraph.object_instances``), triangulated with ``loop_triangles``, and
expanded per corner so custom, smooth and flat normals come through ``corner_normals`` exactly as
Blender shades them.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .materials import material_table
from .lights import export_lights


#: an object's ray visibility as bits (Cycles ``object_ray_visibility``): hidden from diffuse rays,
#: from glossy rays, from the camera. Shadow visibility is not modelled: an RSM holds one surface
#: per texel, so an object that bounces light but casts no shadow has no place in it.
RAY_BITS = {"visible_diffuse": 1, "visible_glossy": 2, "visible_camera": 4}


def ray_class(obj):
    """The bits of :data:`RAY_BITS` an object has switched off (0: visible to every ray)."""
    return sum(bit for name, bit in RAY_BITS.items() if not getattr(obj, name, True))


@dataclass
class SceneSnapshot:
    #: per-corner world positions (T·3, 3) float64 and normals
    positions: np.ndarray
    normals: np.ndarray
    #: one row of packed Principled inputs per material (core.principled.Principled.packed)
    materials: np.ndarray
    lights: list
    camera: dict | None
    width: int
    height: int
    warnings: list = field(default_factory=list)
    #: per-corner UVs (T·3, 2) and material rows; per-row parameters (materials.principled_parameters)
    uv: np.ndarray | None = None
    material_rows: np.ndarray | None = None
    material_params: list = field(default_factory=list)
    #: texture key → (h, w, 4) float32 scene-linear pixels, rows bottom-to-top
    images: dict = field(default_factory=dict)
    #: per-corner ray visibility bits (:data:`RAY_BITS`) of the object, or None (all visible)
    ray_class: np.ndarray | None = None

    @property
    def n_triangles(self):
        return self.positions.shape[0] // 3

    def bounds(self):
        if self.positions.shape[0] == 0:
            return np.zeros(3), np.zeros(3)
        return self.positions.min(0), self.positions.max(0)


def _mesh_arrays(obj, matrix):
    """Corner positions/normals (world) and per-corner material slot index of one evaluated object."""
    me = obj.to_mesh()
    try:
        me.calc_loop_triangles()
        nt = len(me.loop_triangles)
        if nt == 0:
            return None
        co = np.empty(len(me.vertices) * 3, np.float32)
        me.vertices.foreach_get("co", co)
        tri_v = np.empty(nt * 3, np.int32)
        me.loop_triangles.foreach_get("vertices", tri_v)
        tri_l = np.empty(nt * 3, np.int32)
        me.loop_triangles.foreach_get("loops", tri_l)
        mat_i = np.empty(nt, np.int32)
        me.loop_triangles.foreach_get("material_index", mat_i)
        cn = np.empty(len(me.loops) * 3, np.float32)
        me.corner_normals.foreach_get("vector", cn)
        slots = [s.material for s in obj.material_slots]
        uvs = {}
        for layer in me.uv_layers:
            a = np.empty(len(me.loops) * 2, np.float32)
            layer.uv.foreach_get("vector", a)
            uvs[layer.name] = a.reshape(-1, 2)[tri_l].astype(np.float64)
            if layer.active_render:
                uvs[None] = uvs[layer.name]
    finally:
        obj.to_mesh_clear()
    m = np.array(matrix, dtype=np.float64)
    p = co.reshape(-1, 3).astype(np.float64)[tri_v]
    p = p @ m[:3, :3].T + m[:3, 3]
    # normals transform with the inverse transpose of the linear part
    lin = m[:3, :3]
    try:
        nmat = np.linalg.inv(lin).T
    except np.linalg.LinAlgError:
        nmat = lin
    n = cn.reshape(-1, 3).astype(np.float64)[tri_l] @ nmat.T
    nl = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.where(nl > 0, n / np.where(nl > 0, nl, 1.0), 0.0)
    return p, n, np.repeat(mat_i, 3), slots, uvs


def export_scene(depsgraph, width, height, region=None) -> SceneSnapshot:
    """Read geometry, materials, VSGL-casting lights and the camera of an evaluated depsgraph.

    ``width × height`` is the full frame (resolution percentage applied). ``region`` is
    ``(x, y, w, h)``, the render border in pixels of that frame (bottom-left origin), or None:
    the snapshot is then ``w × h`` and its projection covers only those pixels (:func:`camera_view`).
    """
    scene = depsgraph.scene_eval
    warnings = []
    pos, nor, mats, slots_per_obj, mat_rows, uv_per_obj, uv, classes = [], [], [], [], [], [], [], []
    for inst in depsgraph.object_instances:
        obj = inst.object
        if obj.type not in {"MESH", "CURVE", "SURFACE", "META", "FONT"}:
            continue
        got = _mesh_arrays(obj, inst.matrix_world)
        if got is None:
            continue
        p, n, mi, slots, uvs = got
        uv_per_obj.append(uvs)
        pos.append(p)
        nor.append(n)
        mats.append(mi)
        slots_per_obj.append(slots)
        classes.append(np.full(len(p), ray_class(obj), np.uint8))
    table, index_of, mat_warnings = material_table([s for slots in slots_per_obj for s in slots])
    warnings += mat_warnings
    for mi, slots, uvs in zip(mats, slots_per_obj, uv_per_obj):
        ids = np.array([index_of(s) for s in slots] or [0], np.int64)
        r = ids[np.clip(mi, 0, len(ids) - 1)]
        mat_rows.append(r)
        uv.append(_corner_uvs(r, uvs, table["params"]))
    if pos:
        positions = np.concatenate(pos)
        normals = np.concatenate(nor)
        rows = np.concatenate(mat_rows)
        uv = np.concatenate(uv)
        corner_class = np.concatenate(classes)
    else:
        corner_class = np.zeros(0, np.uint8)
        positions = np.zeros((0, 3))
        normals = np.zeros((0, 3))
        rows = np.zeros(0, np.int64)
        uv = np.zeros((0, 2))
    # NaN / degenerate triangles never reach the rasterizer (hard scenes, issue 6)
    tri_ok = np.all(np.isfinite(positions.reshape(-1, 3, 3)), axis=(1, 2)) if len(positions) else np.zeros(0, bool)
    keep = np.repeat(tri_ok, 3)
    positions, normals, rows, uv = positions[keep], normals[keep], rows[keep], uv[keep]
    corner_class = corner_class[keep]
    images = {}
    for prm in table["params"]:
        for ref in (prm["base_tex"], prm["rough_tex"]):
            if ref is not None and ref.key not in images:
                images[ref.key] = image_pixels(ref, ref is prm["rough_tex"])
    lights, light_warnings = export_lights(depsgraph)
    warnings += light_warnings
    camera, camera_warning = camera_view(depsgraph, scene.camera, width, height, region)
    if camera_warning:
        warnings.append(camera_warning)
    if region is not None:
        width, height = region[2], region[3]
    return SceneSnapshot(positions, normals, table["packed"], lights, camera, width, height, warnings,
                         uv, rows, table["params"], images,
                         corner_class if np.any(corner_class) else None)


PANORAMIC_MESSAGE = ("Panoramic cameras cannot be rasterized: VSGL passes are black "
                     "(use a perspective or orthographic camera)")


def panoramic(cam_obj):
    """Whether the render camera is panoramic (no projection matrix a rasterizer can use)."""
    return cam_obj is not None and cam_obj.type == "CAMERA" and cam_obj.data.type == "PANO"


def camera_view(depsgraph, cam_obj, width, height, region=None):
    """``(camera dict or None, warning or None)`` of the render camera for a ``width × height``
    frame, cropped to ``region`` = ``(x, y, w, h)`` pixels when a render border is set.

    ``calc_matrix_camera`` applies sensor fit, lens/ortho scale, shift and pixel aspect for the
    full frame. A border must show the full frame's pixels, not a squeezed whole view, so the
    clip-space x/y are remapped to the border's NDC window: its pixel centres then sit exactly
    where the full frame's do, and only the border is rasterized and shaded.
    A panoramic camera has no projection matrix a rasterizer can use (calc_matrix_camera returns
    a plain perspective one): no camera, so the frame stays black instead of wrong.
    """
    if cam_obj is None:
        return None, None
    if panoramic(cam_obj):
        return None, PANORAMIC_MESSAGE
    render = depsgraph.scene_eval.render
    proj = np.array(cam_obj.calc_matrix_camera(depsgraph, x=width, y=height,
                                               scale_x=render.pixel_aspect_x,
                                               scale_y=render.pixel_aspect_y), dtype=np.float64)
    if region is not None:
        x, y, w, h = region
        crop = np.eye(4)     # ndc' = ndc·W/w + (W − 2x − w)/w maps pixels [x, x+w) onto [−1, 1]
        crop[0, 0], crop[0, 3] = width / w, (width - 2.0 * x - w) / w
        crop[1, 1], crop[1, 3] = height / h, (height - 2.0 * y - h) / h
        proj = crop @ proj
    world = np.array(cam_obj.matrix_world, dtype=np.float64)
    ortho = cam_obj.type == "CAMERA" and cam_obj.data.type == "ORTHO"
    return {"projection": proj, "world": world, "position": world[:3, 3].copy(),
            "ortho": ortho, "forward": -world[:3, 2]}, None


def _corner_uvs(rows, uvs, params):
    """Per-corner UVs: each material's texture UV map if the mesh has it, else the active render map."""
    out = np.zeros((rows.size, 2))
    default = uvs.get(None)
    for r in np.unique(rows):
        prm = params[r]
        ref = prm["base_tex"] or prm["rough_tex"]
        if ref is None:
            continue
        src = uvs.get(ref.uv_map, default) if ref.uv_map else default
        if src is not None:
            sel = rows == r
            out[sel] = src[sel]
    return out


def _srgb_to_linear(c):
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def image_pixels(ref, scalar):
    """Scene-linear RGBA float32 pixels of a texture (rows bottom-to-top, as ``image.pixels``).

    Byte images tagged sRGB are decoded; float images are already linear. For a roughness texture
    (``scalar``) the value used — Color as Rec. 709 luminance, or Alpha — is put in every channel.
    """
    from .materials import LUMINANCE
    img = ref.image
    w, h = img.size
    if w == 0 or h == 0:
        return np.ones((1, 1, 4), np.float32)
    px = np.empty(w * h * img.channels, np.float32)
    img.pixels.foreach_get(px)
    px = px.reshape(h, w, img.channels)
    if img.channels < 4:
        px = np.concatenate([px, np.ones((h, w, 4 - img.channels), np.float32)], -1)[..., :4]
    rgb = px[..., :3]
    if not img.is_float and img.colorspace_settings.name == "sRGB":
        rgb = _srgb_to_linear(rgb)
    if scalar:
        v = px[..., 3] if ref.output == "Alpha" else rgb @ np.asarray(LUMINANCE, np.float32)
        return np.repeat(v[..., None], 4, -1).astype(np.float32)
    return np.concatenate([rgb, px[..., 3:4]], -1).astype(np.float32)
