"""Scenes of any size for the scene-cache benchmark (bench/scene_scale.py) and tests.

The room of bench/room_scene.py (spot-lit, a metal block) with a field of ``instances`` copies of
one smooth "pebble" mesh of about ``triangles / instances`` triangles each (a displaced UV sphere,
shaded smooth), standing on the floor in a square grid between the block and the back wall. The
copies share one mesh datablock (linked duplicates, Alt+D), as a user's scattered props do; with
``instances == 1`` it is one object of ``triangles`` triangles.

Pure bpy + numpy: the mesh is filled with ``foreach_set`` (building a 10 M-triangle mesh through
``from_pydata`` alone would take minutes).
"""

import math

import bpy
import numpy as np

from material_scene import principled
from room_scene import build_room


def pebble_mesh(name, triangles):
    """A closed, smooth-shaded UV sphere of radius ≈ 0.5 with a gentle bump pattern, of about
    ``triangles`` triangles (``2·u·(v−1)``, u = 2v), its base at z = 0."""
    v = max(3, int(round(math.sqrt(triangles / 4.0))))
    u = 2 * v
    theta = np.pi * np.arange(1, v) / v                     # rings between the poles
    phi = 2.0 * np.pi * np.arange(u) / u
    th, ph = np.meshgrid(theta, phi, indexing="ij")
    r = 0.5 * (1.0 + 0.06 * np.sin(5 * ph) * np.sin(4 * th))
    ring = np.stack([r * np.sin(th) * np.cos(ph), r * np.sin(th) * np.sin(ph), 0.5 * np.cos(th) + 0.5], -1)
    verts = np.concatenate([[[0.0, 0.0, 1.0]], ring.reshape(-1, 3), [[0.0, 0.0, 0.0]]]).astype(np.float32)
    idx = 1 + np.arange((v - 1) * u).reshape(v - 1, u)
    nxt = np.roll(idx, -1, axis=1)
    quads = np.stack([idx[:-1], idx[1:], nxt[1:], nxt[:-1]], -1).reshape(-1, 4)
    top = np.stack([np.zeros(u, int), idx[0], nxt[0]], -1)
    bottom = np.stack([np.full(u, len(verts) - 1), nxt[-1], idx[-1]], -1)
    me = bpy.data.meshes.new(name)
    me.vertices.add(len(verts))
    me.vertices.foreach_set("co", verts.ravel())
    n_tri, n_quad = 2 * u, len(quads)
    sizes = np.concatenate([np.full(n_tri // 2, 3), np.full(n_quad, 4), np.full(n_tri // 2, 3)])
    loops = np.concatenate([top.ravel(), quads.ravel(), bottom.ravel()]).astype(np.int32)
    me.loops.add(len(loops))
    me.loops.foreach_set("vertex_index", loops)
    me.polygons.add(len(sizes))
    me.polygons.foreach_set("loop_start", np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int32))
    me.update()
    me.validate()
    me.shade_smooth()
    return me


def build_scale_scene(triangles, instances=1, width=480, height=270, name="VSGL scale"):
    """The room with ``instances`` linked copies of a pebble of ``triangles / instances``
    triangles (scene, pebble mesh)."""
    scene = build_room(width, height, name=name)
    me = pebble_mesh(f"{name} pebble", max(8, triangles // max(1, instances)))
    me.materials.append(principled(f"{name} pebble", (0.6, 0.35, 0.2), roughness=0.4))
    side = max(1, int(math.ceil(math.sqrt(instances))))
    size = 2.4 / side                                        # the field: x in [−1.2, 1.2], y in [−0.2, 1.8]
    for i in range(instances):
        ob = bpy.data.objects.new(f"{name} pebble {i}", me)
        ob.location = (-1.2 + size * (i % side + 0.5), -0.2 + size * (i // side + 0.5), 0.0)
        ob.scale = (0.8 * size,) * 3
        ob.rotation_euler = (0.0, 0.0, 0.7 * i)
        scene.collection.objects.link(ob)
    return scene, me
