"""Converter nodes → GLSL (shaders/node_color.glsl): Math, Vector Math, Clamp, Map Range,
Separate/Combine XYZ, RGB to BW, Blackbody, Wavelength, Float Curve, Vector Curves, Mapping (unless
vector.py registers one) and Vector Rotate.

The results matched are Cycles' (intern/cycles/kernel/svm/{math,math_util,clamp,map_range,
mapping_util,vector_rotate,blackbody,ramp,convert}.h). Operations are chosen in Python, so each
node compiles to the one expression it needs."""
from .color import TABLE, check_current, mixed_curves, curves_table, table_lookup, table_var
from .compiler import lit
from .registry import HANDLERS, handler

#: Math operation → GLSL of the inputs a, b, c (svm_math)
MATH = {
    "ADD": "{a} + {b}",
    "SUBTRACT": "{a} - {b}",
    "MULTIPLY": "{a} * {b}",
    "DIVIDE": "node_safe_divide({a}, {b})",
    "MULTIPLY_ADD": "{a} * {b} + {c}",
    "POWER": "node_math_pow({a}, {b})",
    "LOGARITHM": "node_math_log({a}, {b})",
    "SQRT": "sqrt(max({a}, 0.0))",
    "INVERSE_SQRT": "node_math_inversesqrt({a})",
    "ABSOLUTE": "abs({a})",
    "EXPONENT": "exp({a})",
    "MINIMUM": "min({a}, {b})",
    "MAXIMUM": "max({a}, {b})",
    "LESS_THAN": "({a} < {b} ? 1.0 : 0.0)",
    "GREATER_THAN": "({a} > {b} ? 1.0 : 0.0)",
    "SIGN": "sign({a})",
    "COMPARE": "node_math_compare({a}, {b}, {c})",
    "SMOOTH_MIN": "node_math_smoothmin({a}, {b}, {c})",
    "SMOOTH_MAX": "(-node_math_smoothmin(-({a}), -({b}), {c}))",
    "ROUND": "floor({a} + 0.5)",
    "FLOOR": "floor({a})",
    "CEIL": "ceil({a})",
    "TRUNC": "trunc({a})",
    "FRACT": "({a} - floor({a}))",
    "MODULO": "node_math_fmod({a}, {b})",
    "FLOORED_MODULO": "node_math_floored_mod({a}, {b})",
    "WRAP": "node_math_wrap({a}, {b}, {c})",
    "SNAP": "(floor(node_safe_divide({a}, {b})) * {b})",
    "PINGPONG": "node_math_pingpong({a}, {b})",
    "SINE": "sin({a})",
    "COSINE": "cos({a})",
    "TANGENT": "tan({a})",
    "ARCSINE": "node_math_asin({a})",
    "ARCCOSINE": "node_math_acos({a})",
    "ARCTANGENT": "atan({a})",
    "ARCTAN2": "node_math_atan2({a}, {b})",
    "SINH": "sinh({a})",
    "COSH": "cosh({a})",
    "TANH": "node_math_tanh({a})",
    "RADIANS": "({a} * 0.017453292519943295)",
    "DEGREES": "({a} * 57.29577951308232)",
}

#: Vector Math operation → (output, GLSL of a, b, c and s (Scale / IOR)) (svm_vector_math)
VECTOR_MATH = {
    "ADD": ("Vector", "{a} + {b}"),
    "SUBTRACT": ("Vector", "{a} - {b}"),
    "MULTIPLY": ("Vector", "{a} * {b}"),
    "DIVIDE": ("Vector", "node_math_safe_divide3({a}, {b})"),
    "MULTIPLY_ADD": ("Vector", "{a} * {b} + {c}"),
    "CROSS_PRODUCT": ("Vector", "cross({a}, {b})"),
    "PROJECT": ("Vector", "node_math_project({a}, {b})"),
    "REFLECT": ("Vector", "node_math_reflect({a}, {b})"),
    "REFRACT": ("Vector", "node_math_refract({a}, {b}, {s})"),
    "FACEFORWARD": ("Vector", "faceforward({a}, {b}, {c})"),
    "DOT_PRODUCT": ("Value", "dot({a}, {b})"),
    "DISTANCE": ("Value", "distance({a}, {b})"),
    "LENGTH": ("Value", "length({a})"),
    "SCALE": ("Vector", "{a} * {s}"),
    "NORMALIZE": ("Vector", "node_safe_normalize({a})"),
    "ABSOLUTE": ("Vector", "abs({a})"),
    "POWER": ("Vector", "node_math_pow3({a}, {b})"),
    "SIGN": ("Vector", "sign({a})"),
    "MINIMUM": ("Vector", "min({a}, {b})"),
    "MAXIMUM": ("Vector", "max({a}, {b})"),
    "FLOOR": ("Vector", "floor({a})"),
    "CEIL": ("Vector", "ceil({a})"),
    "FRACTION": ("Vector", "({a} - floor({a}))"),
    "MODULO": ("Vector", "node_math_fmod3({a}, {b})"),
    "WRAP": ("Vector", "node_math_wrap3({a}, {b}, {c})"),
    "SNAP": ("Vector", "(floor(node_math_safe_divide3({a}, {b})) * {b})"),
    "SINE": ("Vector", "sin({a})"),
    "COSINE": ("Vector", "cos({a})"),
    "TANGENT": ("Vector", "tan({a})"),
}

