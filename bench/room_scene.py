"""The "new user" room: a spot-lit room with a metal block, everything a Principled BSDF.

    floor      4 × 4 m at z = 0, centred on the origin; grey Principled (base 0.5, roughness 0.25,
               IOR 1.5, Specular IOR Level 0.5 — Blender's defaults otherwise)
    back wall  y = +2, 4 × 2.5 m, facing −y: yellow diffuse (base (0.8, 0.7, 0.1), roughness 1,
               Specular IOR Level 0) — the wall the spot lights
    side walls x = ±2, 4 × 2.5 m, facing the room: white diffuse (material_scene.WALL_BASE,
               roughness 1, Specular IOR Level 0)
    no ceiling, no front wall (the camera looks in through the open front)
    block      0.7 × 0.7 × 0.9 m box on the floor in the front-left corner, behind the spot and out of
               its cone (lit only indirectly); Principled metallic 1, base (0.1, 0.2, 0.8), roughness 0.3
    spot       1000 W, 60° cone (blend 0.1), point-sized, at (0, −0.5, 2.2), aimed at (0, 2, 1.3) on the
               back wall; its cone's lower edge grazes the floor just in front of the wall
    camera     28 mm, from the open −y side at ``CAMERA_ELEVATION_DEG`` (25°) above the floor plane,
               ``CAMERA_DISTANCE`` from ``TARGET``
    world      black (strength 0): all indirect light is the spot's one bounce.

Pure bpy (like bench/material_scene.py): needs neither the extension nor the repository on sys.path,
so a test can import it (``sys.path.insert(0, <repo>/bench)``) and render it with Cycles and with the
installed VSGL engine. Object names: Floor, Back Wall, Left Wall, Right Wall, Block, Spot, Camera.
"""

import bpy
from mathutils import Vector

from material_scene import WALL_BASE, camera_location, dark_scene, finish, principled
from scenes import _spot

ROOM_SIZE, WALL_HEIGHT = 4.0, 2.5
FLOOR_BASE, FLOOR_ROUGHNESS = (0.5, 0.5, 0.5), 0.25
BACK_WALL_BASE = (0.8, 0.7, 0.1)
BLOCK_BASE, BLOCK_ROUGHNESS = (0.1, 0.2, 0.8), 0.3
BLOCK_CENTER, BLOCK_SIZE = (-1.1, -0.8), (0.7, 0.7, 0.9)      # (x, y) on the floor; (dx, dy, height)
SPOT_LOCATION, SPOT_TARGET = (0.0, -0.5, 2.2), (0.0, ROOM_SIZE / 2, 1.3)
SPOT_ENERGY, SPOT_SIZE_DEG, SPOT_BLEND = 1000.0, 60.0, 0.1
TARGET = (0.0, 0.3, 0.8)
CAMERA_ELEVATION_DEG, CAMERA_DISTANCE, CAMERA_LENS = 25.0, 6.5, 28.0


def diffuse(name, base):
    return principled(name, base, metallic=0.0, roughness=1.0, specular_level=0.0)


def _mesh(name, verts, faces, material, collection):
    me = bpy.data.meshes.new(name)
    me.from_pydata(verts, [], faces)
    me.update()
    me.materials.append(material)
    ob = bpy.data.objects.new(name, me)
    collection.objects.link(ob)
    return ob


def _quad(name, corners, normal, material, collection):
    """A one-face mesh through ``corners`` whose face normal is ``normal`` (winding flipped if needed)."""
    a, b, c = (Vector(p) for p in corners[:3])
    if (b - a).cross(c - b).dot(Vector(normal)) < 0:
        corners = corners[::-1]
    return _mesh(name, corners, [(0, 1, 2, 3)], material, collection)


def _box(name, center_xy, size, material, collection):
    """An axis-aligned box standing on z = 0, outward face normals."""
    (cx, cy), (dx, dy, h) = center_xy, size
    x0, x1, y0, y1 = cx - dx / 2, cx + dx / 2, cy - dy / 2, cy + dy / 2
    v = [(x0, y0, 0), (x1, y0, 0), (x1, y1, 0), (x0, y1, 0), (x0, y0, h), (x1, y0, h), (x1, y1, h), (x0, y1, h)]
    faces = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]
    return _mesh(name, v, faces, material, collection)


def build_room(width, height, name="VSGL room", floor_metallic=0.0):
    """Create and return the room scene at ``width × height`` (engine left at Blender's default;
    the caller picks Cycles or VSGL); ``floor_metallic`` 1 makes the floor a grey metal (the
    glossy-reflection scene of bench/glossy_reflections.py)."""
    scene = dark_scene(name)
    col = scene.collection

    floor = principled(f"{name} floor", FLOOR_BASE, metallic=floor_metallic, roughness=FLOOR_ROUGHNESS, ior=1.5)
    yellow = diffuse(f"{name} yellow", BACK_WALL_BASE)
    white = diffuse(f"{name} white", WALL_BASE)
    metal = principled(f"{name} blue metal", BLOCK_BASE, metallic=1.0, roughness=BLOCK_ROUGHNESS)

    s, h = ROOM_SIZE / 2, WALL_HEIGHT
    _quad("Floor", [(-s, -s, 0), (s, -s, 0), (s, s, 0), (-s, s, 0)], (0, 0, 1), floor, col)
    _quad("Back Wall", [(-s, s, 0), (s, s, 0), (s, s, h), (-s, s, h)], (0, -1, 0), yellow, col)
    _quad("Left Wall", [(-s, -s, 0), (-s, s, 0), (-s, s, h), (-s, -s, h)], (1, 0, 0), white, col)
    _quad("Right Wall", [(s, -s, 0), (s, s, 0), (s, s, h), (s, -s, h)], (-1, 0, 0), white, col)
    _box("Block", BLOCK_CENTER, BLOCK_SIZE, metal, col)

    _spot(col, "Spot", SPOT_LOCATION, SPOT_TARGET, SPOT_ENERGY, SPOT_SIZE_DEG, SPOT_BLEND)
    return finish(scene, col, f"{name} camera", CAMERA_LENS,
                  camera_location(CAMERA_ELEVATION_DEG, CAMERA_DISTANCE, TARGET), TARGET, width, height)
