"""Lights as Cycles has them: light node trees, the point light's sphere and the spot's disk,
soft falloff — the exported light and VSGL's own direct light against Cycles' direct light."""
import math

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from test_direct_light import cycles_direct, vsgl_direct  # noqa: E402
from test_engine import rgb  # noqa: E402
from test_light_units import add_camera, black_scene, plane, principled  # noqa: E402

W, H = 48, 32


def emission_tree(data, strength, color):
    """Give light ``data`` a node tree: an Emission node of ``strength`` and ``color`` into its
    Light Output (what ``use_nodes = True`` makes, with those values)."""
    data.use_nodes = True
    em = next(n for n in data.node_tree.nodes if n.bl_idname == "ShaderNodeEmission")
    em.inputs["Strength"].default_value = strength
    em.inputs["Color"].default_value = (*color, 1.0)
    return data.node_tree, em


def light_over_floor(kind="POINT", height=1.0, radius=0.0, soft=False, energy=20.0, wall=None, wall_faces=-1):
    """A white Lambert floor (4 m) under a point or spot light at ``height`` (the spot aimed straight
    down, 120°), an orthographic camera looking straight down at it from 5 m, a black world;
    ``wall`` = x of a wall (a plane facing −X, 4 m; ``wall_faces`` +X: towards the room beyond it)
    beside the light. Returns (scene, light data)."""
    scene = black_scene("shapes", W, H)
    plane("Floor", 4.0, (0, 0, 0), (0, 0, 0), principled("white", (0.8, 0.8, 0.8)), scene)
    if wall is not None:
        plane("Wall", 4.0, (wall, 0, 2.0), (0, math.radians(90 * wall_faces), 0),
              principled("grey", (0.6, 0.6, 0.6)), scene)
    data = bpy.data.lights.new(kind, kind)
    data.energy = energy
    data.shadow_soft_size = radius
    data.use_soft_falloff = soft
    if kind == "SPOT":
        data.spot_size, data.spot_blend = math.radians(120), 0.15
    obj = bpy.data.objects.new(kind, data)
    obj.location = (0.0, 0.0, height)
    scene.collection.objects.link(obj)
    scene = add_camera(scene, (0.0, 0.0, 5.0), (0.0, 0.0, 0.0))
    scene.camera.data.type = "ORTHO"
    scene.camera.data.ortho_scale = 4.0
    return scene, data


def exported(scene):
    from bl_ext.user_default.vsgl.vsgl_addon.scene.lights import export_lights
    if bpy.context.window is not None:
        bpy.context.window.scene = scene
    return export_lights(bpy.context.evaluated_depsgraph_get())


def test_light_node_tree_scales_the_exported_light(vsgl_module):
    """An Emission node of Strength 5 and colour (1, 0.5, 0.25) multiplies the light's intensity
    (Cycles ``blender/shader.cpp`` sync_lights); ``use_nodes`` off ignores the tree; a Light Output
    fed by nothing is black (the light dropped); a linked Strength keeps the light as if without
    nodes and warns, naming the light; a Light Output fed by nothing drops the light (black)."""
    scene, data = light_over_floor(energy=20.0)
    plain = 20.0 / (4.0 * np.pi)
    tree, em = emission_tree(data, 5.0, (1.0, 0.5, 0.25))
    lights, warnings = exported(scene)
    assert np.allclose(lights[0]["intensity"], plain * 5.0 * np.array([1.0, 0.5, 0.25])) and not warnings
    data.use_nodes = False
    lights, _ = exported(scene)
    assert np.allclose(lights[0]["intensity"], plain)
    data.use_nodes = True
    value = tree.nodes.new("ShaderNodeValue")
    tree.links.new(value.outputs[0], em.inputs["Strength"])
    lights, warnings = exported(scene)
    assert np.allclose(lights[0]["intensity"], plain)
    assert len(warnings) == 1 and data.name in warnings[0]
    for link in list(tree.links):
        tree.links.remove(link)
    lights, warnings = exported(scene)
    assert lights == [] and not warnings


