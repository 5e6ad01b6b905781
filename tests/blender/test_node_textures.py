"""The procedural texture nodes (scene/nodes/procedural.py, shaders/node_texture.glsl) against
Cycles: each cell of a node_harness grid shows one texture output, compared per pixel with
Cycles' Diffuse Color pass (one sample near the pixel centre).

The GLSL repeats Cycles' kernels operation for operation (the same lookup3/PCG hashes, Perlin
gradients and fractal loops): evaluated at the very coordinates Cycles used it agrees to float32
rounding (≤ 2e-5, most ≤ 1e-6: test_kernels_match_cycles_at_its_coordinates feeds Cycles' own
Object coordinates, written to an AOV, to the handlers' GLSL in a compute shader).

test_textures_match_cycles goes through the whole raster instead, where the positions differ:
the raster interpolates the position over the triangle, Cycles intersects a ray through its one
sample (box filter 0.01 px), and the two disagree by up to ≈ 7e-5 in object space (the Gradient
Linear cell measures it). A smooth texture's error is that shift times its gradient, so the
limits below are per case: about 4× the measured maximum (printed; 2 cores, llvmpipe).
Discontinuous outputs (Voronoi cells, checker, brick, saw wave) may take the other side of a
border at a pixel whose centre is within that shift of it: they are judged by the fraction of
pixels off by more than MISMATCH.
"""
import importlib

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

#: a discontinuous output's pixel is a mismatch when off by more than this; at most
#: MISMATCH_FRACTION of a cell's pixels may be (measured: none)
MISMATCH = 1e-3
MISMATCH_FRACTION = 0.02


def _new(tree, kind, props=None, **inputs):
    n = tree.nodes.new(kind)
    for k, v in (props or {}).items():
        setattr(n, k, v)
    socks = {s.identifier: s for s in n.inputs}
    for k, v in inputs.items():
        if isinstance(v, bpy.types.NodeSocket):
            tree.links.new(v, socks[k])
        else:
            socks[k].default_value = v
    return n


def _object(tree):
    return tree.nodes.new("ShaderNodeTexCoord").outputs["Object"]


def tex(kind, out, props=None, coords="object", **inputs):
    """A cell builder: texture ``kind`` on Object coordinates (−1..1 across a plane) or, with
    coords=None, its unlinked Vector (Generated, 0..1)."""
    def build(tree):
        extra = dict(inputs)
        if coords == "object":
            extra["Vector"] = _object(tree)
        elif coords == "w_gradient":     # 1D: W = x of the object coordinates (Gradient Linear)
            g = _new(tree, "ShaderNodeTexGradient", Vector=_object(tree))
            extra["W"] = g.outputs["Fac"]
        n = _new(tree, kind, props, **extra)
        return {s.identifier: s for s in n.outputs}[out]
    return build


def white_noise_of_cells(tree):
    """White Noise of Voronoi F1's Position: a random colour per cell (white noise of a raster
    position would differ everywhere, its input being a float's bits)."""
    v = _new(tree, "ShaderNodeTexVoronoi", Vector=_object(tree), Scale=2.5)
    return _new(tree, "ShaderNodeTexWhiteNoise", Vector=v.outputs["Position"]).outputs["Color"]


NOISE = "ShaderNodeTexNoise"
VORONOI = "ShaderNodeTexVoronoi"

