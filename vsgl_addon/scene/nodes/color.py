"""Colour nodes → GLSL (shaders/node_color.glsl): Mix (float, vector, colour with every blend
mode), the legacy MixRGB, Color Ramp, RGB Curves, Hue/Saturation/Value, Bright/Contrast,
Invert, Gamma, Separate/Combine Color (RGB, HSV, HSL).

The results matched are Cycles' (intern/cycles/kernel/svm/{mix,color_util,ramp,hsv,
brightness,gamma,invert,sepcomb_color}.h). Color ramps and curves are baked like Cycles bakes
them (intern/cycles/blender/util.h colorramp_to_array / curvemapping_color_to_array): a table of
RAMP_TABLE_SIZE + 1 = 257 samples, read in the shader with the same interpolation and
end-slope extrapolation as ramp.h's rgb_ramp_lookup, so a ramp's CONSTANT steps land where
Cycles' land (on the 1/256 grid) and B-spline / Cardinal / Ease and HSV/HSL hue interpolation
need no GLSL of their own. The tables are literals in the generated source (its cache key).

Curves are sampled with ``CurveMapping.evaluate``, which reads the curve's table (building it
when there is none yet, as Blender's own readers do); Blender keeps the table current whenever a
curve is edited in the UI or ``mapping.update()`` is called. Cycles calls
``BKE_curvemapping_changed_all`` before sampling; we must not write bpy data on the render
thread, so a curve whose points a script changed without ``mapping.update()`` renders with its
previous table here — the compiler warns (check_current: a Bézier curve passes
through its points, the old table does not).
"""
import re

from .compiler import lit
from .registry import handler

#: Cycles' RAMP_TABLE_SIZE: tables have TABLE + 1 samples at i / TABLE
TABLE = 256

BLEND = {
    "MIX": "mix", "DARKEN": "darken", "MULTIPLY": "multiply", "BURN": "burn", "LIGHTEN": "lighten",
    "SCREEN": "screen", "DODGE": "dodge", "ADD": "add", "OVERLAY": "overlay",
    "SOFT_LIGHT": "soft_light", "LINEAR_LIGHT": "linear_light", "DIFFERENCE": "difference",
    "EXCLUSION": "exclusion", "SUBTRACT": "subtract", "DIVIDE": "divide", "HUE": "hue",
    "SATURATION": "saturation", "VALUE": "value", "COLOR": "color",
}


def _f(v):
    """A compact float literal (7 significant digits: float32 precision)."""
    v = float(v)
    if v != v or abs(v) == float("inf"):
        return lit(v)
    s = f"{v:.7g}"
    if "e" not in s and "." not in s:
        s += ".0"
    return s


def table_var(ctx, rows):
    """Declare a ``const vec4`` table of ``rows`` (sequences of up to 4 floats); its name."""
    ctx.counter += 1
    name = f"t{ctx.counter}"
    items = ", ".join("vec4(" + ", ".join(_f(x) for x in (list(r) + [0.0] * 4)[:4]) + ")" for r in rows)
    ctx.line(f"const vec4 {name}[{len(rows)}] = vec4[{len(rows)}]({items});")
    return name


def table_lookup(ctx, table, n, f, interpolate=True, extrapolate=False):
    """vec4 of ``table`` (n samples over [0, 1]) at ``f``, as ramp.h's rgb_ramp_lookup: linear
    between samples (or the sample below when not ``interpolate``), f clamped to [0, 1] or, with
    ``extrapolate``, continued along the end samples' slope."""
    last = n - 1
    ff = f if re.fullmatch(r"t\d+", f) else ctx.var("float", f)
    fs = ctx.var("float", f"clamp({ff}, 0.0, 1.0) * {last}.0")
    i = ctx.var("int", f"clamp(int({fs}), 0, {last})")
    out = ctx.var("vec4", f"{table}[{i}]")
    if interpolate:
        ctx.line(f"if ({fs} - float({i}) > 0.0) {{ {out} = mix({out}, {table}[min({i} + 1, {last})], {fs} - float({i})); }}")
    if extrapolate:
        ctx.line(f"if ({ff} < 0.0) {{ {out} = {table}[0] + ({table}[0] - {table}[1]) * (-{ff} * {last}.0); }}")
        ctx.line(f"if ({ff} > 1.0) {{ {out} = {table}[{last}] + ({table}[{last}] - {table}[{last - 1}]) * (({ff} - 1.0) * {last}.0); }}")
    return out


# ---- Mix ---------------------------------------------------------------------------------------