def test_muted_emission_is_black_as_in_cycles(vsgl_module, tmp_path):
    """washitsu's three lights behind the shoji have their Emission node muted: Cycles renders
    them black (a muted Emission passes nothing to the Light Output), and so does the export."""
    scene, data = light_over_floor(energy=20.0)
    _, em = emission_tree(data, 2.0, (1.0, 0.84, 0.61))
    em.mute = True
    assert exported(scene) == ([], [])
    assert cycles_direct(scene, tmp_path, samples=4).max() == 0.0


def test_eevee_direct_with_light_nodes_is_named(vsgl_module):
    """EEVEE ignores light node trees: a frame whose direct light is the twin's says which lights
    it will not match; a tree that scales nothing, or a frame without the twin's light, says
    nothing."""
    from bl_ext.user_default.vsgl.vsgl_addon.scene.lights import eevee_node_mismatch
    scene, data = light_over_floor()
    emission_tree(data, 5.0, (1.0, 0.5, 0.25))
    msg = eevee_node_mismatch(exported(scene)[0])
    assert msg and data.name in msg and "EEVEE" in msg
    emission_tree(data, 1.0, (1.0, 1.0, 1.0))
    assert eevee_node_mismatch(exported(scene)[0]) is None
    # the message goes with the frames whose composite adds the twin's light (engine.eevee_direct)
    from bl_ext.user_default.vsgl.vsgl_addon import eevee_twin
    from bl_ext.user_default.vsgl.vsgl_addon.engine import eevee_direct
    assert eevee_direct("EEVEE", eevee_twin.TwinState(None, True, False))
    assert not eevee_direct("EEVEE", eevee_twin.TwinState(eevee_twin.NOT_SET_UP))
    assert not eevee_direct("VSGL", eevee_twin.TwinState(None, True, False))
    assert eevee_direct("VSGL", eevee_twin.TwinState(None, True, True))


def test_light_node_tree_direct_matches_cycles(vsgl_module, tmp_path):
    """A plane 1 m under a point light whose Emission node has Strength 5 and colour
    (1, 0.5, 0.25): VSGL's direct light against Cycles' (64 spp), per channel."""
    scene, data = light_over_floor(energy=20.0)
    emission_tree(data, 5.0, (1.0, 0.5, 0.25))
    ref = cycles_direct(scene, tmp_path)
    ours = rgb(vsgl_direct(scene, tmp_path), "ViewLayer.VSGL Direct")
    ratio = ours.reshape(-1, 3).mean(0) / ref.reshape(-1, 3).mean(0)
    print("VSGL / Cycles direct per channel:", np.round(ratio, 3))
    assert np.all(np.abs(ratio - 1.0) < 0.03)


def direct_pair(scene, tmp_path):
    """(VSGL's direct pass, Cycles' direct light at 64 spp), (H·W, 3) rows top-down."""
    ref = cycles_direct(scene, tmp_path).reshape(-1, 3)
    ours = rgb(vsgl_direct(scene, tmp_path), "ViewLayer.VSGL Direct").reshape(-1, 3)
    return ours, ref


SHAPES = [  # (kind, height of the light over the floor, radius, soft falloff)
    ("POINT", 0.2, 0.5, False),     # the floor cuts the sphere: inside it, across its horizon
    ("POINT", 1.0, 0.5, False),
    ("POINT", 3.0, 0.5, False),
    ("POINT", 0.2, 0.5, True),
    ("POINT", 1.0, 0.5, True),
    ("SPOT", 0.5, 0.3, True),
    ("SPOT", 0.3, 0.4, False),
]


@pytest.mark.parametrize("kind,height,radius,soft", SHAPES)
def test_radius_and_soft_falloff_match_cycles_direct(vsgl_module, tmp_path, kind, height, radius, soft):
    """A point or spot light of radius r (Cycles' sphere, or with soft falloff the disk facing the
    receiver) 0.2–3 m over a floor seen from above: VSGL's direct light against Cycles' (64 spp),
    image mean and mean |error| over the lit pixels."""
    scene, _ = light_over_floor(kind, height, radius, soft)
    ours, ref = direct_pair(scene, tmp_path)
    lum = ref @ [0.2126, 0.7152, 0.0722]
    lit = lum > 0.02 * lum.max()
    ratio = ours[lit].mean() / ref[lit].mean()
    err = np.abs(ours[lit] - ref[lit]).mean() / ref[lit].mean()
    print(f"{kind} h {height} r {radius} soft {soft}: VSGL / Cycles {ratio:.3f}, mean |error| {100 * err:.1f} %")
    assert abs(ratio - 1.0) < 0.03 and err < 0.08


