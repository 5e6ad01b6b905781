"""Render a .blend (or the built-in demo) with the VSGL engine through the bpy module.

    python tools/vsgl_render.py --demo --output out/demo.exr --png out/demo.png
    python tools/vsgl_render.py scene.blend --frame 3 --output out/frame.exr
    python tools/vsgl_render.py scene.blend --frames 1 10 --output out/frame_

The extension is installed from its built zip (tools/build_extension.py) into a throw-away user
folder, exactly as a user or farm worker installs it, so the packaged artifact is what renders.
Output is a multilayer EXR holding the composite and every pass.
"""
import argparse
import glob
import os
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def install_extension(zip_path):
    """Install and enable the zip in the current (throw-away) user resources; returns the module."""
    import addon_utils
    import bpy
    res = bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default",
                                                   enable_on_install=True)
    if res != {"FINISHED"}:
        raise RuntimeError(f"installing {zip_path} failed: {res}")
    name = "bl_ext.user_default.vsgl"
    addon_utils.enable(name, default_set=True)
    return sys.modules[name]


def latest_zip():
    zips = sorted(glob.glob(os.path.join(ROOT, "dist", "vsgl-*.zip")), key=os.path.getmtime)
    if not zips:
        raise SystemExit("no dist/vsgl-*.zip: run tools/build_extension.py first")
    return zips[-1]


def render(scene, output, frames=None, png=None):
    import bpy
    im = scene.render.image_settings
    im.media_type = "MULTI_LAYER_IMAGE"
    im.color_depth = "32"
    if frames is None:
        scene.render.filepath = os.path.abspath(output)
        t = time.perf_counter()
        bpy.ops.render.render(write_still=True, scene=scene.name)
        print(f"VSGL wrote {scene.render.filepath} in {time.perf_counter() - t:.2f} s")
        if png:
            im.media_type = "IMAGE"
            im.file_format = "PNG"
            bpy.data.images["Render Result"].save_render(os.path.abspath(png), scene=scene)
            print(f"VSGL wrote {png}")
    else:
        scene.frame_start, scene.frame_end = frames
        scene.render.filepath = os.path.abspath(output)
        bpy.ops.render.render(animation=True, scene=scene.name)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("blend", nargs="?", help=".blend file to render (omit with --demo)")
    ap.add_argument("--demo", action="store_true", help="render the built-in demo scene")
    ap.add_argument("--save-blend", help="with --demo: also save the demo scene to this .blend")
    ap.add_argument("--output", required=True, help="EXR path (or prefix for --frames)")
    ap.add_argument("--png", help="also write a colour-managed PNG of a still")
    ap.add_argument("--frame", type=int, help="frame to render (still)")
    ap.add_argument("--frames", type=int, nargs=2, metavar=("START", "END"), help="render an animation")
    ap.add_argument("--zip", default=None, help="extension zip (default: newest dist/vsgl-*.zip)")
    ap.add_argument("--no-direct", action="store_true", help="skip the EEVEE direct twin")
    ap.add_argument("--resolution", type=int, nargs=2, metavar=("W", "H"), help="override the output size")
    ap.add_argument("--vsgl-count", type=int, help="override the scene's VSGL count")
    ap.add_argument("--backend", choices=("AUTO", "GLSL", "NUMPY"), help="override the scene's VSGL backend")
    args = ap.parse_args(argv)
    os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="vsgl_user_"))
    import bpy
    install_extension(args.zip or latest_zip())
    if args.demo:
        from bl_ext.user_default.vsgl.vsgl_addon.demo import build_demo_scene
        scene = build_demo_scene()
        if bpy.context.window is not None:
            bpy.context.window.scene = scene
    elif args.blend:
        bpy.ops.wm.open_mainfile(filepath=os.path.abspath(args.blend))
        scene = bpy.context.scene
        scene.render.engine = "VSGL"
    else:
        ap.error("give a .blend or --demo")
    if args.backend:
        scene.vsgl.backend = args.backend
    if args.resolution:
        scene.render.resolution_x, scene.render.resolution_y = args.resolution
        scene.render.resolution_percentage = 100
    if args.vsgl_count:
        scene.vsgl.vsgl_count = args.vsgl_count
    if not args.no_direct and scene.vsgl.direct_source == "EEVEE":
        with bpy.context.temp_override(scene=scene):
            bpy.ops.vsgl.setup_direct()
    if args.save_blend:
        bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(args.save_blend), copy=True)
    if args.frame is not None:
        scene.frame_set(args.frame)
    os.makedirs(os.path.dirname(os.path.abspath(args.output)) or ".", exist_ok=True)
    render(scene, args.output, args.frames, args.png)


if __name__ == "__main__":
    main()