def blend(ctx, blend_type, t, a, b):
    fn = BLEND.get(blend_type)
    if fn is None:
        return None
    return ctx.var("vec3", f"node_color_blend_{fn}({t}, {a}, {b})")


@handler("ShaderNodeMix")
def mix(ctx, node):
    """Mix (mix.h): FLOAT and VECTOR are a·(1 − t) + b·t (VECTOR with a per-component factor when
    non-uniform), RGBA the blend mode; clamp_factor saturates t, clamp_result the colour."""
    dt = node.data_type
    clamp_t = getattr(node, "clamp_factor", True)
    if dt == "VECTOR" and node.factor_mode == "NON_UNIFORM":
        t = ctx.inp(node, "Factor_Vector")
        t = ctx.var("vec3", f"clamp({t}, 0.0, 1.0)" if clamp_t else t)
    else:
        t = ctx.inp(node, "Factor_Float")
        t = ctx.var("float", f"clamp({t}, 0.0, 1.0)" if clamp_t else t)
    if dt == "FLOAT":
        a, b = ctx.inp(node, "A_Float"), ctx.inp(node, "B_Float")
        return {"Result_Float": ctx.var("float", f"{a} * (1.0 - {t}) + {b} * {t}")}
    if dt == "VECTOR":
        a, b = ctx.inp(node, "A_Vector"), ctx.inp(node, "B_Vector")
        return {"Result_Vector": ctx.var("vec3", f"{a} * (1.0 - {t}) + {b} * {t}")}
    if dt == "RGBA":
        a, b = ctx.inp(node, "A_Color"), ctx.inp(node, "B_Color")
        out = blend(ctx, node.blend_type, t, a, b)
        if out is None:
            ctx.unsupported_node(node, node.blend_type)
            return {}
        if getattr(node, "clamp_result", False):
            out = ctx.var("vec3", f"clamp({out}, 0.0, 1.0)")
        return {"Result_Color": out}
    ctx.unsupported_node(node, dt)
    return {}


@handler("ShaderNodeMixRGB")
def mix_rgb(ctx, node):
    """The legacy Mix node (mix.h svm_node_mix): the factor is always clamped to [0, 1],
    use_clamp saturates the result."""
    t = ctx.var("float", f"clamp({ctx.inp(node, 'Fac')}, 0.0, 1.0)")
    out = blend(ctx, node.blend_type, t, ctx.inp(node, "Color1"), ctx.inp(node, "Color2"))
    if out is None:
        ctx.unsupported_node(node, node.blend_type)
        return {}
    if node.use_clamp:
        out = ctx.var("vec3", f"clamp({out}, 0.0, 1.0)")
    return {"Color": out}


# ---- ramps and curves ------------------------------------------------------------------------

@handler("ShaderNodeValToRGB")
def color_ramp(ctx, node):
    """Color Ramp (ramp.h svm_node_rgb_ramp): the ramp's 257 samples, linear between them unless
    the ramp is CONSTANT; Fac clamped to [0, 1]."""
    ramp = node.color_ramp
    rows = [tuple(ramp.evaluate(i / TABLE)) for i in range(TABLE + 1)]
    tbl = table_var(ctx, rows)
    v = table_lookup(ctx, tbl, TABLE + 1, ctx.inp(node, "Fac"), ramp.interpolation != "CONSTANT")
    return {"Color": ctx.var("vec3", f"{v}.rgb"), "Alpha": ctx.var("float", f"{v}.a")}


def _curve_range(mapping, count):
    """(min, max) of the first and last points' x over the first ``count`` curves (Cycles'
    curvemapping_minmax)."""
    lo, hi = float("inf"), float("-inf")
    for c in list(mapping.curves)[:count]:
        pts = c.points
        if len(pts):
            lo = min(lo, pts[0].location[0])
            hi = max(hi, pts[len(pts) - 1].location[0])
    if lo == float("inf"):
        lo, hi = 0.0, 1.0
    return lo, hi


def curves_table(mapping, count, combined):
    """257 rows of the curves sampled over their x range: (R, G, B) or, for RGB Curves
    (``combined``), R(C(t)), G(C(t)), B(C(t)) with C the fourth (combined) curve. Returns
    (rows, lo, hi)."""
    lo, hi = _curve_range(mapping, count)
    curves = list(mapping.curves)

    def ev(curve, x):
        try:
            return mapping.evaluate(curve, x)
        except (RuntimeError, ValueError):      # no table (never seen in 5.0): the identity
            return x
    rows = []
    for i in range(TABLE + 1):
        t = lo + i / TABLE * (hi - lo)
        if combined:
            t = ev(curves[3], t)
        rows.append(tuple(ev(curves[k], t) for k in range(min(3, len(curves)))))
    return rows, lo, hi


