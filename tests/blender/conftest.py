"""bpy-venv fixtures: build the extension zip once, install it into a throw-away user folder and
enable it as ``bl_ext.user_default.vsgl`` — the packaged artifact is what the tests exercise."""
import os
import subprocess
import sys
import tempfile

import pytest

os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="vsgl_test_user_"))
bpy = pytest.importorskip("bpy")

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools"))
MODULE = "bl_ext.user_default.vsgl"


@pytest.fixture(scope="session")
def extension_zip(tmp_path_factory):
    out = tmp_path_factory.mktemp("dist")
    res = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "build_extension.py"),
                          "--output", str(out)], check=True, capture_output=True, text=True)
    return res.stdout.strip().splitlines()[-1]


@pytest.fixture(scope="session")
def vsgl_module(extension_zip):
    import vsgl_render
    mod = vsgl_render.install_extension(extension_zip)
    yield mod


@pytest.fixture
def demo_scene(vsgl_module):
    """A fresh tiny demo scene (32×18, RSM 32², EEVEE 1 sample)."""
    bpy.ops.wm.read_homefile(use_empty=True)
    from bl_ext.user_default.vsgl.vsgl_addon.demo import build_demo_scene
    scene = build_demo_scene(width=32, height=18)
    scene.vsgl.rsm_resolution = 32
    scene.vsgl.vsgl_count = 16
    if bpy.context.window is not None:
        bpy.context.window.scene = scene
    return scene
