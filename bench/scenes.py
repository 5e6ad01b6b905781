"""The benchmark scenes (procedural and deterministic; evaluation.md §2.3 asks for scenes chosen
for what the method can and cannot model).

* ``open_room``      spot-lit corner: glossy floor, red diffuse wall, glossy gold wall; little
                     indirect occlusion — where the method should shine.
* ``glossy_glossy``  near-mirror floor (roughness 0.05) facing a glossy copper wall, plus an
                     off-screen bounce source behind the camera (a white panel under its own spot).
* ``occluded``       the open room with a large box between the lit wall and half of the floor —
                     indirect shadows (bench/visibility.py).
* ``grazing``        grazing views over a Phong-1000-like metal floor (GGX α = 0.0447, the Phong
                     exponent ↔ α map of core.brdf) towards a lit wall 8 m away.
* ``two_rooms``      two 4 × 4 m rooms without a ceiling, seen from above, a 10 cm wall between
                     them; a spot lights room A's far wall: room B (right half) gets no bounce
                     light at all in Cycles — the leak test (bench/visibility.py).
* ``doorway``        the same with a 1 × 2 m door in the wall: room B is lit through it only.
World strength 0 everywhere: the indirect term is all one-bounce light from the spots.
"""
import math

import bpy
from mathutils import Vector

from vsgl_addon.demo import _box, _material, _plane, still_settings

SCENES = ("open_room", "glossy_glossy", "occluded", "grazing", "two_rooms", "doorway")


def _slab(name, lo, hi, material, col):
    """An axis-aligned box from corner ``lo`` to ``hi``."""
    ob = _box(name, 1.0, tuple(0.5 * (a + b) for a, b in zip(lo, hi)), material, col)
    ob.scale = tuple(b - a for a, b in zip(lo, hi))
    return ob


def _two_rooms(col, door, wall=0.1):
    """Rooms A (x < 0) and B (x > 0), 4 × 4 × 2.5 m, a middle wall ``wall`` m thick, no ceiling."""
    white = _material("White", (0.8, 0.8, 0.8), roughness=0.9)
    floor = _glossy("Floor", (0.5, 0.45, 0.4), 0.35)
    _slab("Floor", (-4.1, -2.1, -0.1), (4.1, 2.1, 0.0), floor, col)
    h = 2.5
    for name, lo, hi in (("Wall A", (-4.1, -2.1, 0), (-4.0, 2.1, h)), ("Wall B", (4.0, -2.1, 0), (4.1, 2.1, h)),
                         ("Wall S", (-4.1, -2.1, 0), (4.1, -2.0, h)), ("Wall N", (-4.1, 2.0, 0), (4.1, 2.1, h))):
        _slab(name, lo, hi, white, col)
    t = 0.5 * wall
    if door:      # a 1 m × 2 m door at y ∈ [−0.5, 0.5]
        _slab("Middle S", (-t, -2.0, 0), (t, -0.5, h), white, col)
        _slab("Middle N", (-t, 0.5, 0), (t, 2.0, h), white, col)
        _slab("Lintel", (-t, -0.5, 2.0), (t, 0.5, h), white, col)
    else:
        _slab("Middle", (-t, -2.0, 0), (t, 2.0, h), white, col)
    _spot(col, "Spot", (-1.0, 0.0, 2.2), (-4.0, 0.0, 1.0), 3000.0, 70.0)


def _aim(obj, target):
    d = Vector(target) - obj.location
    obj.rotation_euler = d.to_track_quat("-Z", "Y").to_euler()


def _spot(col, name, location, target, energy, size_deg, blend=0.1):
    light = bpy.data.lights.new(name, "SPOT")
    light.energy = energy
    light.spot_size = math.radians(size_deg)
    light.spot_blend = blend
    light.shadow_soft_size = 0.0
    light.use_soft_falloff = False
    ob = bpy.data.objects.new(name, light)
    ob.location = location
    col.objects.link(ob)
    _aim(ob, target)
    return ob


