"""Procedural texture nodes → GLSL (``shaders/node_texture.glsl``, functions ``node_tex_*``):
Noise (1D–4D, fBM, Multifractal, Hybrid/Ridged Multifractal, Hetero Terrain), Voronoi (1D–4D,
F1, F2, Smooth F1, Distance to Edge, N-Sphere Radius, the four metrics, fractal Detail),
Wave, Checker, Brick, Gradient, Magic and White Noise.

They reproduce Blender 5's Cycles kernels (intern/cycles/kernel/svm/noisetex.h, fractal_noise.h,
voronoi.h, wave.h, checker.h, brick.h, gradient.h, magic.h, white_noise.h and util/hash.h): the
same lookup3 and PCG hashes, Perlin gradients and order of operations, so at the same
coordinates a texture matches Cycles to float32 rounding (tests/blender/test_node_textures.py
measures it). The node's legacy texture-mapping box is ignored (identity by default). An
unlinked Vector is the Generated coordinate, as in Blender (White Noise: its (0, 0, 0) default).

Enum properties are read here and baked into the call as int literals (the GLSL #defines); a
Noise's colour channels are only computed when its Color output is linked.
"""
from .compiler import lit
from .registry import handler

NOISE_TYPES = {"MULTIFRACTAL": 0, "FBM": 1, "HYBRID_MULTIFRACTAL": 2, "RIDGED_MULTIFRACTAL": 3,
               "HETERO_TERRAIN": 4}
VORONOI_FEATURES = {"F1": 0, "F2": 1, "SMOOTH_F1": 2, "DISTANCE_TO_EDGE": 3, "N_SPHERE_RADIUS": 4}
VORONOI_METRICS = {"EUCLIDEAN": 0, "MANHATTAN": 1, "CHEBYCHEV": 2, "MINKOWSKI": 3}
DIMENSIONS = {"1D": 1, "2D": 2, "3D": 3, "4D": 4}
GRADIENT_TYPES = {"LINEAR": 0, "QUADRATIC": 1, "EASING": 2, "DIAGONAL": 3, "SPHERICAL": 4,
                  "QUADRATIC_SPHERE": 5, "RADIAL": 6}
WAVE_PROFILES = {"SIN": 0, "SAW": 1, "TRI": 2}
BANDS_DIRECTIONS = {"X": 0, "Y": 1, "Z": 2, "DIAGONAL": 3}
RINGS_DIRECTIONS = {"X": 0, "Y": 1, "Z": 2, "SPHERICAL": 3}


def _vector(ctx, node):
    return ctx.inp(node, "Vector") if ctx.linked(node, "Vector") else "node_generated()"


def _used(node, name):
    out = node.outputs.get(name)
    return out is not None and out.is_linked


def _bool(v):
    return "true" if v else "false"


def _point(ctx, node, dim, scale, vector=None):
    """The vec4 a texture of ``dim`` dimensions reads: Vector·Scale (its xy for 2D) and W·Scale
    (x for 1D, w for 4D), as Cycles lays them out (noisetex.h, voronoi.h)."""
    if dim == 1:
        return ctx.var("vec4", f"vec4({ctx.inp(node, 'W')} * {scale}, 0.0, 0.0, 0.0)")
    v = ctx.var("vec3", f"{vector or _vector(ctx, node)} * {scale}")
    if dim == 2:
        return ctx.var("vec4", f"vec4({v}.xy, 0.0, 0.0)")
    if dim == 3:
        return ctx.var("vec4", f"vec4({v}, 0.0)")
    return ctx.var("vec4", f"vec4({v}, {ctx.inp(node, 'W')} * {scale})")


@handler("ShaderNodeTexNoise")
def noise(ctx, node):
    dim = DIMENSIONS.get(node.noise_dimensions, 3)
    ntype = NOISE_TYPES.get(getattr(node, "noise_type", "FBM"), 1)
    i = lambda name: ctx.inp(node, name)  # noqa: E731
    scale = ctx.var("float", i("Scale"))
    p = _point(ctx, node, dim, scale)
    color = ctx.var("vec3", f"node_tex_noise({p}, {dim}, {ntype}, {i('Detail')}, {i('Roughness')}, "
                            f"{i('Lacunarity')}, {i('Offset')}, {i('Gain')}, {i('Distortion')}, "
                            f"{_bool(getattr(node, 'normalize', True))}, {_bool(_used(node, 'Color'))})")
    return {"Fac": ctx.var("float", f"{color}.x"), "Color": color}


