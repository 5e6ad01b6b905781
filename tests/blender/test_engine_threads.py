"""The engine's errors: the message for the user, the traceback in the log."""
import importlib

import pytest

bpy = pytest.importorskip("bpy")

from test_engine import render_exr  # noqa: E402

BASE = "bl_ext.user_default.vsgl.vsgl_addon"


def mod(name):
    return importlib.import_module(f"{BASE}.{name}")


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
