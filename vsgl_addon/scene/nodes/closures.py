"""Shader nodes → ``Bsdf`` (shaders/node_common.glsl): the Principled BSDF with every input the
BSDF model uses, Diffuse, Glossy, Metallic and Emission, and the Mix and Add Shader (their
closures' parameters blended by weight, bsdf_blend: an approximation unless both sides are the
same closure or one side reflects nothing). Emission (the Emission shader, the Principled's
Emission Color × Strength) is carried as radiance beside the closure: emissive faces become
VSGL light sources (frame/emitters.py)."""
from .registry import handler


def _normal(ctx, node, ident="Normal"):
    return ctx.inp(node, ident) if ctx.linked(node, ident) else "vec3(0.0)"


#: Principled inputs the model does not have, with the value at which they do nothing
UNMODELLED = (("Transmission Weight", 0.0), ("Subsurface Weight", 0.0), ("Sheen Weight", 0.0))


def _warn_unmodelled(ctx, node, inputs, what):
    for name, zero in inputs:
        if ctx.linked(node, name) or float(ctx.default(node, name)) > zero:
            ctx.warn(f"{what} {name.lower()} is not modelled")


@handler("ShaderNodeBsdfPrincipled")
def principled(ctx, node):
    """Every input the model has; Alpha scales the closure (Cycles mixes a Transparent BSDF in by
    1 − alpha: what the surface reflects; the raster keeps it opaque to the light)."""
    _warn_unmodelled(ctx, node, UNMODELLED + (("Diffuse Roughness", 0.0), ("Anisotropic", 0.0)), "Principled")
    i = lambda name: ctx.inp(node, name)  # noqa: E731
    expr = (f"bsdf_principled({i('Base Color')}, {i('Metallic')}, {i('Roughness')}, {i('IOR')}, "
            f"{i('Specular IOR Level')}, {i('Specular Tint')}, {i('Coat Weight')}, {i('Coat Roughness')}, "
            f"{i('Coat IOR')}, {i('Coat Tint')}, {_normal(ctx, node)})")
    b = ctx.var("Bsdf", expr)
    if _emits(ctx, node, "Emission Color", "Emission Strength"):
        # Cycles attenuates it by the sheen and coat layers above (principled.md §1.3): not modelled
        ctx.line(f"{b}.emission = max({i('Emission Color')}, vec3(0.0)) * max({i('Emission Strength')}, 0.0);")
    if ctx.linked(node, "Alpha") or float(ctx.default(node, "Alpha")) < 1.0:
        ctx.line(f"{b}.weight = clamp({i('Alpha')}, 0.0, 1.0);")
        ctx.line(f"{b}.emission *= {b}.weight;")
    return {"BSDF": b}


def _emits(ctx, node, color, strength):
    """Whether an emission's colour × strength can be non-zero (a constant zero emits nothing)."""
    def nonzero(ident):
        if ctx.linked(node, ident):
            return True
        v = ctx.default(node, ident)
        return any(c != 0.0 for c in (v[:3] if isinstance(v, tuple) else (v,)))
    return nonzero(color) and nonzero(strength)


@handler("ShaderNodeBsdfDiffuse")
def diffuse(ctx, node):
    """Lambert (Oren–Nayar roughness not modelled): a Principled BSDF without specular (IOR 1)."""
    _warn_unmodelled(ctx, node, (("Roughness", 0.0),), "Diffuse BSDF")
    return {"BSDF": ctx.var("Bsdf", _diffuse_surface(ctx.inp(node, "Color"), _normal(ctx, node)))}


def _diffuse_surface(color, normal):
    """A Lambert surface: a Principled BSDF of IOR 1 (no specular)."""
    return f"bsdf_plain({color}, 0.0, 0.5, 1.0, vec3(1.0), {normal})"


@handler("ShaderNodeBsdfGlossy", "ShaderNodeBsdfAnisotropic")
def glossy(ctx, node):
    """A GGX lobe of the node's colour: a metallic Principled with that colour as F0 and a white
    edge tint — Cycles' Glossy BSDF is that F82 conductor (its Glossy Color matches to 5e-4,
    docs/node_materials.md)."""
    _warn_unmodelled(ctx, node, (("Anisotropy", 0.0),), "Glossy BSDF")
    expr = f"bsdf_plain({ctx.inp(node, 'Color')}, 1.0, {ctx.inp(node, 'Roughness')}, 1.5, vec3(1.0), {_normal(ctx, node)})"
    return {"BSDF": ctx.var("Bsdf", expr)}


@handler("ShaderNodeBsdfMetallic")
def metallic(ctx, node):
    """F82-tint Metallic = a metallic Principled (Base Color = F0, Edge Tint = specular tint).
    The physical-conductor mode's IOR/extinction are read as their normal-incidence F0."""
    if getattr(node, "fresnel_type", "F82") == "PHYSICAL_CONDUCTOR":
        n, k = ctx.inp(node, "IOR"), ctx.inp(node, "Extinction")
        base = ctx.var("vec3", f"(({n} - 1.0) * ({n} - 1.0) + {k} * {k}) / max(({n} + 1.0) * ({n} + 1.0) + {k} * {k}, vec3(1e-6))")
        tint = "vec3(1.0)"
    else:
        base, tint = ctx.inp(node, "Base Color"), ctx.inp(node, "Edge Tint")
    expr = f"bsdf_plain({base}, 1.0, {ctx.inp(node, 'Roughness')}, 1.5, {tint}, {_normal(ctx, node)})"
    return {"BSDF": ctx.var("Bsdf", expr)}


@handler("ShaderNodeEmission")
def emission(ctx, node):
    """Reflects nothing (weight 0 in a blend); emits Color × Strength W/(m²·sr)."""
    if not _emits(ctx, node, "Color", "Strength"):
        return {"Emission": "bsdf_none()"}
    return {"Emission": ctx.var("Bsdf", f"bsdf_emission({ctx.inp(node, 'Color')}, {ctx.inp(node, 'Strength')})")}


@handler("ShaderNodeBsdfTransparent", "ShaderNodeHoldout")
def reflects_nothing(ctx, node):
    """Closures with no reflection and no emission: weight 0 in a blend."""
    return {out.identifier: "bsdf_none()" for out in node.outputs}


@handler("ShaderNodeMixShader")
def mix_shader(ctx, node):
    a, b = ctx.inp(node, "Shader"), ctx.inp(node, "Shader_001")
    return {"Shader": ctx.var("Bsdf", f"bsdf_mix({a}, {b}, {ctx.inp(node, 'Fac')})")}


@handler("ShaderNodeAddShader")
def add_shader(ctx, node):
    a, b = ctx.inp(node, "Shader"), ctx.inp(node, "Shader_001")
    return {"Shader": ctx.var("Bsdf", f"bsdf_add({a}, {b})")}


def unknown_shader(ctx, node):
    """A shader node the model has no form for (Sheen, Toon, Translucent, Glass …): a diffuse
    surface of its Color input where it has one, else nothing; the compiler warns."""
    color = ctx.inp(node, "Color") if any(s.identifier == "Color" for s in node.inputs) else None
    if color is None:
        return {}
    normal = _normal(ctx, node) if any(s.identifier == "Normal" for s in node.inputs) else "vec3(0.0)"
    expr = _diffuse_surface(color, normal)
    return {out.identifier: ctx.var("Bsdf", expr) for out in node.outputs if out.type == "SHADER"}
