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
* ``door_gap``       the same with a door ajar by 5 cm.
* ``big_rooms``      ``two_rooms`` 3.75 × as large (30 m across), the wall still 10 cm thick.
* ``colonnade``      an arcade's walkway under a roof, open to a sunlit court through six pillars:
                     bounce light from the court, nothing in the way but the pillars.
* ``window_room``    a closed 4 × 4 m room with a window on a sunlit 60 m ground (bench/window_room.py);
  ``window_sky``     the same under a blue sky of strength 1 as well.
World strength 0 everywhere but ``window_sky``: the indirect term is one-bounce light from the lights.
"""
import math

import bpy
from mathutils import Vector

from vsgl_addon.demo import _box, _material, _plane, still_settings

SCENES = ("open_room", "glossy_glossy", "occluded", "grazing", "two_rooms", "doorway", "door_gap", "big_rooms",
          "colonnade", "window_room", "window_sky")


def _slab(name, lo, hi, material, col):
    """An axis-aligned box from corner ``lo`` to ``hi``."""
    ob = _box(name, 1.0, tuple(0.5 * (a + b) for a, b in zip(lo, hi)), material, col)
    ob.scale = tuple(b - a for a, b in zip(lo, hi))
    return ob


def _two_rooms(col, door, wall=0.1, scale=1.0):
    """Rooms A (x < 0) and B (x > 0), 4 × 4 × 2.5 m times ``scale``, a middle wall ``wall`` m
    thick (whatever the scale), no ceiling; ``door``: the door's width in m (0: none), 2 m × scale
    high at y = 0. The spot in room A keeps its irradiance at every scale (energy × scale²)."""
    white = _material("White", (0.8, 0.8, 0.8), roughness=0.9)
    floor = _glossy("Floor", (0.5, 0.45, 0.4), 0.35)
    s = float(scale)
    x, y, h = 4.0 * s, 2.0 * s, 2.5 * s
    _slab("Floor", (-x - 0.1, -y - 0.1, -0.1), (x + 0.1, y + 0.1, 0.0), floor, col)
    for name, lo, hi in (("Wall A", (-x - 0.1, -y - 0.1, 0), (-x, y + 0.1, h)),
                         ("Wall B", (x, -y - 0.1, 0), (x + 0.1, y + 0.1, h)),
                         ("Wall S", (-x - 0.1, -y - 0.1, 0), (x + 0.1, -y, h)),
                         ("Wall N", (-x - 0.1, y, 0), (x + 0.1, y + 0.1, h))):
        _slab(name, lo, hi, white, col)
    t, d = 0.5 * wall, 0.5 * door
    if door:
        _slab("Middle S", (-t, -y, 0), (t, -d, h), white, col)
        _slab("Middle N", (-t, d, 0), (t, y, h), white, col)
        _slab("Lintel", (-t, -d, 2.0 * s), (t, d, h), white, col)
    else:
        _slab("Middle", (-t, -y, 0), (t, y, h), white, col)
    _spot(col, "Spot", (-1.0 * s, 0.0, 2.2 * s), (-4.0 * s, 0.0, 1.0 * s), 3000.0 * s * s, 70.0)


def _colonnade(col):
    """An arcade: a walkway 3 m deep under a roof 3.5 m up, open to a sunlit court through a row of
    six 0.4 m pillars 2 m apart; a back wall behind the walkway. The court floor, lit by the sun,
    lights the walkway's ceiling and back wall between the pillars' shadows (false shadows: the
    open arcade's failure of one viewpoint per cluster)."""
    white = _material("White", (0.8, 0.8, 0.8), roughness=0.9)
    stone = _material("Stone", (0.6, 0.55, 0.45), roughness=0.9)
    _slab("Court", (-8.0, -8.0, -0.1), (8.0, 8.0, 0.0), stone, col)
    _slab("Roof", (-7.0, 3.0, 3.5), (7.0, 6.2, 3.8), white, col)
    _slab("Back Wall", (-7.0, 6.0, 0.0), (7.0, 6.2, 3.5), white, col)
    for i in range(6):
        xc = -5.0 + 2.0 * i
        _slab(f"Pillar {i}", (xc - 0.2, 3.0, 0.0), (xc + 0.2, 3.4, 3.5), white, col)
    sun = bpy.data.lights.new("Sun", "SUN")
    sun.energy, sun.angle = 5.0, 0.0
    ob = bpy.data.objects.new("Sun", sun)
    ob.location = (0.0, 0.0, 10.0)
    col.objects.link(ob)
    _aim(ob, (0.3, -0.6, 9.0))            # from behind the arcade onto the court: the walkway in shade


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
    elif name in ("two_rooms", "doorway", "door_gap"):
        _two_rooms(col, door={"two_rooms": 0.0, "doorway": 1.0, "door_gap": 0.05}[name], wall=wall)
        _camera(scene, (0.0, 0.0, 11.0), (0.0, 0.0, 0.0), lens=30.0)
    elif name == "big_rooms":
        _two_rooms(col, door=0.0, wall=wall, scale=3.75)        # 30 m across, the wall still 10 cm
        _camera(scene, (0.0, 0.0, 41.0), (0.0, 0.0, 0.0), lens=30.0)
    elif name == "colonnade":
        _colonnade(col)
        _camera(scene, (-4.0, 4.2, 1.6), (3.0, 5.2, 2.4), lens=20.0)
    elif name in ("window_room", "window_sky"):
        import window_room
        bpy.data.scenes.remove(scene)
        scene = window_room.build(width, height)
        if name == "window_sky":       # a blue sky of strength 1 as well as the sun
            scene.world.node_tree.nodes["Background"].inputs["Color"].default_value = (0.3, 0.5, 1.0, 1.0)
            scene.world.node_tree.nodes["Background"].inputs["Strength"].default_value = 1.0
    else:
        raise ValueError(f"unknown bench scene {name!r}; expected one of {SCENES}")
    still_settings(scene, width, height)
    return scene