@handler("ShaderNodeTexVoronoi")
def voronoi(ctx, node):
    dim = DIMENSIONS.get(node.voronoi_dimensions, 3)
    feature = VORONOI_FEATURES.get(node.feature, 0)
    metric = VORONOI_METRICS.get(node.distance, 0)
    i = lambda name: ctx.inp(node, name)  # noqa: E731
    scale = ctx.var("float", i("Scale"))
    p = _point(ctx, node, dim, scale)
    dist = ctx.var("float", "0.0")
    color = ctx.var("vec3", "vec3(0.0)")
    pos = ctx.var("vec4", "vec4(0.0)")
    ctx.line(f"node_tex_voronoi({p}, {dim}, {feature}, {metric}, {scale}, {i('Detail')}, {i('Roughness')}, "
             f"{i('Lacunarity')}, {i('Smoothness')}, {i('Exponent')}, {i('Randomness')}, "
             f"{_bool(getattr(node, 'normalize', False))}, {dist}, {color}, {pos});")
    if feature == VORONOI_FEATURES["N_SPHERE_RADIUS"]:
        return {"Radius": dist}
    if feature == VORONOI_FEATURES["DISTANCE_TO_EDGE"]:
        return {"Distance": dist}
    out = {"Distance": dist, "Color": color}
    if dim == 1:
        out["W"] = ctx.var("float", f"{pos}.x")
    elif dim == 2:
        out["Position"] = ctx.var("vec3", f"vec3({pos}.xy, 0.0)")
    else:
        out["Position"] = ctx.var("vec3", f"{pos}.xyz")
        if dim == 4:
            out["W"] = ctx.var("float", f"{pos}.w")
    return out


@handler("ShaderNodeTexWhiteNoise")
def white_noise(ctx, node):
    """White Noise (svm/white_noise.h): hashes of the point's float bits, no Scale; an unlinked
    Vector is its default (0, 0, 0), not the Generated coordinate (Cycles' socket has no
    texture-coordinate default)."""
    dim = DIMENSIONS.get(node.noise_dimensions, 3)
    p = _point(ctx, node, dim, "1.0", vector=ctx.inp(node, "Vector"))
    color = ctx.var("vec3", f"node_tex_white_noise({p}, {dim})")
    return {"Value": ctx.var("float", f"{color}.x"), "Color": color}


@handler("ShaderNodeTexWave")
def wave(ctx, node):
    bands = node.wave_type == "BANDS"
    direction = (BANDS_DIRECTIONS.get(node.bands_direction, 0) if bands
                 else RINGS_DIRECTIONS.get(node.rings_direction, 3))
    profile = WAVE_PROFILES.get(node.wave_profile, 0)
    i = lambda name: ctx.inp(node, name)  # noqa: E731
    fac = ctx.var("float", f"node_tex_wave({_vector(ctx, node)} * {i('Scale')}, {0 if bands else 1}, "
                           f"{direction}, {profile}, {i('Distortion')}, {i('Detail')}, {i('Detail Scale')}, "
                           f"{i('Detail Roughness')}, {i('Phase Offset')})")
    return {"Fac": fac, "Color": ctx.var("vec3", f"vec3({fac})")}


@handler("ShaderNodeTexChecker")
def checker(ctx, node):
    fac = ctx.var("float", f"node_tex_checker({_vector(ctx, node)} * {ctx.inp(node, 'Scale')})")
    color = ctx.var("vec3", f"{fac} == 1.0 ? {ctx.inp(node, 'Color1')} : {ctx.inp(node, 'Color2')}")
    return {"Fac": fac, "Color": color}


@handler("ShaderNodeTexBrick")
def brick(ctx, node):
    i = lambda name: ctx.inp(node, name)  # noqa: E731
    tm = ctx.var("vec2", f"node_tex_brick({_vector(ctx, node)} * {i('Scale')}, {i('Mortar Size')}, "
                         f"{i('Mortar Smooth')}, {i('Bias')}, {i('Brick Width')}, {i('Row Height')}, "
                         f"{lit(node.offset)}, {int(node.offset_frequency)}, {lit(node.squash)}, "
                         f"{int(node.squash_frequency)})")
    c1 = ctx.var("vec3", i("Color1"))
    brick_color = ctx.var("vec3", f"{tm}.y != 1.0 ? (1.0 - {tm}.x) * {c1} + {tm}.x * {i('Color2')} : {c1}")
    color = ctx.var("vec3", f"{brick_color} * (1.0 - {tm}.y) + {i('Mortar')} * {tm}.y")
    return {"Color": color, "Fac": ctx.var("float", f"{tm}.y")}


@handler("ShaderNodeTexGradient")
def gradient(ctx, node):
    gtype = GRADIENT_TYPES.get(node.gradient_type, 0)
    fac = ctx.var("float", f"node_tex_gradient({_vector(ctx, node)}, {gtype})")
    return {"Fac": fac, "Color": ctx.var("vec3", f"vec3({fac})")}


@handler("ShaderNodeTexMagic")
def magic(ctx, node):
    color = ctx.var("vec3", f"node_tex_magic({_vector(ctx, node)}, {ctx.inp(node, 'Scale')}, "
                            f"{int(node.turbulence_depth)}, {ctx.inp(node, 'Distortion')})")
    return {"Color": color, "Fac": ctx.var("float", f"({color}.x + {color}.y + {color}.z) * (1.0 / 3.0)")}
