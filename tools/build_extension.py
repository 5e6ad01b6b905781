"""Build and validate the extension zip without a Blender binary (blender_ext.py from the bpy wheel).

    python tools/build_extension.py [--output dist]

Downloads the OpenEXR wheels listed in blender_manifest.toml (cp311, four platforms) into
wheels/ first, then runs ``blender_ext.py validate`` and ``build``. Prints the zip's path.
"""
import argparse
import os
import re
import subprocess
import sys

import bpy

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCRIPTS = os.path.join(bpy.utils.resource_path("LOCAL"), "scripts")
CLI = os.path.join(SCRIPTS, "addons_core", "bl_pkg", "cli")
TAGS = os.path.join(SCRIPTS, "modules", "_bpy_internal", "extensions", "tags.py")


def fetch_wheels():
    manifest = open(os.path.join(ROOT, "blender_manifest.toml")).read()
    wheels = re.findall(r'"\./wheels/([^"]+\.whl)"', manifest)
    os.makedirs(os.path.join(ROOT, "wheels"), exist_ok=True)
    for name in wheels:
        if os.path.exists(os.path.join(ROOT, "wheels", name)):
            continue
        dist, version, py, _abi, plat = name[:-4].split("-")   # e.g. cp311 → 3.11
        subprocess.run([sys.executable, "-m", "pip", "download", "-q", "--no-deps", "--only-binary=:all:",
                        "--python-version", f"{py[2]}.{py[3:]}", "--implementation", "cp",
                        "--platform", plat, "-d", os.path.join(ROOT, "wheels"), f"{dist}=={version}"],
                       check=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--output", default=os.path.join(ROOT, "dist"))
    args = ap.parse_args()
    fetch_wheels()
    ext = os.path.join(CLI, "blender_ext.py")
    subprocess.run([sys.executable, ext, "validate", ROOT, "--valid-tags", TAGS], check=True)
    os.makedirs(args.output, exist_ok=True)
    subprocess.run([sys.executable, ext, "build", "--source-dir", ROOT, "--output-dir", args.output,
                    "--valid-tags", TAGS], check=True, stdout=subprocess.DEVNULL)
    zips = sorted(f for f in os.listdir(args.output) if f.startswith("vsgl-") and f.endswith(".zip"))
    print(os.path.join(args.output, zips[-1]))


if __name__ == "__main__":
    main()