MAP_RANGE_MODE = {"LINEAR": 0, "STEPPED": 1, "SMOOTHSTEP": 2, "SMOOTHERSTEP": 3}
MAPPING_TYPE = {"POINT": 0, "TEXTURE": 1, "VECTOR": 2, "NORMAL": 3}


def _used(expr, key):
    return "{" + key + "}" in expr


@handler("ShaderNodeMath")
def math(ctx, node):
    expr = MATH.get(node.operation)
    if expr is None:
        ctx.unsupported_node(node, node.operation)
        return {}
    # inputs bound to variables when used twice (FRACT, SNAP ...), literals/names otherwise
    args = {}
    for key, ident in (("a", "Value"), ("b", "Value_001"), ("c", "Value_002")):
        if _used(expr, key):
            v = ctx.inp(node, ident, "float")
            args[key] = ctx.var("float", v) if expr.count("{" + key + "}") > 1 else v
    out = ctx.var("float", expr.format(**args))
    if node.use_clamp:
        out = ctx.var("float", f"clamp({out}, 0.0, 1.0)")
    return {"Value": out}


@handler("ShaderNodeVectorMath")
def vector_math(ctx, node):
    entry = VECTOR_MATH.get(node.operation)
    if entry is None:
        ctx.unsupported_node(node, node.operation)
        return {}
    output, expr = entry
    args = {}
    for key, ident, gtype in (("a", "Vector", "vec3"), ("b", "Vector_001", "vec3"),
                              ("c", "Vector_002", "vec3"), ("s", "Scale", "float")):
        if _used(expr, key):
            v = ctx.inp(node, ident, gtype)
            args[key] = ctx.var(gtype, v) if expr.count("{" + key + "}") > 1 else v
    if output == "Value":
        return {"Value": ctx.var("float", expr.format(**args))}
    return {"Vector": ctx.var("vec3", expr.format(**args))}


@handler("ShaderNodeClamp")
def clamp_node(ctx, node):
    v, lo, hi = ctx.inp(node, "Value"), ctx.inp(node, "Min"), ctx.inp(node, "Max")
    fn = "node_math_clamp_range" if node.clamp_type == "RANGE" else "node_math_clamp"
    return {"Result": ctx.var("float", f"{fn}({v}, {lo}, {hi})")}


@handler("ShaderNodeMapRange")
def map_range(ctx, node):
    """Map Range (map_range.h). Float: Cycles inserts a Range clamp to [To Min, To Max] when
    clamp is on (MapRangeNode::expand); vector: the kernel clamps LINEAR and STEPPED only."""
    mode = MAP_RANGE_MODE.get(node.interpolation_type, 0)
    if node.data_type == "FLOAT_VECTOR":
        i = lambda n: ctx.inp(node, n, "vec3")  # noqa: E731
        tmin, tmax = ctx.var("vec3", i("To_Min_FLOAT3")), ctx.var("vec3", i("To_Max_FLOAT3"))
        out = ctx.var("vec3", f"node_math_map_range3({i('Vector')}, {i('From_Min_FLOAT3')}, {i('From_Max_FLOAT3')}, "
                              f"{tmin}, {tmax}, {i('Steps_FLOAT3')}, {mode})")
        if node.clamp and mode in (0, 1):
            out = ctx.var("vec3", f"node_math_clamp_range3({out}, {tmin}, {tmax})")
        return {"Vector": out}
    i = lambda n: ctx.inp(node, n, "float")  # noqa: E731
    tmin, tmax = ctx.var("float", i("To Min")), ctx.var("float", i("To Max"))
    out = ctx.var("float", f"node_math_map_range({i('Value')}, {i('From Min')}, {i('From Max')}, {tmin}, {tmax}, "
                           f"{i('Steps')}, {mode})")
    if node.clamp:
        out = ctx.var("float", f"node_math_clamp_range({out}, {tmin}, {tmax})")
    return {"Result": out}


@handler("ShaderNodeSeparateXYZ")
def separate_xyz(ctx, node):
    v = ctx.var("vec3", ctx.inp(node, "Vector"))
    return {"X": f"{v}.x", "Y": f"{v}.y", "Z": f"{v}.z"}


@handler("ShaderNodeCombineXYZ")
def combine_xyz(ctx, node):
    return {"Vector": ctx.var("vec3", f"vec3({ctx.inp(node, 'X')}, {ctx.inp(node, 'Y')}, {ctx.inp(node, 'Z')})")}


