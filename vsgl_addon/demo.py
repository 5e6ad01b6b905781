"""The built-in demo scene: a spot light on a coloured diffuse wall, a glossy floor (roughness
0.15), a glossy metal sphere and a diffuse box — built by script so it is deterministic."""
from __future__ import annotations

import math

import bpy


def _material(name, base, metallic=0.0, roughness=0.5):
    m = bpy.data.materials.new(name)
    tree = m.node_tree
    bsdf = next(n for n in tree.nodes if n.type == "BSDF_PRINCIPLED")
    bsdf.inputs["Base Color"].default_value = (*base, 1.0)
    bsdf.inputs["Metallic"].default_value = metallic
    bsdf.inputs["Roughness"].default_value = roughness
    return m


def _plane(name, size, location, rotation, material, collection):
    me = bpy.data.meshes.new(name)
    s = size / 2
    me.from_pydata([(-s, -s, 0), (s, -s, 0), (s, s, 0), (-s, s, 0)], [], [(0, 1, 2, 3)])
    ob = bpy.data.objects.new(name, me)
    ob.location, ob.rotation_euler = location, rotation
    me.materials.append(material)
    collection.objects.link(ob)
    return ob


def _box(name, size, location, material, collection):
    s = size / 2
    verts = [(x, y, z) for x in (-s, s) for y in (-s, s) for z in (-s, s)]
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    me = bpy.data.meshes.new(name)
    me.from_pydata(verts, [], faces)
    ob = bpy.data.objects.new(name, me)
    ob.location = location
    me.materials.append(material)
    collection.objects.link(ob)
    return ob


def _sphere(name, radius, location, material, collection, segments=48, rings=24):
    verts, faces = [], []
    for i in range(rings + 1):
        th = math.pi * i / rings
        for j in range(segments):
            ph = 2 * math.pi * j / segments
            verts.append((radius * math.sin(th) * math.cos(ph), radius * math.sin(th) * math.sin(ph),
                          radius * math.cos(th)))
    for i in range(rings):
        for j in range(segments):
            a, b = i * segments + j, i * segments + (j + 1) % segments
            faces.append((a, b, b + segments, a + segments))
    me = bpy.data.meshes.new(name)
    me.from_pydata(verts, [], faces)
    for p in me.polygons:
        p.use_smooth = True
    ob = bpy.data.objects.new(name, me)
    ob.location = location
    me.materials.append(material)
    collection.objects.link(ob)
    return ob


def build_demo_scene(name="VSGL Demo", width=480, height=270):
    """Create and return the demo scene (engine VSGL, EEVEE at 1 sample for the direct twin)."""
    scene = bpy.data.scenes.new(name)
    col = scene.collection
    floor = _material("Glossy Floor", (0.35, 0.35, 0.38), metallic=0.0, roughness=0.15)
    floor.node_tree.nodes["Principled BSDF"].inputs["Specular IOR Level"].default_value = 1.0
    wall = _material("Red Wall", (0.8, 0.12, 0.08), roughness=0.9)
    metal = _material("Gold Metal", (1.0, 0.78, 0.34), metallic=1.0, roughness=0.2)
    diffuse = _material("Blue Diffuse", (0.1, 0.25, 0.8), roughness=0.8)
    _plane("Floor", 8.0, (0, 0, 0), (0, 0, 0), floor, col)
    _plane("Wall", 8.0, (2.5, 0, 4.0), (0, -math.pi / 2, 0), wall, col)
    _sphere("Metal Sphere", 0.6, (0.6, -1.2, 0.6), metal, col)
    _box("Diffuse Box", 1.0, (0.9, 1.3, 0.5), diffuse, col)
    light = bpy.data.lights.new("Spot", "SPOT")
    light.energy = 2000.0
    light.spot_size = math.radians(60)
    light.spot_blend = 0.15
    light.shadow_soft_size = 0.0
    lo = bpy.data.objects.new("Spot", light)
    lo.location = (-1.5, 0.0, 3.0)
    lo.rotation_euler = (0.0, math.radians(-60), 0.0)   # aims at the wall
    col.objects.link(lo)
    cam = bpy.data.cameras.new("Camera")
    cam.lens = 28
    co = bpy.data.objects.new("Camera", cam)
    co.location = (-5.5, -3.0, 2.2)
    co.rotation_euler = (math.radians(78), 0.0, math.radians(-62))
    col.objects.link(co)
    scene.camera = co
    world = bpy.data.worlds.new("Dim World")
    scene.world = world
    bg = world.node_tree.nodes.get("Background")
    if bg is not None:
        bg.inputs["Color"].default_value = (0.02, 0.02, 0.025, 1.0)
        bg.inputs["Strength"].default_value = 1.0
    scene.render.engine = "VSGL"
    still_settings(scene, width, height)
    return scene


def still_settings(scene, width, height):
    """Output size, one frame, and EEVEE at 1 sample without ray tracing (the direct twin's cost)."""
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = 100
    scene.eevee.taa_render_samples = 1
    scene.eevee.use_raytracing = False
    scene.frame_start = scene.frame_end = 1
