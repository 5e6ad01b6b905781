#!/usr/bin/env bash
# GLSL backend on a Linux machine with an NVIDIA GPU, through the bpy module (never needed by CI):
# builds the extension, runs the GLSL-vs-numpy parity tests (shading and indirect visibility), the
# node materials against Cycles (a driver's fused multiply-adds can move the texture hashes), the
# backend benchmark (tile-culled 1080p frames included), the tile-culling rows of the savings
# benchmark, the indirect-shadow cost at 480×270 and 1080p and the frame cost against scene size
# (scene cache, cold and warm, up to 100 M instanced triangles), the Rendered viewport's latency
# (first and refined image after a camera move, a light move and a material edit, 480×270 and
# 1080p), and prints the GL renderer so the figures can be attributed.
#
#   bench/gpu_check.sh [--wheels DIR]
# Offline machine: DIR holds `pip download bpy==5.0.1 openexr==3.5.3 embreex==4.4.0.post1 pytest -d DIR`, and the
# checkout's wheels/ already holds the extension's OpenEXR wheels (run tools/build_extension.py
# once where there is a network; it skips wheels that are present).
# Writes bench/results/backends_gpu.json, bench/results/gpu/culling.json and
# bench/results/gpu/visibility_cost.json, bench/results/gpu/scene_scale.{md,json,png} and
# bench/results/gpu/viewport_latency.{md,json}. Takes 5–10 minutes
# once the wheels are installed.
set -euo pipefail
cd "$(dirname "$0")/.."
PIP_ARGS=()
if [[ "${1:-}" == "--wheels" ]]; then PIP_ARGS=(--no-index --find-links "$2"); fi
VENV=${VSGL_GPU_VENV:-.venv-gpu}
[[ -x "$VENV/bin/python" ]] || python3.11 -m venv "$VENV"
"$VENV/bin/pip" install -q "${PIP_ARGS[@]}" bpy==5.0.1 openexr==3.5.3 embreex==4.4.0.post1 pytest
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader || true
"$VENV/bin/python" -m pytest -q -p no:cacheprovider tests/blender/test_gpu_backend.py tests/blender/test_visibility.py \
  tests/blender/test_node_materials.py tests/blender/test_node_textures.py tests/blender/test_node_color.py \
  tests/blender/test_area_lights.py tests/blender/test_room_vs_cycles.py tests/blender/test_scene_cache.py \
  tests/blender/test_direct_light.py
"$VENV/bin/python" bench/backends.py --numpy-pixels 2048 --repeats 5 --json bench/results/backends_gpu.json
"$VENV/bin/python" bench/savings.py --culling-only --out bench/results/gpu
"$VENV/bin/python" bench/visibility_cost.py --sizes 480x270 1920x1080 --repeats 3 --json bench/results/gpu/visibility_cost.json
"$VENV/bin/python" bench/scene_scale.py --cases 1e5x1,1e6x1,1e7x1,1e8x1000 --out bench/results/gpu
"$VENV/bin/python" bench/viewport_latency.py --sizes 480x270 1920x1080 --repeats 3 --out bench/results/gpu