def _rec709_only(ctx, node):
    """Blackbody and RGB to BW are written for the Linear Rec.709 working space (the default);
    Blender 5.0 files may choose Rec.2020 or ACEScg, where Cycles converts (rec709_to_rgb,
    rgb_to_y) and we do not."""
    try:
        import bpy
        space = bpy.data.colorspace.working_space
    except (ImportError, AttributeError):
        return
    if space != "Linear Rec.709":
        ctx.warn(f"{node.bl_idname} assumes the Linear Rec.709 working space (the file's is {space})")


@handler("ShaderNodeRGBToBW")
def rgb_to_bw(ctx, node):
    """Luminance with Cycles' coefficients for the default config (linear_rgb_to_gray)."""
    _rec709_only(ctx, node)
    return {"Val": ctx.var("float", f"node_color_luminance({ctx.inp(node, 'Color')})")}


@handler("ShaderNodeBlackbody")
def blackbody(ctx, node):
    """Cycles' piecewise fit in Rec. 709 — the default config's scene-linear space (another
    working space would need Cycles' rec709_to_rgb matrix: not applied, warned about)."""
    _rec709_only(ctx, node)
    return {"Color": ctx.var("vec3", f"node_color_blackbody({ctx.inp(node, 'Temperature')})")}


@handler("ShaderNodeWavelength")
def wavelength(ctx, node):
    """Wavelength (wavelength.h): the CIE colour matching functions in Rec. 709, 0 outside
    380–780 nm."""
    _rec709_only(ctx, node)
    return {"Color": ctx.var("vec3", f"node_color_wavelength({ctx.inp(node, 'Wavelength')})")}


@handler("ShaderNodeFloatCurve")
def float_curve(ctx, node):
    """Float Curve (ramp.h svm_node_curve): the curve sampled at 257 points over its x range."""
    mapping = node.mapping
    check_current(ctx, node, mapping, 1)
    rows, lo, hi = curves_table(mapping, 1, False)
    tbl = table_var(ctx, [(r[0],) for r in rows])
    value = ctx.var("float", ctx.inp(node, "Value"))
    rng = hi - lo
    rel = f"({value} - {lit(lo)}) / {lit(rng if rng != 0 else 1e-30)}"
    v = table_lookup(ctx, tbl, TABLE + 1, rel, True, mapping.extend == "EXTRAPOLATED")
    fac = ctx.inp(node, "Factor")
    return {"Value": ctx.var("float", f"(1.0 - {fac}) * {value} + {fac} * {v}.x")}


@handler("ShaderNodeVectorCurve")
def vector_curves(ctx, node):
    """Vector Curves (svm_node_curves over the X, Y, Z curves), mixed with the input by Fac."""
    return {"Vector": mixed_curves(ctx, node, "Vector", 3, False)}


def mapping(ctx, node):
    """Mapping (mapping_util.h svm_mapping), Euler XYZ rotation."""
    i = lambda n: ctx.inp(node, n, "vec3")  # noqa: E731
    kind = MAPPING_TYPE.get(node.vector_type, 0)
    return {"Vector": ctx.var("vec3", f"node_math_mapping({i('Vector')}, {i('Location')}, {i('Rotation')}, "
                                      f"{i('Scale')}, {kind})")}


if "ShaderNodeMapping" not in HANDLERS:      # a handler of vector.py (imported later) replaces it
    handler("ShaderNodeMapping")(mapping)


@handler("ShaderNodeVectorRotate")
def vector_rotate(ctx, node):
    """Vector Rotate (vector_rotate.h): Euler XYZ, or about an axis (X, Y, Z or the normalised
    Axis input; a zero axis leaves the vector as it is); invert rotates backwards."""
    v, center = ctx.inp(node, "Vector"), ctx.inp(node, "Center")
    kind = node.rotation_type
    if kind == "EULER_XYZ":
        m = f"node_math_euler_xyz({ctx.inp(node, 'Rotation')})"
        if node.invert:
            m = f"transpose({m})"
        return {"Vector": ctx.var("vec3", f"{m} * ({v} - {center}) + {center}")}
    axis = {"X_AXIS": "vec3(1.0, 0.0, 0.0)", "Y_AXIS": "vec3(0.0, 1.0, 0.0)",
            "Z_AXIS": "vec3(0.0, 0.0, 1.0)"}.get(kind)
    if axis is None:
        axis = ctx.var("vec3", f"node_safe_normalize({ctx.inp(node, 'Axis')})")
    angle = ctx.inp(node, "Angle")
    if node.invert:
        angle = f"(-{angle})"
    vv, cc = ctx.var("vec3", v), ctx.var("vec3", center)
    return {"Vector": ctx.var("vec3", f"(dot({axis}, {axis}) != 0.0 ? node_math_rotate_axis({vv} - {cc}, {axis}, {angle}) + {cc} : {vv})")}

