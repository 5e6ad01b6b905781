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


@handler("ShaderNodeBump")
def bump(ctx, node):
    height = ctx.var("float", ctx.inp(node, "Height"))
    dist = ctx.inp(node, "Distance")
    if node.invert:
        dist = f"(-{dist})"
    return {"Normal": ctx.var("vec3", f"node_bump({height}, {ctx.inp(node, 'Strength')}, {dist}, {_normal(ctx, node)})")}


@handler("ShaderNodeFresnel")
def fresnel(ctx, node):
    return {"Fac": ctx.var("float", f"node_fresnel({ctx.inp(node, 'IOR')}, {_normal(ctx, node)})")}


@handler("ShaderNodeLayerWeight")
def layer_weight(ctx, node):
    blend, n = ctx.inp(node, "Blend"), _normal(ctx, node)
    return {"Fresnel": ctx.var("float", f"node_layer_fresnel({blend}, {n})"),
            "Facing": ctx.var("float", f"node_layer_facing({blend}, {n})")}