#: family → name → (builder, limit): a smooth output's maximum |error| must stay under its limit;
#: limit None: a discontinuous output, judged by the fraction of mismatched pixels
CASES = {
    "noise": {
        "fbm3d_d2_generated": (tex(NOISE, "Fac", coords=None, Scale=5.0), 1e-3),
        "fbm3d_d15": (tex(NOISE, "Fac", Scale=2.5, Detail=15.0, Roughness=0.6), 6e-3),
        "fbm3d_d5.5_color": (tex(NOISE, "Color", Scale=2.5, Detail=5.5), 1.5e-3),
        "fbm3d_distortion": (tex(NOISE, "Fac", Scale=2.0, Detail=3.0, Distortion=1.0), 1.5e-3),
        "fbm2d_unnormalized": (tex(NOISE, "Fac", {"noise_dimensions": "2D", "normalize": False}, Scale=3.0,
                                   Detail=3.0, Lacunarity=2.5), 8e-3),
        "fbm4d_color": (tex(NOISE, "Color", {"noise_dimensions": "4D"}, Scale=2.5, W=1.3, Detail=2.0), 1e-3),
        "fbm1d_w": (tex(NOISE, "Fac", {"noise_dimensions": "1D"}, coords="w_gradient", Scale=12.0, Detail=4.0), 4e-3),
        "multifractal": (tex(NOISE, "Fac", {"noise_type": "MULTIFRACTAL"}, Scale=2.5, Detail=3.5), 6e-3),
        "ridged": (tex(NOISE, "Fac", {"noise_type": "RIDGED_MULTIFRACTAL"}, Scale=2.5, Detail=4.0, Offset=1.0,
                       Gain=2.0), 1e-2),
        "hybrid": (tex(NOISE, "Fac", {"noise_type": "HYBRID_MULTIFRACTAL"}, Scale=2.5, Detail=4.3, Gain=1.5), 2e-3),
        "hetero_2d": (tex(NOISE, "Fac", {"noise_type": "HETERO_TERRAIN", "noise_dimensions": "2D"}, Scale=2.5,
                          Detail=3.7, Offset=0.5), 6e-3),
    },
    "voronoi": {
        "f1_distance_generated": (tex(VORONOI, "Distance", coords=None, Scale=5.0), 1e-3),
        "f1_color": (tex(VORONOI, "Color", Scale=2.5), None),
        "f1_position": (tex(VORONOI, "Position", Scale=2.5), None),
        "f2_manhattan_2d": (tex(VORONOI, "Distance", {"voronoi_dimensions": "2D", "feature": "F2",
                                                      "distance": "MANHATTAN"}, Scale=2.5), 1.5e-3),
        "smooth_f1_color": (tex(VORONOI, "Color", {"feature": "SMOOTH_F1"}, Scale=2.5, Smoothness=0.8), 2e-3),
        "edge": (tex(VORONOI, "Distance", {"feature": "DISTANCE_TO_EDGE"}, Scale=2.5), 1e-3),
        "radius_2d": (tex(VORONOI, "Radius", {"voronoi_dimensions": "2D", "feature": "N_SPHERE_RADIUS"},
                          Scale=2.5), None),
        "chebychev_normalized": (tex(VORONOI, "Distance", {"distance": "CHEBYCHEV", "normalize": True},
                                     Scale=2.5), 1e-3),
        "minkowski": (tex(VORONOI, "Distance", {"distance": "MINKOWSKI"}, Scale=2.5, Exponent=1.5), 1e-3),
        "fractal_d2.5": (tex(VORONOI, "Distance", {"normalize": True}, Scale=2.0, Detail=2.5,
                             Roughness=0.6), 1e-3),
        "f1_4d_color": (tex(VORONOI, "Color", {"voronoi_dimensions": "4D"}, Scale=2.5, W=0.7), None),
        "f1_1d_w": (tex(VORONOI, "W", {"voronoi_dimensions": "1D"}, coords="w_gradient", Scale=6.0), None),
        "white_noise_of_cells": (white_noise_of_cells, None),
    },
    "patterns": {
        "wave_bands_x": (tex("ShaderNodeTexWave", "Fac", coords=None, Scale=5.0), 7e-3),
        "wave_rings_saw_distorted": (tex("ShaderNodeTexWave", "Fac", {"wave_type": "RINGS", "wave_profile": "SAW"},
                                         Scale=0.8, Distortion=4.0, Detail=3.0), None),
        "wave_diagonal_triangle": (tex("ShaderNodeTexWave", "Color", {"bands_direction": "DIAGONAL",
                                                                      "wave_profile": "TRI"},
                                       Scale=1.5, Distortion=2.0, Detail=2.5, **{"Phase Offset": 1.0}), 3.5e-3),
        "checker_color": (tex("ShaderNodeTexChecker", "Color", Scale=3.0, Color1=(0.9, 0.3, 0.1, 1.0),
                              Color2=(0.1, 0.4, 0.8, 1.0)), None),
        "checker_generated": (tex("ShaderNodeTexChecker", "Fac", coords=None, Scale=6.0), None),
        "brick_color": (tex("ShaderNodeTexBrick", "Color", Scale=2.0), None),
        "brick_offset_squash": (tex("ShaderNodeTexBrick", "Color", {"offset": 0.3, "offset_frequency": 3,
                                                                    "squash": 0.6, "squash_frequency": 2},
                                    Scale=2.0, Bias=0.3), None),
        "brick_mortar_smooth": (tex("ShaderNodeTexBrick", "Fac", Scale=1.5, **{"Mortar Size": 0.1,
                                                                               "Mortar Smooth": 0.5}), 1.2e-2),
        "magic_d2": (tex("ShaderNodeTexMagic", "Color", {"turbulence_depth": 2}, Scale=2.0), 5e-3),
        "magic_d5_fac": (tex("ShaderNodeTexMagic", "Fac", {"turbulence_depth": 5}, Scale=1.5, Distortion=2.0), 4e-2),
        **{f"gradient_{t.lower()}": (tex("ShaderNodeTexGradient", "Fac", {"gradient_type": t}), 1e-3)
           for t in ("LINEAR", "QUADRATIC", "EASING", "DIAGONAL", "SPHERICAL", "QUADRATIC_SPHERE", "RADIAL")},
    },
}


