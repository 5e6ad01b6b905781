"""The material-response scene: a spot-lit back wall and a floor, nothing else (bench/material_response.py).

    4 × 4 m floor (z = 0, centred on the origin), 4 × 2.5 m back wall (y = 2, facing −y),
    a point-sized spot at (0, 0, 2) aimed at the wall (its whole cone lands on the wall), world black.

The floor is not lit directly, so all of its light is the wall's one bounce and the wall receives
no one-bounce light (its only possible sender, the floor, is unlit): the indirect passes are the
floor's response to the lit wall, with no occlusion anywhere — VSGLs have no indirect visibility,
so this isolates the material (BSDF) part of the error.

``variant="floor"`` (default): the floor takes the swept Principled BSDF (base colour
``FLOOR_BASE``), the wall is diffuse (``WALL_BASE``, roughness 1, Specular IOR Level 0).
``variant="wall"``: the wall takes the swept material and the floor is that diffuse white — the
swept BSDF is then the sender's (RSM / VSGL lobes), not the receiver's.

The camera looks at ``TARGET`` on the floor from ``elevation_deg`` above the floor plane, from
the −y side, at ``CAMERA_DISTANCE``. bpy and the bench's ``scenes`` helpers (the repository root
and ``bench/`` on sys.path, as the tests and benches have them); the extension need not be
installed, so the scene renders with Cycles and with the installed VSGL engine alike.
"""
import math

import bpy
from scenes import _aim, _spot     # the bench's own point-sized spot and aiming

FLOOR_BASE = (0.8, 0.6, 0.3)
WALL_BASE = (0.8, 0.8, 0.8)
FLOOR_SIZE = 4.0
WALL_WIDTH, WALL_HEIGHT, WALL_Y = 4.0, 2.5, 2.0
SPOT_LOCATION, SPOT_TARGET = (0.0, 0.0, 2.0), (0.0, WALL_Y, 1.5)
SPOT_ENERGY, SPOT_SIZE_DEG, SPOT_BLEND = 1500.0, 50.0, 0.1
TARGET = (0.0, 0.4, 0.0)
CAMERA_DISTANCE, CAMERA_LENS = 5.0, 30.0


def principled(name, base, metallic=0.0, roughness=0.5, ior=1.5, specular_level=0.5):
    """A node material whose output is one Principled BSDF (Blender's defaults otherwise:
    multiscatter GGX, Specular Tint white, no coat/sheen/transmission)."""
    m = bpy.data.materials.new(name)
    if hasattr(m, "use_nodes") and not m.use_nodes:
        m.use_nodes = True
    bsdf = next(n for n in m.node_tree.nodes if n.type == "BSDF_PRINCIPLED")
    bsdf.inputs["Base Color"].default_value = (*base, 1.0)
    bsdf.inputs["Metallic"].default_value = float(metallic)
    bsdf.inputs["Roughness"].default_value = float(roughness)
    bsdf.inputs["IOR"].default_value = float(ior)
    bsdf.inputs["Specular IOR Level"].default_value = float(specular_level)
    return m


def diffuse_white(name="Diffuse White"):
    return principled(name, WALL_BASE, metallic=0.0, roughness=1.0, specular_level=0.0)


def _quad(name, corners, material, collection):
    me = bpy.data.meshes.new(name)
    me.from_pydata(corners, [], [(0, 1, 2, 3)])
    me.materials.append(material)
    ob = bpy.data.objects.new(name, me)
    collection.objects.link(ob)
    return ob


def dark_scene(name):
    """A new scene with a black world (no light but the scene's own)."""
    scene = bpy.data.scenes.new(name)
    world = bpy.data.worlds.new(f"{name} black")
    if hasattr(world, "use_nodes") and not world.use_nodes:
        world.use_nodes = True
    bg = world.node_tree.nodes.get("Background")
    if bg is not None:
        bg.inputs["Strength"].default_value = 0.0
    world.color = (0.0, 0.0, 0.0)
    scene.world = world
    return scene


def finish(scene, collection, name, lens, location, target, width, height):
    """The camera (``lens`` mm at ``location`` aimed at ``target``) and the still's settings."""
    cam = bpy.data.cameras.new(name)
    cam.lens = lens
    co = bpy.data.objects.new("Camera", cam)
    co.location = location
    collection.objects.link(co)
    _aim(co, target)
    scene.camera = co
    r = scene.render
    r.resolution_x, r.resolution_y, r.resolution_percentage = width, height, 100
    scene.frame_start = scene.frame_end = 1
    scene.eevee.taa_render_samples = 1
    return scene


def camera_location(elevation_deg, distance=CAMERA_DISTANCE, target=TARGET):
    e = math.radians(elevation_deg)
    return (target[0], target[1] - distance * math.cos(e), target[2] + distance * math.sin(e))


def build_scene(metallic, roughness, ior, elevation_deg, width, height, variant="floor", name=None):
    """Create and return the scene (engine left at Blender's default; the caller picks Cycles or
    VSGL). ``metallic``, ``roughness``, ``ior``: the swept Principled BSDF (on the floor, or on the
    wall with ``variant="wall"``); ``elevation_deg``: camera elevation above the floor plane."""
    if variant not in ("floor", "wall"):
        raise ValueError(f"variant must be 'floor' or 'wall', not {variant!r}")
    name = name or f"material m{metallic:g} r{roughness:g} ior{ior:g} e{elevation_deg:g} {variant}"
    scene = dark_scene(name)
    col = scene.collection
    swept = principled(f"{name} swept", FLOOR_BASE, metallic, roughness, ior)
    floor_mat, wall_mat = (swept, diffuse_white(f"{name} white")) if variant == "floor" else \
        (diffuse_white(f"{name} white"), swept)
    s = FLOOR_SIZE / 2
    _quad("Floor", [(-s, -s, 0), (s, -s, 0), (s, s, 0), (-s, s, 0)], floor_mat, col)      # normal +z
    w = WALL_WIDTH / 2
    _quad("Wall", [(-w, WALL_Y, 0), (w, WALL_Y, 0), (w, WALL_Y, WALL_HEIGHT), (-w, WALL_Y, WALL_HEIGHT)],
          wall_mat, col)                                                                      # normal −y
    _spot(col, "Spot", SPOT_LOCATION, SPOT_TARGET, SPOT_ENERGY, SPOT_SIZE_DEG, SPOT_BLEND)
    return finish(scene, col, f"{name} camera", CAMERA_LENS, camera_location(elevation_deg), TARGET, width, height)
