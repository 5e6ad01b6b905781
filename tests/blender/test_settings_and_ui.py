"""Settings the UI allows render, and the UI says what the settings do (issue 26, defects 4 and 9)."""
import importlib
import os
import re
import sys
import tomllib
import types
import zipfile

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from test_engine import read_exr, render_exr, rgb  # noqa: E402


def _mod(name):
    return importlib.import_module(f"bl_ext.user_default.vsgl.vsgl_addon.{name}")


def _high_point_light(scene, shadow_maps):
    """2048 VSGLs of the demo's spot turned into a point light (6 RSM faces of 64² share them),
    Shadow Map Size 256 and ``shadow_maps`` maps: the UI's largest Shadow Maps do not fit the atlas."""
    scene.vsgl.quality = "CUSTOM"
    scene.vsgl.clustering = "importance"
    scene.vsgl.vsgl_count = 2048
    scene.vsgl.rsm_resolution = 64
    scene.vsgl.direct_source = "NONE"
    scene.vsgl.shadow_resolution = 256
    scene.vsgl.shadow_maps = shadow_maps
    bpy.data.objects["Spot"].data.type = "POINT"
    return scene


def test_shadow_maps_beyond_the_atlas_render_with_a_message(demo_scene, tmp_path, capfd):
    fit = (16384 // (6 * 256)) * (16384 // 256)    # 640: 10 maps of six 256² faces a row, 64 rows
    scene = _high_point_light(demo_scene, 1024)
    render_exr(scene, tmp_path / "clamped.exr")       # 16384² atlas: ~15 s on llvmpipe
    out = capfd.readouterr().out
    assert "VSGL render failed" not in out
    assert f"{fit} maps, shared by more VSGLs" in out
    ind = rgb(read_exr(tmp_path / "clamped.exr"), "ViewLayer.VSGL Indirect")
    assert np.all(np.isfinite(ind)) and ind.max() > 0


# ---------------------------------------------------------------- UI text (defect 9)

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
#: a file name the text names, or a slash-joined path (kept only if it starts at a top-level entry
#: of the repository, so "pairs/s" or "N/2^L" are not paths)
FILE = re.compile(r"\b[\w-]+\.(?:py|md|json|png|toml|glsl|txt|blend|exr)\b")
SLASHED = re.compile(r"[\w.-]+(?:/[\w.-]+)+")


def _texts(vsgl_module):
    """(where, text) of every tooltip VSGL adds: its properties and enum items, its operators."""
    scene_props = bpy.context.scene.vsgl.bl_rna.properties
    light = bpy.data.lights.new("tooltips", "POINT")
    try:
        light_props = light.vsgl.bl_rna.properties
        for group in (scene_props, light_props):
            for p in group:
                yield p.identifier, p.description
                for item in getattr(p, "enum_items", ()):
                    yield f"{p.identifier}.{item.identifier}", item.description
    finally:
        bpy.data.lights.remove(light)
    for name in dir(bpy.types):
        if name.startswith("VSGL_OT_"):
            yield name, getattr(bpy.types, name).bl_rna.description


def test_tooltips_name_only_files_the_extension_contains(vsgl_module, extension_zip):
    names = zipfile.ZipFile(extension_zip).namelist()
    tops = set(os.listdir(ROOT))
    missing = []
    for where, text in _texts(vsgl_module):
        paths = FILE.findall(text) + [p for p in SLASHED.findall(text) if p.split("/")[0] in tops]
        for p in paths:
            if not any(n == p or n.endswith("/" + p) for n in names):
                missing.append(f"{where}: {p}")
    assert not missing


def test_casts_vsgl_indirect_says_what_it_turns_off(demo_scene, tmp_path):
    """Off, the light is gone from VSGL's own direct path too (the Direct pass equals the frame
    without the light at all), and the tooltip says so."""
    scene = demo_scene
    scene.vsgl.direct_source = "VSGL"
    spot = bpy.data.objects["Spot"]
    spot.data.vsgl.cast_indirect = False
    render_exr(scene, tmp_path / "off.exr")
    off = rgb(read_exr(tmp_path / "off.exr"), "ViewLayer.VSGL Direct")
    bpy.data.objects.remove(spot)
    render_exr(scene, tmp_path / "gone.exr")
    np.testing.assert_array_equal(off, rgb(read_exr(tmp_path / "gone.exr"), "ViewLayer.VSGL Direct"))
    light = bpy.data.lights.new("tip", "SPOT")
    tip = light.vsgl.bl_rna.properties["cast_indirect"].description
    bpy.data.lights.remove(light)
    assert "direct light" in tip and "no bounce light" in tip


def test_shadow_labels_name_what_their_property_controls(demo_scene):
    props = _mod("properties")
    s = demo_scene.vsgl
    s.shadow_resolution, s.shadow_maps, s.shadow_scale = 48, 7, "4"
    fs = props.frame_settings(demo_scene)
    labels = {p.identifier: p.name for p in s.bl_rna.properties}
    # the cube-face side of each map, the image resolution (per 4×4 block), the count
    assert (fs.visibility_resolution, fs.visibility_scale, fs.visibility_maps) == (48, 4, 7)
    assert labels["shadow_resolution"] == "Shadow Map Size" and labels["shadow_scale"] == "Shadow Resolution"


class _Layout:
    """What a panel's draw() calls on its layout, recorded; a property must exist."""

    def __init__(self, calls):
        self.calls, self.use_property_split, self.active = calls, False, True

    def prop(self, data, name, **_):
        assert name in data.bl_rna.properties, name
        self.calls.append(("prop", name))

    def label(self, text="", **_):
        self.calls.append(("label", text))

    def operator(self, idname, **_):
        module, op = idname.split(".")
        assert hasattr(bpy.types, f"{module.upper()}_OT_{op}"), idname
        self.calls.append(("operator", idname))

    def row(self, **_):
        return self

    column = row


def _draw(panel, context):
    calls = []
    panel.draw(types.SimpleNamespace(layout=_Layout(calls)), context)
    return calls


def test_light_panel_draws_for_every_light_type_and_every_type_casts(demo_scene):
    ui, lights = _mod("ui"), _mod("scene.lights")
    kinds = [item.identifier for item in bpy.types.Light.bl_rna.properties["type"].enum_items]
    assert set(kinds) <= lights.SUPPORTED        # else the panel should say which lights do not cast
    for kind in kinds:
        light = bpy.data.lights.new(kind, kind)
        try:
            calls = _draw(ui.DATA_PT_vsgl_light, types.SimpleNamespace(light=light, scene=demo_scene))
        finally:
            bpy.data.lights.remove(light)
        assert calls == [("prop", "cast_indirect")]


@pytest.mark.parametrize("quality,direct", [("CUSTOM", "EEVEE"), ("BUDGET", "VSGL"), ("HIGH", "NONE")])
def test_render_panels_draw(demo_scene, quality, direct):
    ui = _mod("ui")
    demo_scene.vsgl.quality, demo_scene.vsgl.direct_source = quality, direct
    ctx = types.SimpleNamespace(scene=demo_scene)
    drawn = {name for kind, name in _draw(ui.RENDER_PT_vsgl, ctx) if kind == "prop"}
    assert {"quality", "shadow_resolution", "shadow_scale", "shadow_maps"} <= drawn
    assert ("time_budget_ms" in drawn) == (quality == "BUDGET")
    assert {name for _, name in _draw(ui.RENDER_PT_vsgl_viewport, ctx)} == {"viewport_quality", "viewport_coarse"}


def test_manifest_platforms_are_blender_5s_each_with_its_wheel(extension_zip):
    """The platforms Blender 5.0 is released for (blender.org: Linux x64, Windows x64 and ARM64,
    macOS Apple Silicon; 4.5 LTS was the last for Intel Macs), each with its OpenEXR wheel, as
    Blender's own build tool maps a wheel to platforms; the zip built (and validated) from it."""
    import build_extension
    sys.path.insert(0, build_extension.CLI)
    import blender_ext
    with open(os.path.join(ROOT, "blender_manifest.toml"), "rb") as f:
        manifest = tomllib.load(f)
    platforms = manifest["platforms"]
    assert sorted(platforms) == ["linux-x64", "macos-arm64", "windows-arm64", "windows-x64"]
    wheel_platforms = [blender_ext.blender_platforms_from_wheel_platform(w[:-4].split("-")[-1])
                       for w in manifest["wheels"]]
    assert sorted(p for ps in wheel_platforms for p in ps) == sorted(platforms)
    # the zip ships those wheels and no other: the build packs all of wheels/, listed or not
    shipped = {n for n in zipfile.ZipFile(extension_zip).namelist() if n.endswith(".whl")}
    listed = {w[2:] for w in manifest["wheels"]}
    assert shipped >= listed and not shipped - listed, f"not in the manifest, delete: {sorted(shipped - listed)}"