@pytest.mark.parametrize("soft", [False, True])
def test_direct_light_of_a_radius_agrees_on_both_backends(vsgl_module, tmp_path, soft):
    """The GLSL direct path (gpu/shaders/direct.glsl) against its numpy twin (core/direct.py) for a
    spot of radius 0.4 m 0.3 m over the floor: inside the sphere, across its horizon, its cone
    averaged over the disk."""
    scene, _ = light_over_floor("SPOT", 0.3, 0.4, soft)
    g, n = (rgb(vsgl_direct(scene, tmp_path, b, b), "ViewLayer.VSGL Direct") for b in ("GLSL", "NUMPY"))
    assert np.abs(g - n).mean() < 0.005 * n.mean()


def wall_halves(scene, tmp_path, wall):
    ours, ref = direct_pair(scene, tmp_path)
    x = np.tile((np.arange(W) + 0.5) / W * 4.0 - 2.0, H)        # the floor's x under each pixel
    near, far = x < wall - 0.1, x > wall + 0.1
    return [(ours[m].mean(), ref[m].mean()) for m in (near, far)]


def test_sphere_beside_a_wall_matches_cycles(vsgl_module, tmp_path):
    """A point light of radius 0.5 m, 1 m over the floor, with a wall 0.8 m from its centre
    (outside its radius): the floor on the light's side of the wall against Cycles."""
    scene, _ = light_over_floor("POINT", 1.0, 0.5, True, wall=0.8)
    (near, near_ref), (far, far_ref) = wall_halves(scene, tmp_path, 0.8)
    print(f"wall at 0.8 m: near side VSGL / Cycles {near / near_ref:.3f}; far side VSGL {far:.5f}, "
          f"Cycles {far_ref:.5f}")
    assert abs(near / near_ref - 1.0) < 0.03 and far_ref < 1e-3 and far < 1e-3


@pytest.mark.xfail(strict=True, reason="a wall facing the light 0.3 m from the centre of a 0.5 m light: "
                   "Cycles lights the far side from the disk's part past the wall and the near side "
                   "without it; the light is not cut (frame/emitters.nearest_geometry: a surface facing "
                   "the light is a floor across its sphere, exact uncut), so VSGL gives the far side "
                   "nothing and the near side the whole disk")
def test_light_through_a_wall_within_its_radius(vsgl_module, tmp_path):
    scene, _ = light_over_floor("POINT", 1.0, 0.5, True, wall=0.3)
    (near, near_ref), (far, far_ref) = wall_halves(scene, tmp_path, 0.3)
    print(f"wall at 0.3 m: near side VSGL / Cycles {near / near_ref:.3f}; far side VSGL {far:.5f}, "
          f"Cycles {far_ref:.5f} (near side's Cycles {near_ref:.4f})")
    assert abs(near / near_ref - 1.0) < 0.03 and abs(far / far_ref - 1.0) < 0.2


