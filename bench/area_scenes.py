"""Scenes lit by area lights and emissive surfaces, each with a spot-lit twin (issue 14).

    room      bench/room_scene.py (three walls, glossy floor, metal block), its spot replaced by
              ``source``: "spot" (the room's own 1000 W spot), "area" (an area light facing down at
              ``ROOM_LIGHT`` — ``shape``, ``size``, ``size_y``, ``spread``, ``normalize`` and
              ``energy`` as keyword arguments), or "emissive" (a plane of the same size and place
              whose Emission strength gives the area light's radiance L = P/(πA)).
    cornell   a 2 × 2 × 2 m box open to the camera (red left wall, green right, white back, floor
              and ceiling, a tall and a short white block); "emissive": its classic light, a
              0.5 × 0.5 m quad 1 cm under the ceiling, Emission strength ``CORNELL_STRENGTH``;
              "area": an area light of that size, place and power; "spot": a point-sized spot
              there aimed straight down (120° cone).

Pure bpy, like the other bench scenes: renders with Cycles and with the installed VSGL engine.
"""
import math

import bpy

import room_scene
from material_scene import WALL_BASE, dark_scene, finish, principled
from scenes import _spot

ROOM_LIGHT = (0.0, 0.6, 2.3)
ROOM_AREA_ENERGY = 400.0
CORNELL_LIGHT = (0.0, 0.0, 1.99)
CORNELL_LIGHT_SIZE = 0.5
CORNELL_STRENGTH = 40.0          # W/(m²·sr): the quad emits π·L·A = 31 W from each side
CORNELL_SPOT_ENERGY = 400.0


def diffuse(name, base):
    return principled(name, base, metallic=0.0, roughness=1.0, specular_level=0.0)


def emission_material(name, strength, color=(1.0, 1.0, 1.0), one_sided=False):
    """Emission of ``strength`` W/(m²·sr); ``one_sided``: black from behind (a Mix Shader driven by
    Geometry › Backfacing)."""
    m = bpy.data.materials.new(name)
    nt = m.node_tree
    nt.nodes.clear()
    em = nt.nodes.new("ShaderNodeEmission")
    em.inputs["Color"].default_value = (*color, 1.0)
    em.inputs["Strength"].default_value = strength
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    shader = em.outputs[0]
    if one_sided:
        mix = nt.nodes.new("ShaderNodeMixShader")
        nt.links.new(nt.nodes.new("ShaderNodeNewGeometry").outputs["Backfacing"], mix.inputs["Fac"])
        nt.links.new(shader, mix.inputs[1])
        nt.links.new(nt.nodes.new("ShaderNodeBsdfTransparent").outputs[0], mix.inputs[2])
        shader = mix.outputs[0]
    nt.links.new(shader, out.inputs["Surface"])
    return m


def area_light(col, name, location, energy, shape="SQUARE", size=1.0, size_y=None, spread=math.pi,
               normalize=True, rotation=(0.0, 0.0, 0.0)):
    light = bpy.data.lights.new(name, "AREA")
    light.energy = energy
    light.shape = shape
    light.size = size
    light.size_y = size if size_y is None else size_y
    light.spread = spread
    light.normalize = normalize
    ob = bpy.data.objects.new(name, light)
    ob.location = location
    ob.rotation_euler = rotation
    col.objects.link(ob)
    return ob


def emissive_plane(col, name, location, size, strength, size_y=None, rotation=(0.0, 0.0, 0.0), one_sided=False):
    """A flat quad facing −Z (as an area light does) emitting ``strength`` W/(m²·sr)."""
    sx, sy = 0.5 * size, 0.5 * (size if size_y is None else size_y)
    me = bpy.data.meshes.new(name)
    me.from_pydata([(-sx, -sy, 0), (-sx, sy, 0), (sx, sy, 0), (sx, -sy, 0)], [], [(0, 1, 2, 3)])
    me.materials.append(emission_material(f"{name} emission", strength, one_sided=one_sided))
    ob = bpy.data.objects.new(name, me)
    ob.location = location
    ob.rotation_euler = rotation
    col.objects.link(ob)
    return ob