@pytest.mark.parametrize("family", list(CASES))
def test_textures_match_cycles(vsgl_module, tmp_path, family):
    import node_harness as nh
    cases = CASES[family]
    scene = nh.node_scene([build for build, _ in cases.values()])
    ref = nh.cells(nh.cycles_diffcol(scene, tmp_path), scene)
    got = nh.cells(nh.vsgl_albedo_input(scene, tmp_path), scene)
    failures = []
    for (name, (_, limit)), a, b in zip(cases.items(), got, ref):
        err = np.abs(a - b).max(1)
        frac = float((err > MISMATCH).mean())
        print(f"{family}/{name}: max {err.max():.2e} mean {err.mean():.2e} p99 {np.percentile(err, 99):.2e} "
              f"mismatch {frac:.3f} (|ref| {np.abs(b).mean():.3f})")
        assert np.isfinite(a).all()
        if limit is not None and err.max() > limit:
            failures.append(f"{name}: max {err.max():.2e} > {limit:.1e}")
        if limit is None and frac > MISMATCH_FRACTION:
            failures.append(f"{name}: mismatch {frac:.3f}")
    assert not failures, failures


# ---- the kernels alone: the GLSL at Cycles' own coordinates ---------------------------------

#: max |error| of any output evaluated at the coordinates Cycles used (measured ≤ 2e-5: float32
#: rounding, sin/cos of llvmpipe against the C library, FMA contraction)
EXACT = 1e-4

