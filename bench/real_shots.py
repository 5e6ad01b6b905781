"""The standard shots of the third-party scenes (``../shared/scenes/README.md``), built in bpy.

    import real_shots
    scene = real_shots.build("sponza_sun")            # the current file is replaced
    real_shots.SHOTS                                   # name → (scene file, builder)

Each builder loads its scene into a fresh file (OBJ through Blender's default importer, a .blend
as saved), sets the README's camera, lights and a black world, and returns the scene at the shot's
192×108. ``available()`` says whether the scenes folder is there (a user's clone has none).
"""
import math
import os

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENES = os.path.normpath(os.path.join(ROOT, "..", "shared", "scenes"))
SIZE = (192, 108)


def available():
    return os.path.isdir(SCENES)


def path(*parts):
    return os.path.join(SCENES, *parts)


def snapshot(scene, width=None, height=None):
    """The engine's export of ``scene`` (scene/export.export_scene) at ``width × height``, by
    default its render resolution: the frame the benches run the pipeline on."""
    import bpy
    from vsgl_addon.scene.export import export_scene
    width = scene.render.resolution_x if width is None else width
    height = scene.render.resolution_y if height is None else height
    with bpy.context.temp_override(scene=scene, view_layer=scene.view_layers[0]):
        return export_scene(bpy.context.evaluated_depsgraph_get(), width, height)


def _black_world(scene):
    import bpy
    world = bpy.data.worlds.new("Black")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Color"].default_value = (0.0, 0.0, 0.0, 1.0)
    scene.world = world


def _camera(scene, location, target, lens=None, fov_deg=None):
    import bpy
    from mathutils import Vector
    cam = bpy.data.objects.new("ShotCamera", bpy.data.cameras.new("ShotCamera"))
    scene.collection.objects.link(cam)
    cam.location = location
    cam.rotation_euler = (Vector(target) - Vector(location)).to_track_quat("-Z", "Y").to_euler()
    if fov_deg is not None:
        cam.data.lens_unit = "FOV"
        cam.data.angle = math.radians(fov_deg)
    else:
        cam.data.lens = lens
    scene.camera = cam
    return cam


def _finish(scene, size=SIZE):
    scene.render.resolution_x, scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    scene.render.use_border = False
    _black_world(scene)
    return scene


def sun_rotation(direction):
    """The rotation whose −Z is ``direction`` (a sun shines along its −Z)."""
    from mathutils import Vector
    return Vector(direction).normalized().to_track_quat("-Z", "Y").to_euler()


def _sponza(sun_x=0.35):
    import bpy
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    bpy.ops.wm.obj_import(filepath=path("sponza_dabrovic", "sponza_textured.obj"))
    _camera(scene, (-9.0, 0.0, 2.0), (6.0, 0.0, 3.0), fov_deg=77.36)
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    sun.data.energy, sun.data.angle = 5.0, 0.0
    sun.rotation_euler = sun_rotation((sun_x, 0.25, -1.0))
    scene.collection.objects.link(sun)
    return _finish(scene)


def sponza_sun():
    return _sponza()


MOVING_X = [0.35 + 0.01 * i for i in range(9)]


def sponza_sun_moving():
    """Nine frames (1…9), the sun's x going 0.35 … 0.43 (0.57° a frame), keyed on every frame."""
    import bpy
    scene = _sponza()
    sun = bpy.data.objects["Sun"]
    for frame, x in enumerate(MOVING_X, start=1):
        sun.rotation_euler = sun_rotation((x, 0.25, -1.0))
        sun.keyframe_insert("rotation_euler", frame=frame)
    scene.frame_start, scene.frame_end = 1, len(MOVING_X)
    scene.frame_set(1)
    return scene


def veach_ajar():
    import bpy
    bpy.ops.wm.open_mainfile(filepath=path("veach_ajar", "veach_ajar.blend"))
    return _finish(bpy.context.scene)


def veach_point():
    import bpy
    scene = veach_ajar()
    bpy.data.objects.remove(bpy.data.objects["Light_emitter_quad"])
    light = bpy.data.objects.new("Point", bpy.data.lights.new("Point", "POINT"))
    light.data.energy, light.data.shadow_soft_size = 3000.0, 0.0
    light.location = (-4.4, 4.8, 1.5)
    scene.collection.objects.link(light)
    return scene


def washitsu():
    import bpy
    bpy.ops.wm.open_mainfile(filepath=path("blend_washitsu_room", "Room.blend"))
    return _finish(bpy.context.scene)


def _cornell():
    import bpy
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    bpy.ops.wm.obj_import(filepath=path("cornell_mcguire", "CornellBox-Original.obj"))
    _camera(scene, (0.0, -3.9, 1.0), (0.0, 0.0, 1.0), lens=35.0)
    return scene


def cornell_emissive():
    return _finish(_cornell())


def cornell_spot():
    import bpy
    scene = _cornell()
    quad = bpy.data.materials["light"].node_tree.nodes["Principled BSDF"]
    quad.inputs["Emission Strength"].default_value = 0.0
    spot = bpy.data.objects.new("Spot", bpy.data.lights.new("Spot", "SPOT"))
    spot.data.energy, spot.data.shadow_soft_size, spot.data.spot_size = 60.0, 0.0, 2.6
    spot.location = (0.0, 0.0, 1.95)            # a light's −Z is its axis: identity aims down
    scene.collection.objects.link(spot)
    return _finish(scene)


#: name → (the scene file it reads, its builder); the file keys the cached references
SHOTS = {
    "sponza_sun": (("sponza_dabrovic", "sponza_textured.obj"), sponza_sun),
    "veach_ajar": (("veach_ajar", "veach_ajar.blend"), veach_ajar),
    "veach_point": (("veach_ajar", "veach_ajar.blend"), veach_point),
    "washitsu": (("blend_washitsu_room", "Room.blend"), washitsu),
    "cornell_emissive": (("cornell_mcguire", "CornellBox-Original.obj"), cornell_emissive),
    "cornell_spot": (("cornell_mcguire", "CornellBox-Original.obj"), cornell_spot),
    "sponza_sun_moving": (("sponza_dabrovic", "sponza_textured.obj"), sponza_sun_moving),
}


def build(name):
    return SHOTS[name][1]()