def room(width, height, source="area", energy=ROOM_AREA_ENERGY, **light):
    """The new-user room lit by ``source`` (module docstring)."""
    scene = room_scene.build_room(width, height, name=f"VSGL room {source}")
    if source == "spot":
        return scene
    bpy.data.objects.remove(bpy.data.objects["Spot"])
    col = scene.collection
    if source == "area":
        area_light(col, "Area", ROOM_LIGHT, energy, **light)
    else:
        size = light.get("size", 1.0)
        emissive_plane(col, "Panel", ROOM_LIGHT, size, energy / (math.pi * size * light.get("size_y", size)),
                       light.get("size_y"))
    return scene


def _box(name, center, size, rot_z, material, col):
    me = bpy.data.meshes.new(name)
    dx, dy, h = (0.5 * size[0], 0.5 * size[1], size[2])
    v = [(-dx, -dy, 0), (dx, -dy, 0), (dx, dy, 0), (-dx, dy, 0), (-dx, -dy, h), (dx, -dy, h), (dx, dy, h), (-dx, dy, h)]
    me.from_pydata(v, [], [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)])
    me.materials.append(material)
    ob = bpy.data.objects.new(name, me)
    ob.location = (*center, 0.0)
    ob.rotation_euler = (0.0, 0.0, math.radians(rot_z))
    col.objects.link(ob)
    return ob


def cornell(width, height, source="emissive", one_sided=False):
    """The Cornell box lit by ``source`` (module docstring)."""
    scene = dark_scene(f"VSGL cornell {source}")
    col = scene.collection
    white, red, green = diffuse("cb white", WALL_BASE), diffuse("cb red", (0.63, 0.065, 0.05)), \
        diffuse("cb green", (0.14, 0.45, 0.091))
    q = room_scene._quad
    q("Floor", [(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)], (0, 0, 1), white, col)
    q("Ceiling", [(-1, -1, 2), (1, -1, 2), (1, 1, 2), (-1, 1, 2)], (0, 0, -1), white, col)
    q("Back", [(-1, 1, 0), (1, 1, 0), (1, 1, 2), (-1, 1, 2)], (0, -1, 0), white, col)
    q("Left", [(-1, -1, 0), (-1, 1, 0), (-1, 1, 2), (-1, -1, 2)], (1, 0, 0), red, col)
    q("Right", [(1, -1, 0), (1, 1, 0), (1, 1, 2), (1, -1, 2)], (-1, 0, 0), green, col)
    _box("Tall", (-0.35, 0.35), (0.6, 0.6, 1.2), 18.0, white, col)
    _box("Short", (0.35, -0.35), (0.6, 0.6, 0.6), -18.0, white, col)
    a = CORNELL_LIGHT_SIZE ** 2
    if source == "emissive":
        emissive_plane(col, "Light", CORNELL_LIGHT, CORNELL_LIGHT_SIZE, CORNELL_STRENGTH, one_sided=one_sided)
    elif source == "area":
        # the quad's two sides emit 2·π·L·A; the area light's one side gets that power
        area_light(col, "Light", CORNELL_LIGHT, 2.0 * math.pi * CORNELL_STRENGTH * a, size=CORNELL_LIGHT_SIZE)
    else:
        _spot(col, "Light", CORNELL_LIGHT, (0.0, 0.0, 0.0), CORNELL_SPOT_ENERGY, 120.0, 0.1)
    return finish(scene, col, "cornell camera", 32.0, (0.0, -3.6, 1.0), (0.0, 0.0, 1.0), width, height)


NEAR_LIGHT_SIZE, NEAR_LIGHT_HEIGHT, NEAR_ENERGY = 2.0, 0.4, 300.0