def test_radius_shapes_the_bounce_as_cycles(vsgl_module, tmp_path):
    """The RSM's flux from a 0.5 m light with soft falloff 1 m from a wall (the disk's
    1/(d² + r²), 20 % below 1/d² near the wall): the floor's one-bounce light off the wall, VSGL
    on both backends against Cycles one bounce (2 × 64 spp), on the floor between the light and the
    wall (0.55 < x < 0.95) — there the light's own disk (which Cycles' bounce rays hit and stop at)
    never stands between a receiver and the wall."""
    from test_light_units import cycles_indirect, vsgl_indirect
    scene, _ = light_over_floor("POINT", 1.0, 0.5, True, energy=100.0, wall=1.0)
    ref = 0.5 * (cycles_indirect(scene, tmp_path, 1, 64) + cycles_indirect(scene, tmp_path, 2, 64))
    x = np.tile((np.arange(W) + 0.5) / W * 4.0 - 2.0, H).reshape(H, W)
    strip = (x > 0.55) & (x < 0.95)
    out = {}
    for backend in ("GLSL", "NUMPY"):
        scene.vsgl.backend = backend
        img = vsgl_indirect(scene, tmp_path, "VSGL")
        out[backend] = img[strip].mean() / ref[strip].mean()
    print("bounce off the wall, VSGL / Cycles:", {k: round(v, 3) for k, v in out.items()})
    assert all(abs(v - 1.0) < 0.05 for v in out.values())
    assert abs(out["GLSL"] / out["NUMPY"] - 1.0) < 0.01


def test_light_poking_through_a_wall_lights_the_room(vsgl_module, tmp_path):
    """A point light of radius 0.3 m (soft falloff) whose centre is 0.1 m behind a wall facing the
    room beyond it: Cycles
    lights the room beyond the wall (x > 0.2) from the part of the light's disk in front of it;
    VSGL, seeing the light from its centre, gave the room nothing — cut into pieces
    (frame/emitters.cut_light) its direct light on the room's floor is within 25 % of Cycles'."""
    scene, _ = light_over_floor("POINT", 1.0, 0.3, True, energy=100.0, wall=0.1, wall_faces=1)
    (_, _), (room, room_ref) = wall_halves(scene, tmp_path, 0.1)
    print(f"room beyond the wall: direct VSGL / Cycles {room / room_ref:.3f}")
    assert abs(room / room_ref - 1.0) < 0.25


@pytest.mark.xfail(strict=True, reason="the six omnidirectional pieces of full radius over-light the wall "
                   "they poke through: the engine's brute force over them is 1.58x Cycles' bounce in the room, "
                   "VSGL 1.66x (1.12x before the near-field terms of issue 27, whose ball under-lit it as much); "
                   "one-sided pieces shaped like the sphere's surface would model it")
def test_light_poking_through_a_wall_bounces_as_in_cycles(vsgl_module, tmp_path):
    """The bounce of the same light on the room's floor beyond the wall, within 25 % of Cycles'."""
    from test_light_units import cycles_indirect, vsgl_indirect
    scene, _ = light_over_floor("POINT", 1.0, 0.3, True, energy=100.0, wall=0.1, wall_faces=1)
    x = np.tile((np.arange(W) + 0.5) / W * 4.0 - 2.0, H).reshape(H, W)
    strip = x > 0.2
    ref = 0.5 * (cycles_indirect(scene, tmp_path, 1, 64) + cycles_indirect(scene, tmp_path, 2, 64))
    bounce = vsgl_indirect(scene, tmp_path, "VSGL")
    print(f"room beyond the wall: bounce VSGL / Cycles {bounce[strip].mean() / ref[strip].mean():.3f}")
    assert abs(bounce[strip].mean() / ref[strip].mean() - 1.0) < 0.25


def test_light_far_from_geometry_is_not_cut(vsgl_module):
    """The same light 2 m from any geometry costs nothing extra: as many light views and VSGLs as
    a point light of no radius at its place (its six faces, fitted alike)."""
    from test_savings import _frame_stats, frame_package
    p = frame_package()
    settings = p.FrameSettings(rsm_resolution=32, vsgl_count=64, visibility="off")
    stats = []
    for radius in (0.3, 0.0):
        scene, _ = light_over_floor("POINT", 2.0, radius, True)
        stats.append(_frame_stats(scene, settings))
    assert stats[0]["rsm_faces"] == stats[1]["rsm_faces"] and stats[0]["vsgls"] == stats[1]["vsgls"]
    walled = []
    for radius in (0.3, 0.0):        # behind a wall it is cut: its pieces' views besides
        scene, _ = light_over_floor("POINT", 1.0, radius, True, wall=0.1, wall_faces=1)
        walled.append(_frame_stats(scene, settings)["rsm_faces"])
    assert walled[0] > walled[1]