def check_current(ctx, node, mapping, count):
    """Warn when a curve's table is out of date: a Bézier curve passes through its points, so a
    sample far from a point means the points changed without ``mapping.update()`` (Cycles
    rebuilds the table; we must not write bpy data, so we render the old one)."""
    for c in list(mapping.curves)[:count]:
        for p in c.points:
            x, y = p.location
            try:
                off = abs(mapping.evaluate(c, x) - y)
            except (RuntimeError, ValueError):
                off = 1.0
            if off > 1e-2:
                ctx.warn(f"{node.name}: curve table out of date (call mapping.update()); Cycles differs")
                return


def mixed_curves(ctx, node, ident, count, combined):
    """Cycles' svm_node_curves on the vec3 input ``ident``: each component looks up its own
    channel (after the combined curve where ``combined``), mixed with the input by Fac."""
    value = ctx.var("vec3", ctx.inp(node, ident))
    fac = ctx.inp(node, "Fac")
    mapping = node.mapping
    check_current(ctx, node, mapping, count)
    rows, lo, hi = curves_table(mapping, count, combined)
    tbl = table_var(ctx, rows)
    rng = hi - lo
    rel = ctx.var("vec3", f"({value} - vec3({lit(lo)})) / {lit(rng if rng != 0 else 1e-30)}")
    ext = mapping.extend == "EXTRAPOLATED"
    r = table_lookup(ctx, tbl, TABLE + 1, f"{rel}.x", True, ext)
    g = table_lookup(ctx, tbl, TABLE + 1, f"{rel}.y", True, ext)
    b = table_lookup(ctx, tbl, TABLE + 1, f"{rel}.z", True, ext)
    out = ctx.var("vec3", f"vec3({r}.x, {g}.y, {b}.z)")
    return ctx.var("vec3", f"(1.0 - {fac}) * {value} + {fac} * {out}")


@handler("ShaderNodeRGBCurve")
def rgb_curves(ctx, node):
    """RGB Curves: the combined (C) curve, then each channel's, mixed with the input by Fac."""
    return {"Color": mixed_curves(ctx, node, "Color", 4, True)}


# ---- adjustments ---------------------------------------------------------------------------------

@handler("ShaderNodeHueSaturation")
def hue_saturation(ctx, node):
    i = lambda n: ctx.inp(node, n)  # noqa: E731
    return {"Color": ctx.var("vec3", f"node_color_hue_sat({i('Hue')}, {i('Saturation')}, {i('Value')}, {i('Fac')}, {i('Color')})")}


@handler("ShaderNodeBrightContrast")
def bright_contrast(ctx, node):
    i = lambda n: ctx.inp(node, n)  # noqa: E731
    return {"Color": ctx.var("vec3", f"node_color_bright_contrast({i('Color')}, {i('Bright')}, {i('Contrast')})")}


@handler("ShaderNodeInvert")
def invert(ctx, node):
    return {"Color": ctx.var("vec3", f"node_color_invert({ctx.inp(node, 'Fac')}, {ctx.inp(node, 'Color')})")}


@handler("ShaderNodeGamma")
def gamma(ctx, node):
    return {"Color": ctx.var("vec3", f"node_color_gamma({ctx.inp(node, 'Color')}, {ctx.inp(node, 'Gamma')})")}


@handler("ShaderNodeSeparateColor")
def separate_color(ctx, node):
    c = ctx.inp(node, "Color")
    mode = getattr(node, "mode", "RGB")
    if mode == "HSV":
        c = f"node_color_rgb_to_hsv({c})"
    elif mode == "HSL":
        c = f"node_color_rgb_to_hsl({c})"
    v = ctx.var("vec3", c)
    return {"Red": f"{v}.x", "Green": f"{v}.y", "Blue": f"{v}.z"}


@handler("ShaderNodeCombineColor")
def combine_color(ctx, node):
    c = f"vec3({ctx.inp(node, 'Red')}, {ctx.inp(node, 'Green')}, {ctx.inp(node, 'Blue')})"
    mode = getattr(node, "mode", "RGB")
    if mode == "HSV":
        c = f"node_color_hsv_to_rgb({c})"
    elif mode == "HSL":
        c = f"node_color_hsl_to_rgb({c})"
    return {"Color": ctx.var("vec3", c)}
