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


@dataclass
class SceneSnapshot:
    #: per-corner world positions (T·3, 3) float64, normals, and per-corner material rows
    positions: np.ndarray
    normals: np.ndarray
    albedo: np.ndarray
    specular: np.ndarray
    roughness: np.ndarray
    lights: list
    camera: dict | None
    width: int
    height: int
    warnings: list = field(default_factory=list)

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
    return p, n, np.repeat(mat_i, 3), slots


def export_scene(depsgraph, width, height) -> SceneSnapshot:
    """Read geometry, materials, VSGL-casting lights and the camera of an evaluated depsgraph."""
    scene = depsgraph.scene_eval
    warnings = []
    pos, nor, mats, slots_per_obj, mat_rows = [], [], [], [], []
    for inst in depsgraph.object_instances:
        obj = inst.object
        if obj.type not in {"MESH", "CURVE", "SURFACE", "META", "FONT"}:
            continue
        got = _mesh_arrays(obj, inst.matrix_world)
        if got is None:
            continue
        p, n, mi, slots = got
        pos.append(p)
        nor.append(n)
        mats.append(mi)
        slots_per_obj.append(slots)
    table, index_of, mat_warnings = material_table([s for slots in slots_per_obj for s in slots])
    warnings += mat_warnings
    for mi, slots in zip(mats, slots_per_obj):
        ids = np.array([index_of(s) for s in slots] or [0], np.int64)
        mat_rows.append(ids[np.clip(mi, 0, len(ids) - 1)])
    if pos:
        positions = np.concatenate(pos)
        normals = np.concatenate(nor)
        rows = np.concatenate(mat_rows)
    else:
        positions = np.zeros((0, 3))
        normals = np.zeros((0, 3))
        rows = np.zeros(0, np.int64)
    # NaN / degenerate triangles never reach the rasterizer (hard scenes, issue 6)
    tri_ok = np.all(np.isfinite(positions.reshape(-1, 3, 3)), axis=(1, 2)) if len(positions) else np.zeros(0, bool)
    keep = np.repeat(tri_ok, 3)
    positions, normals, rows = positions[keep], normals[keep], rows[keep]
    lights, light_warnings = export_lights(depsgraph)
    warnings += light_warnings
    camera = None
    cam_obj = scene.camera
    if cam_obj is not None:
        proj = np.array(cam_obj.calc_matrix_camera(depsgraph, x=width, y=height,
                                                   scale_x=scene.render.pixel_aspect_x,
                                                   scale_y=scene.render.pixel_aspect_y))
        world = np.array(cam_obj.matrix_world, dtype=np.float64)
        camera = {"projection": proj, "world": world, "position": world[:3, 3].copy(),
                  "ortho": cam_obj.data.type == "ORTHO", "forward": -world[:3, 2]}
    return SceneSnapshot(positions, normals, table["albedo"][rows], table["specular"][rows],
                         table["roughness"][rows], lights, camera, width, height, warnings)
