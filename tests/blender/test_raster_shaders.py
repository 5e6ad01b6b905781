"""The raster's shader cache (gpu/raster.py, issue 26 defects 5 and 8): a material whose generated
GLSL does not compile renders flat with a warning naming it (and its traceback in the log), a
uniform the shader does not declare raises, and threads sharing the cache (the F12 render thread,
the viewport's main thread) never compile one key twice or lose an entry."""
import dataclasses
import importlib
import logging
import threading
import time
import types

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

PKG = "bl_ext.user_default.vsgl.vsgl_addon"
PLAIN = "bsdf_principled(vec3(0.3), 0.0, 0.5, 1.5, 0.5, vec3(1.0), 0.0, 0.03, 1.5, vec3(1.0), vec3(0.0))"


def _mods(name):
    return importlib.import_module(f"{PKG}.{name}")


def gpu_call(fn):
    return _mods("gpu.context").call_with_gpu_context(fn)


@pytest.fixture
def fresh_cache(vsgl_module):
    """An empty shader cache for the test, the session's put back after it."""
    raster = _mods("gpu.raster")
    kept, size = dict(raster._SHADERS), raster.SHADER_CACHE_SIZE
    raster._SHADERS.clear()
    yield raster
    raster.SHADER_CACHE_SIZE = size
    raster._SHADERS.clear()
    raster._SHADERS.update(kept)


def _snapshot(scene):
    export = _mods("scene.export")
    with bpy.context.temp_override(scene=scene, view_layer=scene.view_layers[0]):
        return export.export_scene(bpy.context.evaluated_depsgraph_get(), scene.render.resolution_x,
                                   scene.render.resolution_y)


def _frame(snapshot):
    frame, raster = _mods("frame"), _mods("gpu.raster")
    settings = frame.FrameSettings(rsm_resolution=32, clustering="importance", vsgl_count=16, backend="numpy")
    return gpu_call(lambda: frame.run_frame(snapshot, raster.rasterize, settings))


def test_a_material_that_does_not_compile_is_named_in_the_frames_warnings(demo_scene, fresh_cache, caplog):
    snap = _snapshot(demo_scene)
    good = _frame(snap).passes["VSGL Indirect"]
    row = next(i for i, c in enumerate(snap.materials) if c is not None and c.name == "Red Wall")
    wall = snap.materials[row]
    # the compiler's output made invalid in-process: what a compiler bug would hand the raster
    snap.materials[row] = dataclasses.replace(wall, source=wall.source + "\nthis is not GLSL;\n")
    with caplog.at_level(logging.WARNING):
        res = _frame(snap)
    named = [m for m in res.messages if "'Red Wall'" in m and "did not compile" in m]
    assert len(named) == 1, res.messages
    assert any(r.exc_info is not None and "'Red Wall'" in r.getMessage() for r in caplog.records)
    # the fallback is the socket values; for the demo's unlinked Principled BSDF that is the tree
    np.testing.assert_allclose(res.passes["VSGL Indirect"], good, rtol=1e-4, atol=1e-6)
    # a second frame finds the fallback in the cache, compiles nothing, and still says so
    caplog.clear()
    with caplog.at_level(logging.WARNING):
        again = _frame(snap)
    assert named[0] in again.messages and not caplog.records


def test_a_uniform_the_shader_does_not_declare_raises(fresh_cache):
    raster = fresh_cache
    plain = _mods("scene.nodes.compiler").compile_material(None, PLAIN)

    def body():
        entry = raster._shader(plain, True)      # the raw-input pass: no LUT, no eye (compiled out)
        raster._bind(entry, {"eye": (0.0, 0.0, 1.0, 0.0), "flags": (0.0, 0.0, 1.0, 1.0)}, {})
        with pytest.raises(ValueError, match="eye_axsi"):
            raster._bind(entry, {"eye_axsi": (0.0, 0.0, 1.0, 0.0)}, {})
    gpu_call(body)


def _fake_materials(n):
    return [types.SimpleNamespace(key=f"k{i}", name=f"M{i}", fallback=PLAIN, needs=types.SimpleNamespace(images=[]))
            for i in range(n)]


def _hammer(raster, materials, threads=8, rounds=40):
    """``threads`` threads asking for the materials in shuffled orders; returns (compiles per key,
    what each call got per key, exceptions raised, the most entries the cache held after a compile)."""
    compiles, lock, peak = {}, threading.Lock(), [0]

    def create(compiled, raw, emission=False):
        with lock:
            compiles[compiled.key] = compiles.get(compiled.key, 0) + 1
        time.sleep(0.002)               # a compile takes a while, and lets the other threads run
        peak[0] = max(peak[0], len(raster._SHADERS))
        return object()

    got, errors = {}, []

    def worker(seed):
        rng = np.random.default_rng(seed)
        try:
            for _ in range(rounds):
                m = materials[rng.integers(len(materials))]
                entry = raster._shader(m, False)
                assert entry.shader is not None and entry.material is m
                with lock:
                    got.setdefault(m.key, set()).add(id(entry))
        except Exception as exc:        # noqa: BLE001  (reported by the test)
            errors.append(exc)
    old = raster._create
    raster._create = create
    try:
        pool = [threading.Thread(target=worker, args=(s,)) for s in range(threads)]
        for t in pool:
            t.start()
        for t in pool:
            t.join()
    finally:
        raster._create = old
    return compiles, got, errors, peak[0]


def test_threads_never_compile_a_key_twice_or_lose_an_entry(fresh_cache):
    raster = fresh_cache
    mats = _fake_materials(6)
    compiles, got, errors, _ = _hammer(raster, mats)
    assert not errors
    assert compiles == {m.key: 1 for m in mats}
    assert all(len(ids) == 1 for ids in got.values())          # every thread got the one entry
    assert set(raster._SHADERS) == {(m.key, False, False) for m in mats}


def test_threads_evicting_from_a_small_cache_keep_it_bounded(fresh_cache):
    raster = fresh_cache
    raster.SHADER_CACHE_SIZE = 2
    compiles, _, errors, peak = _hammer(raster, _fake_materials(6))
    assert not errors
    assert peak <= 2 and len(raster._SHADERS) <= 2 and sum(compiles.values()) >= 6