EXACT_CASES = {
    "fbm3d_d2": tex(NOISE, "Fac", Scale=5.0),
    "fbm3d_d15_color": tex(NOISE, "Color", Scale=3.0, Detail=15.0, Roughness=0.6),
    "fbm3d_d5.5_distortion": tex(NOISE, "Fac", Scale=5.0, Detail=5.5, Distortion=1.5),
    "fbm1d_color_distortion": tex(NOISE, "Color", {"noise_dimensions": "1D"}, coords="w_gradient", Scale=5.0,
                                  Distortion=1.0),
    "fbm2d_color_distortion": tex(NOISE, "Color", {"noise_dimensions": "2D"}, Scale=5.0, Distortion=1.0),
    "fbm4d_color_distortion": tex(NOISE, "Color", {"noise_dimensions": "4D"}, Scale=5.0, W=0.3, Distortion=0.7),
    "multifractal_2d": tex(NOISE, "Fac", {"noise_type": "MULTIFRACTAL", "noise_dimensions": "2D"}, Scale=3.0,
                           Detail=2.6, Roughness=0.7, Lacunarity=2.3),
    "ridged_4d": tex(NOISE, "Fac", {"noise_type": "RIDGED_MULTIFRACTAL", "noise_dimensions": "4D"}, Scale=3.0,
                     Detail=2.6, Offset=0.8, Gain=2.5),
    "hybrid_d0.5": tex(NOISE, "Fac", {"noise_type": "HYBRID_MULTIFRACTAL"}, Scale=5.0, Detail=0.5, Gain=3.0),
    "hetero_color": tex(NOISE, "Color", {"noise_type": "HETERO_TERRAIN"}, Scale=5.0, Detail=3.7),
    "voronoi_f1_color": tex(VORONOI, "Color", Scale=5.0),
    "voronoi_f1_position_fractal": tex(VORONOI, "Position", Scale=5.0, Detail=1.7),
    "voronoi_f2_2d_minkowski": tex(VORONOI, "Distance", {"voronoi_dimensions": "2D", "feature": "F2",
                                                         "distance": "MINKOWSKI", "normalize": True},
                                   Scale=5.0, Detail=1.3, Exponent=3.0),
    "voronoi_smooth_4d_color": tex(VORONOI, "Color", {"voronoi_dimensions": "4D", "feature": "SMOOTH_F1"},
                                   Scale=3.0, W=0.4, Detail=1.6, Roughness=0.7, Lacunarity=2.2,
                                   Randomness=0.8),
    "voronoi_edge_fractal": tex(VORONOI, "Distance", {"feature": "DISTANCE_TO_EDGE", "normalize": True},
                                Scale=3.0, Detail=2.5),
    "voronoi_radius_4d": tex(VORONOI, "Radius", {"voronoi_dimensions": "4D", "feature": "N_SPHERE_RADIUS"},
                             Scale=5.0),
    "voronoi_smooth_1d_w": tex(VORONOI, "W", {"voronoi_dimensions": "1D", "feature": "SMOOTH_F1"},
                                  coords="w_gradient", Scale=5.0),
    "wave_rings_tri": tex("ShaderNodeTexWave", "Fac", {"wave_type": "RINGS", "wave_profile": "TRI"}, Scale=1.5,
                          Distortion=2.0, Detail=2.5, **{"Phase Offset": 1.0}),
    "wave_bands_y_d15": tex("ShaderNodeTexWave", "Fac", {"bands_direction": "Y"}, Scale=12.0, Distortion=5.0,
                            Detail=15.0),
    "checker": tex("ShaderNodeTexChecker", "Fac", Scale=3.3),
    "brick_offset_squash": tex("ShaderNodeTexBrick", "Color", {"offset": 0.3, "offset_frequency": 3,
                                                               "squash": 0.6, "squash_frequency": 2},
                               Scale=4.0, Bias=0.3),
    "brick_mortar": tex("ShaderNodeTexBrick", "Fac", Scale=3.0, **{"Mortar Size": 0.1, "Mortar Smooth": 0.5}),
    "magic_d10": tex("ShaderNodeTexMagic", "Color", {"turbulence_depth": 10}, Scale=20.0, Distortion=0.7),
    "gradient_radial": tex("ShaderNodeTexGradient", "Fac", {"gradient_type": "RADIAL"}),
    "white_noise_3d": tex("ShaderNodeTexWhiteNoise", "Color"),
    "white_noise_2d": tex("ShaderNodeTexWhiteNoise", "Color", {"noise_dimensions": "2D"}),
    "white_noise_4d": tex("ShaderNodeTexWhiteNoise", "Value", {"noise_dimensions": "4D"}, W=0.25),
    "white_noise_1d": tex("ShaderNodeTexWhiteNoise", "Color", {"noise_dimensions": "1D"}, coords="w_gradient"),
    "white_noise_unlinked": tex("ShaderNodeTexWhiteNoise", "Color", coords=None),
}

_EXACT_MAIN = """
void main()
{
  ivec2 px = ivec2(gl_GlobalInvocationID.xy);
  if (px.x >= size.x || px.y >= size.y) {
    return;
  }
  g_P = texelFetch(coords, px, 0).xyz;   /* the Object coordinates Cycles used; the object is the identity */
  g_N = g_Ng = g_I = vec3(0.0, 0.0, 1.0);
  g_back = 0.0;
  g_obj = 0;
  imageStore(result, px, vec4(case_value(), 1.0));
}
"""