def near_field(width, height, source="area", **light):
    """A 2 × 2 m area light facing down 0.4 m above a white floor, 0.3 m from a white wall (x = 1.3):
    the floor's bounce onto the wall comes from within one light size of the light."""
    scene = dark_scene(f"VSGL near field {source}")
    col = scene.collection
    white = diffuse("nf white", WALL_BASE)
    q = room_scene._quad
    q("Floor", [(-3, -3, 0), (1.3, -3, 0), (1.3, 3, 0), (-3, 3, 0)], (0, 0, 1), white, col)
    q("Wall", [(1.3, -3, 0), (1.3, 3, 0), (1.3, 3, 2.5), (1.3, -3, 2.5)], (-1, 0, 0), white, col)
    if source == "area":
        area_light(col, "Area", (0.0, 0.0, NEAR_LIGHT_HEIGHT), NEAR_ENERGY, size=NEAR_LIGHT_SIZE, **light)
    else:
        _spot(col, "Spot", (0.0, 0.0, NEAR_LIGHT_HEIGHT), (0.0, 0.0, 0.0), NEAR_ENERGY, 150.0, 0.1)
    return finish(scene, col, "near camera", 30.0, (-2.5, -3.5, 2.2), (0.9, 0.0, 0.6), width, height)


def wall_floor(width, height, source="area", rotation=(0.0, math.radians(-90.0), 0.0), energy=300.0,
               one_sided=False, **light):
    """The unoccluded units scene (tests/blender/test_light_units.py): a white floor and a red wall
    at x = 2, lit by an area emitter at (1, 0, 1.2) whose −Z turns to +X (the wall) by default.
    ``source``: "area" (``shape``, ``size``, ``size_y``, ``spread``, ``normalize``), "emissive" (a
    quad of the same size, Emission strength = P/(πA); ``one_sided``: black from behind),
    "principled" (the same through a Principled BSDF's Emission), "textured" (a quad whose emission
    colour is a Checker Texture)."""
    scene = dark_scene(f"VSGL wall floor {source}")
    col = scene.collection
    q = room_scene._quad
    q("Floor", [(-2, -2, 0), (2, -2, 0), (2, 2, 0), (-2, 2, 0)], (0, 0, 1), diffuse("wf white", WALL_BASE), col)
    q("Wall", [(2, -2, 0), (2, 2, 0), (2, 2, 3), (2, -2, 3)], (-1, 0, 0), diffuse("wf red", (0.8, 0.2, 0.1)), col)
    where = (1.0, 0.0, 1.2)
    if source == "area":
        area_light(col, "Area", where, energy, rotation=rotation, **light)
    else:
        size, size_y = light.get("size", 1.0), light.get("size_y", light.get("size", 1.0))
        quad = emissive_plane(col, "Panel", where, size, energy / (math.pi * size * size_y), size_y, rotation,
                              one_sided)
        if source in ("principled", "textured"):
            strength = energy / (math.pi * size * size_y)
            m = principled("wf emissive", (0.0, 0.0, 0.0), roughness=1.0, specular_level=0.0)
            bsdf = next(n for n in m.node_tree.nodes if n.type == "BSDF_PRINCIPLED")
            bsdf.inputs["Emission Strength"].default_value = strength
            if source == "textured":       # a 4 × 4 checker of white and dark grey over the quad
                tex = m.node_tree.nodes.new("ShaderNodeTexChecker")
                tex.inputs["Scale"].default_value = 4.0
                tex.inputs["Color1"].default_value = (1.0, 1.0, 1.0, 1.0)
                tex.inputs["Color2"].default_value = (0.2, 0.2, 0.2, 1.0)
                coord = m.node_tree.nodes.new("ShaderNodeTexCoord")
                m.node_tree.links.new(coord.outputs["Generated"], tex.inputs["Vector"])
                m.node_tree.links.new(tex.outputs["Color"], bsdf.inputs["Emission Color"])
            quad.data.materials[0] = m
    cam = (-1.8, -2.2, 2.4)
    return finish(scene, col, "wf camera", 28.0, cam, (1.0, 0.3, 0.5), width, height)
