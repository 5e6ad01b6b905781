"""Input nodes: Texture Coordinate, UV Map, Color Attribute, Attribute, Object Info, Geometry,
Value and RGB. Coordinates are Blender's: Generated in the mesh's texture space, Object and
Normal in object space, Position and the normals in world space (node_common.glsl)."""
from .compiler import lit, vec3
from .registry import handler


def _used(node, ident):
    out = node.outputs.get(ident)
    return out is not None and out.is_linked


@handler("ShaderNodeTexCoord")
def texture_coordinate(ctx, node):
    out = {"Generated": "node_generated()", "Normal": "node_normal_to_object(g_N)", "UV": ctx.uv() if _used(node, "UV") else "vec3(0.0)",
           "Object": "node_to_object(g_P)", "Reflection": "reflect(-g_I, g_N)"}
    if node.object is not None:
        # another object's space: its world → object matrix is a constant of the material
        m = node.object.matrix_world.inverted_safe()
        rows = [f"vec4({lit(m[r][0])}, {lit(m[r][1])}, {lit(m[r][2])}, {lit(m[r][3])})" for r in range(3)]
        h = ctx.var("vec4", "vec4(g_P, 1.0)")
        out["Object"] = ctx.var("vec3", f"vec3(dot({rows[0]}, {h}), dot({rows[1]}, {h}), dot({rows[2]}, {h}))")
    for name in ("Camera", "Window"):
        if _used(node, name):
            ctx.unsupported_node(node, f"{name} output")
    return out


@handler("ShaderNodeUVMap")
def uv_map(ctx, node):
    if node.from_instancer:
        ctx.unsupported_node(node, "from instancer")
    return {"UV": ctx.uv(node.uv_map)}


@handler("ShaderNodeVertexColor")
def color_attribute(ctx, node):
    c = ctx.color_attribute(node.layer_name)
    return {"Color": f"{c}.rgb", "Alpha": f"{c}.a"}


@handler("ShaderNodeAttribute")
def attribute(ctx, node):
    """A geometry attribute by name (a colour attribute, a UV map or any mesh attribute, read per
    corner as a vec4 by scene/export.py); object / instancer / view-layer attributes are not read."""
    if node.attribute_type != "GEOMETRY":
        ctx.unsupported_node(node, f"{node.attribute_type.lower()} attribute")
        return {}
    c = ctx.color_attribute("attr:" + node.attribute_name)
    return {"Color": f"{c}.rgb", "Vector": f"{c}.rgb", "Fac": f"(({c}.r + {c}.g + {c}.b) / 3.0)", "Alpha": f"{c}.a"}


@handler("ShaderNodeObjectInfo")
def object_info(ctx, node):
    mat = ctx.material
    index = float(getattr(mat, "pass_index", 0)) if mat is not None else 0.0
    return {"Location": "node_object_texel(6).xyz", "Random": "node_object_texel(6).w",
            "Color": "node_object_texel(7).rgb", "Alpha": "node_object_texel(7).a",
            "Object Index": "node_object_texel(8).w", "Material Index": lit(index)}


@handler("ShaderNodeNewGeometry")
def geometry(ctx, node):
    for name in ("Parametric", "Pointiness", "Random Per Island"):
        if _used(node, name):
            ctx.unsupported_node(node, f"{name} output")
    return {"Position": "g_P", "Normal": "g_N", "True Normal": "g_Ng", "Incoming": "g_I",
            "Backfacing": "g_back", "Tangent": "node_default_tangent()", "Pointiness": "0.5"}


@handler("ShaderNodeValue")
def value(ctx, node):
    return {"Value": lit(node.outputs[0].default_value)}


@handler("ShaderNodeRGB")
def rgb(ctx, node):
    return {"Color": vec3(node.outputs[0].default_value)}


@handler("ShaderNodeLightPath")
def light_path(ctx, node):
    """The two kinds of shading point VSGL has: the camera's (a camera ray, depth 0, Ray Length
    the distance to the eye) and a lit surface that bounces light (an RSM texel: reached by the
    receiver's diffuse or glossy ray, depth 1 — counted as a diffuse reflection ray, the bounce most
    of the light takes; its Ray Length, the distance to a receiver, is unknown: the distance to the
    light is used, and a warning says so)."""
    if node.outputs["Ray Length"].is_linked:
        ctx.warn("Light Path Ray Length on lit surfaces is the distance to the light")
    cam, rsm = "(1.0 - g_rsm)", "g_rsm"
    return {"Is Camera Ray": cam, "Is Diffuse Ray": rsm, "Is Reflection Ray": rsm, "Ray Depth": rsm,
            "Diffuse Depth": rsm, "Ray Length": "g_ray_length"}
