"""Normals and view-dependent factors: Normal Map (tangent, object and world space), Bump,
Fresnel and Layer Weight (shaders/node_vector.glsl). Their result is the shading normal of the
closures that read it, in the G-buffer and in every RSM face."""
from .registry import handler


def _normal(ctx, node):
    return ctx.inp(node, "Normal") if ctx.linked(node, "Normal") else "g_N"


@handler("ShaderNodeNormalMap")
def normal_map(ctx, node):
    color, strength = ctx.inp(node, "Color"), ctx.inp(node, "Strength")
    space = node.space
    if space == "TANGENT":
        n = f"node_normal_map_tangent({color}, {ctx.tangent(node.uv_map)})"
    else:
        blender = "true" if space.startswith("BLENDER") else "false"
        obj = "true" if space.endswith("OBJECT") else "false"
        n = f"node_normal_map_space({color}, {blender}, {obj})"
    return {"Normal": ctx.var("vec3", f"node_normal_map_strength({n}, {strength})")}


def _moved(ctx):
    """(GLSL type, global, its varying) a bump offset moves (node_common.glsl): the position, and
    the offsets of the UV maps and attributes the material reads (their slots are known once the
    height has been compiled at the shading point)."""
    return ([("vec3", "g_P", None)] + [("vec2", f"g_duv{i}", f"v_uv{i}") for i in range(len(ctx.needs.uv))]
            + [("vec4", f"g_dcol{i}", f"v_col{i}") for i in range(len(ctx.needs.color))])


@handler("ShaderNodeBump")
def bump(ctx, node):
    """Cycles' bump (svm_node_set_bump): the height at the shading point and at the two points
    moved by Filter Width × Cycles' differentials — two orthonormal tangents of the true normal
    (make_orthonormals) times the pixel footprint — where the Height's subgraph is emitted again,
    with the position, UVs and attributes moved; then the surface gradient of the differences."""
    fw = ctx.var("float", ctx.inp(node, "Filter Width"))
    hc = ctx.var("float", ctx.inp(node, "Height"))
    moved = _moved(ctx)
    saved = {g: ctx.var(t, g) for t, g, _ in moved}
    d = {}
    for i, which in enumerate(("x", "y")):
        d[which] = ctx.var("vec3", f"{fw} * node_bump_differential({saved['g_P']}, {i})")
        # the same step in screen derivatives, for the UVs and attributes
        c = ctx.var("vec2", f"node_bump_screen_coefficients({saved['g_P']}, {d[which]})")
        ctx.line(f"g_P = {saved['g_P']} + {d[which]};")
        for _, g, varying in moved[1:]:
            v = f"({varying} + {saved[g]})"
            ctx.line(f"{g} = {saved[g]} + {c}.x * dFdx{v} + {c}.y * dFdy{v};")
        d["h" + which] = ctx.var("float", ctx.offset_input(node, "Height", "bump" + which + node.name))
    for _, g, _ in moved:
        ctx.line(f"{g} = {saved[g]};")
    dist = ctx.inp(node, "Distance")
    if node.invert:
        dist = f"(-{dist})"
    expr = (f"node_bump({hc}, {d['hx']}, {d['hy']}, {d['x']}, {d['y']}, {ctx.inp(node, 'Strength')}, {dist}, "
            f"{_normal(ctx, node)})")
    return {"Normal": ctx.var("vec3", expr)}


@handler("ShaderNodeFresnel")
def fresnel(ctx, node):
    return {"Fac": ctx.var("float", f"node_fresnel({ctx.inp(node, 'IOR')}, {_normal(ctx, node)})")}


@handler("ShaderNodeLayerWeight")
def layer_weight(ctx, node):
    blend, n = ctx.inp(node, "Blend"), _normal(ctx, node)
    return {"Fresnel": ctx.var("float", f"node_layer_fresnel({blend}, {n})"),
            "Facing": ctx.var("float", f"node_layer_facing({blend}, {n})")}
