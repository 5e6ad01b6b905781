"""A sunlit room with a window (issue 27, deliverable 4): a closed 4 × 4 × 3 m box room (10 cm
walls and roof) standing on a 60 × 60 m ground, a 1 × 1.5 m window hole in its −x wall, the sun
(5 W/m², angle 0) falling through the window onto the floor, the camera inside looking at the
sunlit patch and the window wall; black world. The room's floor is the ground plane itself.

Pure bpy, like the other bench scenes (bench/scenes.py helpers).
"""
import math

import bpy

from scenes import _aim, _camera, _slab, black_world
from vsgl_addon.demo import _material, _plane, still_settings

HALF, HEIGHT, WALL = 2.0, 3.0, 0.1
#: the window: y from −0.5 to 0.5, z from 0.8 to 2.3 in the x = −2 wall
WINDOW = (-0.5, 0.5, 0.8, 2.3)
SUN_STRENGTH = 5.0
SUN_ELEVATION_DEG, SUN_AZIMUTH_DEG = 35.0, 15.0
CAMERA = ((1.7, 1.6, 1.7), (-0.8, -0.6, 0.4), 16.0)


def sun_direction(elevation_deg=SUN_ELEVATION_DEG, azimuth_deg=SUN_AZIMUTH_DEG):
    """The sun's travel direction: into the room through the window (+x), ``azimuth`` towards +y."""
    e, a = math.radians(elevation_deg), math.radians(azimuth_deg)
    return (math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), -math.sin(e))


def floor_patch(direction=None):
    """(x0, x1, y0, y1): the floor rectangle the window's sunlight lands on (an outer bound)."""
    d = sun_direction() if direction is None else direction
    y0, y1, z0, z1 = WINDOW
    run = [-HALF + z / -d[2] * d[0] for z in (z0, z1)]
    side = [z / -d[2] * d[1] for z in (z0, z1)]
    return run[0], run[1], y0 + min(side), y1 + max(side)


def build(width, height):
    """The scene at ``width × height`` (returned; the benchmark and tests drive the pipeline)."""
    scene = bpy.data.scenes.new("bench window room")
    col = scene.collection
    black_world(scene)
    white = _material("White", (0.8, 0.8, 0.8), roughness=0.9)
    _plane("Ground", 60.0, (0, 0, 0), (0, 0, 0), _material("Ground", (0.45, 0.4, 0.3), roughness=1.0), col)
    h, t = HALF, WALL
    y0, y1, z0, z1 = WINDOW
    for name, lo, hi in (("Wall +x", (h, -h - t, 0), (h + t, h + t, HEIGHT)),
                         ("Wall -y", (-h - t, -h - t, 0), (h + t, -h, HEIGHT)),
                         ("Wall +y", (-h - t, h, 0), (h + t, h + t, HEIGHT)),
                         ("Window wall S", (-h - t, -h, 0), (-h, y0, HEIGHT)),
                         ("Window wall N", (-h - t, y1, 0), (-h, h, HEIGHT)),
                         ("Sill", (-h - t, y0, 0), (-h, y1, z0)),
                         ("Lintel", (-h - t, y0, z1), (-h, y1, HEIGHT)),
                         ("Roof", (-h - t, -h - t, HEIGHT), (h + t, h + t, HEIGHT + t))):
        _slab(name, lo, hi, white, col)
    sun = bpy.data.lights.new("Sun", "SUN")
    sun.energy = SUN_STRENGTH
    sun.angle = 0.0
    ob = bpy.data.objects.new("Sun", sun)
    ob.location = (-10.0, 0.0, 10.0)
    col.objects.link(ob)
    d = sun_direction()
    _aim(ob, tuple(ob.location[i] + d[i] for i in range(3)))
    location, target, lens = CAMERA
    _camera(scene, location, target, lens)
    still_settings(scene, width, height)
    return scene
