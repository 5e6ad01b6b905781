"""The engine across threads and compositing: what render() reads, what the render handlers free,
the Direct Light setting against the EEVEE twin's compositor group, and errors in the log."""
import importlib
import traceback

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from test_engine import read_exr, render_exr, rgb  # noqa: E402

BASE = "bl_ext.user_default.vsgl.vsgl_addon"


def mod(name):
    return importlib.import_module(f"{BASE}.{name}")


def engine_frames():
    """The engine.py functions on the current call stack."""
    return [f.name for f in traceback.extract_stack() if f.filename.endswith("engine.py")]


def test_render_reads_the_evaluated_scene_only(demo_scene, tmp_path, monkeypatch):
    """render() runs on the render job's thread while the UI may edit the original scene: its
    settings come from the depsgraph's evaluated copy, and the EEVEE twin (original data in
    bpy.data) is read in update(), Blender's data phase under the UI's draw lock."""
    engine, twin = mod("engine"), mod("eevee_twin")
    seen = []
    for name in ("frame_settings", "world_samples"):
        real = getattr(engine, name)
        monkeypatch.setattr(engine, name, lambda scene, *a, _real=real, _name=name:
                            seen.append((_name, scene.is_evaluated)) or _real(scene, *a))
    real_problem = twin.twin_problem
    monkeypatch.setattr(twin, "twin_problem", lambda scene: seen.append(("twin", engine_frames()))
                        or real_problem(scene))
    render_exr(demo_scene, tmp_path / "f.exr")
    assert ("frame_settings", True) in seen and ("world_samples", True) in seen
    assert all(evaluated for name, evaluated in seen if name != "twin"), seen
    twin_reads = [frames for name, frames in seen if name == "twin"]
    assert twin_reads and all("render" not in frames for frames in twin_reads), twin_reads


class GpuStandIn:
    """Stands in for a GPU batch in a scene cache: records the engine functions it is freed in."""

    def __init__(self, freed):
        self.freed = freed

    def __del__(self):
        self.freed.append(engine_frames())


def test_render_handlers_free_no_gpu_object(demo_scene, tmp_path):
    """render_cancel / render_complete run after render(), on the job's thread in the UI with no GPU
    context current: they let the F12 cache go, and the next render() frees its GPU objects."""
    cache = mod("scene.cache")
    freed = []
    cache.render_cache(demo_scene.name, "ViewLayer").world["textures"] = GpuStandIn(freed)
    handlers = [h for h in bpy.app.handlers.render_cancel if "vsgl" in getattr(h, "__module__", "")]
    assert handlers
    for h in handlers:
        h(demo_scene, None)
    assert freed == []                                   # nothing freed in the handler
    assert "textures" not in cache.render_cache(demo_scene.name, "ViewLayer").world   # let go all the same
    render_exr(demo_scene, tmp_path / "f.exr")
    assert len(freed) == 1 and "render" in freed[0]


def twin_set_up(scene):
    with bpy.context.temp_override(scene=scene):
        assert bpy.ops.vsgl.setup_direct() == {"FINISHED"}


def composite_and_own(scene, path):
    """(Composite, VSGL's own Combined) of a render with the twin set up."""
    render_exr(scene, path)
    exr = read_exr(path)
    return rgb(exr, "Composite.Combined"), rgb(exr, "ViewLayer.Combined")


def test_direct_light_vsgl_with_a_twin_composites_vsgl_alone(demo_scene, tmp_path, capfd):
    """Direct Light = VSGL with the twin set up: the composite is VSGL's own image, EEVEE's direct
    light not added on top of VSGL's (the group's adding node is driven by the setting)."""
    twin_set_up(demo_scene)
    demo_scene.vsgl.direct_source = "VSGL"
    comp, own = composite_and_own(demo_scene, tmp_path / "f.exr")
    assert own.max() > 0.05 and np.allclose(comp, own, atol=1e-4)
    out = capfd.readouterr().out
    assert "Blender still renders the twin" in out and "twice" not in out


def test_older_twin_group_warns_until_set_up_again(demo_scene, tmp_path, capfd):
    """A VSGL Composite group of an older VSGL (no driver) adds EEVEE's light whatever Direct Light
    says: the render says so; Set Up EEVEE Direct again makes the composite VSGL's own."""
    twin_set_up(demo_scene)
    demo_scene.compositing_node_group.animation_data_clear()     # the group as older VSGLs made it
    demo_scene.vsgl.direct_source = "VSGL"
    comp, own = composite_and_own(demo_scene, tmp_path / "old.exr")
    assert "holds the direct light twice" in capfd.readouterr().out
    assert (comp - own).max() > 0.05            # EEVEE's light on top: what the warning is about
    twin_set_up(demo_scene)
    comp, own = composite_and_own(demo_scene, tmp_path / "new.exr")
    assert np.allclose(comp, own, atol=1e-4)
    assert "twice" not in capfd.readouterr().out


def test_reference_without_twin_does_not_claim_direct_light(demo_scene, tmp_path, capfd):
    """Brute-force VPLs draw no direct light: with no twin the engine does not say VSGL drew it,
    and says the image is indirect light only."""
    s = demo_scene.vsgl
    s.indirect, s.indirect_shadows, s.world_bounce = "REFERENCE", False, False   # a quick reference
    render_exr(demo_scene, tmp_path / "f.exr")
    out = capfd.readouterr().out
    assert "VSGL drew the direct light itself" not in out
    assert "Brute-force VPLs draw no direct light" in out
    exr = read_exr(tmp_path / "f.exr")
    assert np.all(rgb(exr, "ViewLayer.VSGL Direct") == 0)


def test_render_failure_keeps_the_message_and_logs_the_traceback(demo_scene, tmp_path, capfd, monkeypatch):
    engine = mod("engine")

    def broken(*args, **kwargs):
        raise ValueError("exporter exploded")
    monkeypatch.setattr(engine, "export_scene", broken)
    with pytest.raises(RuntimeError, match="VSGL render failed"):   # bpy.ops raises the engine's error
        render_exr(demo_scene, tmp_path / "f.exr")
    out, err = capfd.readouterr()
    assert "VSGL render failed: ValueError: exporter exploded" in out
    assert "Traceback (most recent call last)" in err and "in broken" in err


def test_viewport_failure_logs_the_traceback(vsgl_module, capfd):
    engine = mod("engine")
    stats = []

    class Region:          # the engine's update_stats, without a viewport
        def update_stats(self, a, b):
            stats.append(b)
    try:
        raise RuntimeError("viewport exploded")
    except RuntimeError as exc:
        engine.VSGLRenderEngine._viewport_failed(Region(), exc)
    out, err = capfd.readouterr()
    assert stats == ["VSGL viewport failed: RuntimeError: viewport exploded"]
    assert "Traceback (most recent call last)" in err and "viewport exploded" in err