def _camera(scene, location, target, lens=24.0):
    cam = bpy.data.cameras.new("Camera")
    cam.lens = lens
    ob = bpy.data.objects.new("Camera", cam)
    ob.location = location
    scene.collection.objects.link(ob)
    _aim(ob, target)
    scene.camera = ob


def _glossy(name, base, roughness, metallic=0.0, level=1.0):
    m = _material(name, base, metallic=metallic, roughness=roughness)
    m.node_tree.nodes["Principled BSDF"].inputs["Specular IOR Level"].default_value = level
    return m


def black_world(scene):
    """A world of strength 0: only the scene's lights light it."""
    world = bpy.data.worlds.new("Black")
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
    scene.world = world


def build(name, width, height, wall=0.1):
    """Create scene ``name`` at ``width × height`` and return it (the benchmark drives the
    pipeline directly, so the extension need not be installed); ``wall``: the middle wall's
    thickness of ``two_rooms`` and ``doorway``."""
    scene = bpy.data.scenes.new(f"bench {name}")
    col = scene.collection
    black_world(scene)
    if name in ("open_room", "occluded"):
        _plane("Floor", 6.0, (0, 0, 0), (0, 0, 0), _glossy("Floor", (0.3, 0.3, 0.32), 0.15), col)
        _plane("Red Wall", 6.0, (3.0, 0, 3.0), (0, -math.pi / 2, 0), _material("Red", (0.8, 0.12, 0.08), roughness=0.9), col)
        _plane("Gold Wall", 6.0, (0, 3.0, 3.0), (math.pi / 2, 0, 0),
               _glossy("Gold", (1.0, 0.78, 0.34), 0.3, metallic=1.0), col)
        _spot(col, "Spot", (-0.5, -1.0, 2.6), (3.0, 0.3, 1.3), 2500.0, 55.0)
        if name == "occluded":
            _box("Blocker", 1.6, (1.6, -0.6, 0.8), _material("Grey", (0.5, 0.5, 0.5), roughness=0.8), col)
        _camera(scene, (-2.6, -2.8, 1.9), (1.6, 1.2, 0.6))
    elif name == "glossy_glossy":
        _plane("Mirror Floor", 8.0, (0, 0, 0), (0, 0, 0), _glossy("Silver", (0.9, 0.9, 0.92), 0.05, metallic=1.0), col)
        _plane("Copper Wall", 6.0, (2.5, 0, 3.0), (0, -math.pi / 2, 0),
               _glossy("Copper", (0.95, 0.64, 0.54), 0.2, metallic=1.0), col)
        _plane("Panel", 3.0, (-3.2, 0, 1.5), (0, math.pi / 2, 0), _material("White", (0.85, 0.85, 0.85), roughness=1.0), col)
        _spot(col, "Spot", (0.0, -1.5, 2.8), (2.5, 0.0, 1.2), 2500.0, 50.0)
        _spot(col, "Panel Spot", (-1.2, 0.0, 2.9), (-3.2, 0.0, 1.5), 1500.0, 60.0)   # lights the panel behind the camera
        _camera(scene, (-1.6, -0.4, 1.1), (2.5, 0.3, 0.8), lens=28.0)
    elif name == "grazing":
        _plane("Floor", 24.0, (0, 4.0, 0), (0, 0, 0), _glossy("Phong 1000 Metal", (0.9, 0.9, 0.9), 0.2114, metallic=1.0), col)
        _plane("Lit Wall", 6.0, (0, 10.0, 3.0), (math.pi / 2, 0, 0), _material("White", (0.85, 0.85, 0.85), roughness=1.0), col)
        _spot(col, "Spot", (0.0, 6.0, 3.5), (0.0, 10.0, 2.0), 6000.0, 60.0)
        _camera(scene, (0.0, -2.0, 0.35), (0.0, 8.0, 0.0), lens=35.0)
    elif name in ("two_rooms", "doorway"):
        _two_rooms(col, door=name == "doorway", wall=wall)
        _camera(scene, (0.0, 0.0, 11.0), (0.0, 0.0, 0.0), lens=30.0)
    else:
        raise ValueError(f"unknown bench scene {name!r}; expected one of {SCENES}")
    still_settings(scene, width, height)
    return scene