def _kernel_values(pkg, mat, sockets, coords, res):
    """Each socket's output evaluated by the GLSL (the handlers' generated code in a compute
    shader, TexCoord Object = the given coordinates) → list of (res·res, 3). Uses the compiler's
    internals: a Texture Coordinate node's outputs are pre-set in Context.values, keyed by
    (frame key, node name), so the walk never emits it."""
    import gpu
    compiler = importlib.import_module(pkg + ".scene.nodes.compiler")
    textures = importlib.import_module(pkg + ".gpu.textures")
    raster = importlib.import_module(pkg + ".gpu.raster")
    context = importlib.import_module(pkg + ".gpu.context")
    tcs = [n for n in mat.node_tree.nodes if n.bl_idname == "ShaderNodeTexCoord"]
    sources = []
    for sock in sockets:
        ctx = compiler.Context(mat)
        for n in tcs:   # the coordinates are Cycles', not the raster's
            ctx.values[(ctx.frames[0][0], n.name)] = {"Object": "g_P"}
        expr, gtype = compiler.output_value(ctx, sock.node, sock)[:2]
        body = "\n".join(ctx.lines)
        sources.append(f"vec3 case_value()\n{{\n{body}\n  return {compiler.convert(expr, gtype, 'vec3')};\n}}\n")
    # the libraries a compute shader can take (node_vector.glsl's bump uses dFdx)
    lib = textures.shader_source(*(n for n in raster.NODE_LIBRARIES if n in ("node_common.glsl", "node_texture.glsl")))
    table = np.zeros((1, raster.OBJECT_TEXELS, 4), np.float32)
    for i in range(3):
        table[0, i, i] = table[0, 3 + i, i] = 1.0
    table[0, 9, :3] = 1.0

    def run():
        co = np.concatenate([coords, np.ones((len(coords), 1))], 1)
        co_tex = textures.upload(co, res, res)
        obj_tex = textures.upload(table, raster.OBJECT_TEXELS, 1)
        out = []
        for src in sources:
            info = gpu.types.GPUShaderCreateInfo()
            info.sampler(0, "FLOAT_2D", "coords")
            info.sampler(1, "FLOAT_2D", "objects")
            info.image(0, "RGBA32F", "FLOAT_2D", "result", qualifiers={"WRITE"})
            info.push_constant("IVEC2", "size")
            info.local_group_size(8, 8)
            info.compute_source(lib + "\n" + src + _EXACT_MAIN)
            shader = gpu.shader.create_from_info(info)
            img = textures.empty(res, res)
            shader.bind()
            shader.uniform_sampler("coords", co_tex)
            shader.uniform_sampler("objects", obj_tex)
            shader.image("result", img)
            shader.uniform_int("size", (res, res))
            gpu.compute.dispatch(shader, -(-res // 8), -(-res // 8), 1)
            out.append(textures.download(img)[:, :3].copy())
        return out
    return context.call_with_gpu_context(run)


def _cycles_aovs(scene, tmp_path, names):
    """Cycles' AOVs ``names`` at one sample per pixel (box filter 0.01 px, as node_harness):
    name → (h·w, 3), rows top-to-bottom as the EXR stores them."""
    import OpenEXR
    scene.render.engine = "CYCLES"
    c = scene.cycles
    c.samples, c.use_denoising, c.use_adaptive_sampling, c.device = 1, False, False, "CPU"
    c.pixel_filter_type, c.filter_width = "BOX", 0.01
    im = scene.render.image_settings
    im.media_type, im.color_depth = "MULTI_LAYER_IMAGE", "32"
    scene.render.filepath = str(tmp_path / "aovs.exr")
    with bpy.context.temp_override(scene=scene):
        bpy.ops.render.render(write_still=True, scene=scene.name)
    ch = {}
    with OpenEXR.File(scene.render.filepath, separate_channels=True) as f:
        for part in f.parts:
            ch.update(part.channels)
    return {n: np.stack([np.asarray(ch[f"ViewLayer.{n}.{c}"].pixels, np.float32).reshape(-1) for c in "RGB"], -1)
            for n in names}


def test_kernels_match_cycles_at_its_coordinates(vsgl_module, tmp_path):
    """Cycles writes the Object coordinates and every case's output to AOVs of one render; the
    GLSL evaluates the same node trees at exactly those coordinates."""
    import node_harness as nh
    res = 32
    scene, (ob,) = nh.grid_scene(1)
    scene.render.resolution_x = scene.render.resolution_y = res
    scene.camera.data.ortho_scale = 2.0          # the plane fills the frame
    mat = bpy.data.materials.new("Kernels")
    tree = mat.node_tree
    for nd in list(tree.nodes):
        tree.nodes.remove(nd)
    layer = scene.view_layers[0]

    def aov(name, sock):
        a = layer.aovs.add()
        a.name, a.type = name, "COLOR"
        out = tree.nodes.new("ShaderNodeOutputAOV")
        out.aov_name = name
        tree.links.new(sock, out.inputs["Color"])
    aov("coords", _object(tree))
    sockets = []
    for k, build in enumerate(EXACT_CASES.values()):
        sockets.append(build(tree))
        aov(f"case{k:02d}", sockets[-1])
    ob.data.materials.append(mat)
    names = ["coords"] + [f"case{k:02d}" for k in range(len(sockets))]
    passes = _cycles_aovs(scene, tmp_path, names)
    got = _kernel_values(vsgl_module.__name__ + ".vsgl_addon", mat, sockets, passes["coords"], res)
    failures = []
    for k, (name, a) in enumerate(zip(EXACT_CASES, got)):
        b = passes[f"case{k:02d}"]
        err = np.abs(a - b).max(1)
        print(f"kernel/{name}: max {err.max():.2e} mean {err.mean():.2e} (|ref| {np.abs(b).mean():.3f})")
        if not err.max() <= EXACT:
            failures.append(f"{name}: max {err.max():.2e}")
    assert not failures, failures
