"""The node-material suite: one material per node type and chains of them, each on its own
plane of a node_harness grid, measured against Cycles' Diffuse Color, Glossy Color and Normal
passes of the same view (tests/blender/test_node_materials.py asserts, bench/node_materials.py
writes the table of docs/node_materials.md).

Planes are tilted by TILT about x, so the eye sees them at cos 0.82 (the glossy albedo and the
view-dependent nodes are not at their normal-incidence values). The camera's G-buffer holds, per
pixel, the compiled material's raw Principled inputs (``material``), its diffuse albedo
(``albedo``: what Cycles' Diffuse Color is) and shading normal; the Glossy Color of those inputs
is core/principled.glossy_albedo at the pixel's view cosine.
"""
import importlib
import os

import numpy as np

import bpy
import node_harness as nh

TILT = 0.6      # radians


def _image(name, w, h, fn, colorspace="sRGB", is_float=False, alpha_mode="STRAIGHT"):
    img = bpy.data.images.new(name, w, h, alpha=True, float_buffer=is_float)
    img.colorspace_settings.name = colorspace
    img.alpha_mode = alpha_mode
    y, x = np.mgrid[0:h, 0:w]
    img.pixels.foreach_set(np.asarray(fn(x / max(w - 1, 1), y / max(h - 1, 1)), np.float32).reshape(-1))
    img.pack()
    return img


def _checker(x, y):
    rng = np.random.default_rng(7)
    c = rng.uniform(0.05, 0.95, (8, 8, 3))
    return np.concatenate([c[(y * 7).round().astype(int), (x * 7).round().astype(int)],
                           np.ones(x.shape + (1,))], -1)


def _smooth(x, y):
    v = 0.5 + 0.25 * np.sin(2 * np.pi * x) * np.cos(2 * np.pi * y)
    return np.stack([v, 0.3 + 0.4 * x, 0.7 - 0.4 * y, 0.2 + 0.8 * x], -1)


def images():
    """The suite's images (made once per file)."""
    if "suite_rand" not in bpy.data.images:
        _image("suite_rand", 8, 8, _checker)
        _image("suite_smooth", 16, 16, _smooth, colorspace="Non-Color", is_float=True)
        _image("suite_bump", 4, 4, lambda x, y: np.stack([0.5 + 0.4 * np.sin(3 * x) * np.cos(2 * y)] * 3
                                                         + [1 + 0 * x], -1), colorspace="Non-Color", is_float=True)
        _image("suite_normal", 16, 16, lambda x, y: np.stack(
            [0.5 + 0.3 * np.sin(2 * np.pi * x), 0.5 + 0.2 * np.cos(2 * np.pi * y), 0.9 + 0 * x, 1 + 0 * x], -1),
            colorspace="Non-Color")
        # the same colours as a PNG on disk (not packed): Blender loads it when its pixels are read
        import tempfile
        path = os.path.join(tempfile.mkdtemp(prefix="vsgl_suite_"), "suite_rand.png")
        src = bpy.data.images["suite_rand"]
        src.filepath_raw, src.file_format = path, "PNG"
        src.save()
        bpy.data.images.load(path).name = "suite_disk"
    return {k: bpy.data.images[k] for k in ("suite_rand", "suite_smooth", "suite_normal", "suite_bump", "suite_disk")}


def _new(tree, kind, **inputs):
    n = tree.nodes.new(kind)
    for k, v in inputs.items():
        if isinstance(v, bpy.types.NodeSocket):
            tree.links.new(v, n.inputs[k])
        else:
            n.inputs[k].default_value = v
    return n


def _empty():
    """Object coordinates of this empty are positive and ≈ 0.5 across a plane (scaled 4 ×)."""
    if "SuiteSpace" not in bpy.data.objects:
        e = bpy.data.objects.new("SuiteSpace", None)
        e.location = (-8.0, -8.0, -2.0)
        e.scale = (4.0, 4.0, 4.0)
        bpy.context.scene.collection.objects.link(e)
    return bpy.data.objects["SuiteSpace"]


def _coords(tree):
    tc = tree.nodes.new("ShaderNodeTexCoord")
    tc.object = _empty()
    return tc.outputs["Object"]


def _tex(tree, image, vector=None, **props):
    t = tree.nodes.new("ShaderNodeTexImage")
    t.image = images()[image]
    for k, v in props.items():
        setattr(t, k, v)
    tree.links.new(vector if vector is not None else _coords(tree), t.inputs["Vector"])
    return t


def _principled(tree, **inputs):
    return _new(tree, "ShaderNodeBsdfPrincipled", **inputs)


def _group_node(tree, name, socket_in, socket_out, body):
    """A group node in ``tree`` of the node group ``name`` (made once per file: one input and one
    output socket, (name, NodeSocket type) each; ``body(group, group_input, group_output)`` links
    them)."""
    g = bpy.data.node_groups.get(name)
    if g is None:
        g = bpy.data.node_groups.new(name, "ShaderNodeTree")
        g.interface.new_socket(socket_in[0], in_out="INPUT", socket_type=socket_in[1])
        g.interface.new_socket(socket_out[0], in_out="OUTPUT", socket_type=socket_out[1])
        body(g, g.nodes.new("NodeGroupInput"), g.nodes.new("NodeGroupOutput"))
    node = tree.nodes.new("ShaderNodeGroup")
    node.node_tree = g
    return node


def _group(tree):
    """A node group around a Principled BSDF, its Base Color a group input."""
    def body(g, gi, go):
        b = _principled(g, Roughness=0.35, Metallic=0.2)
        rr = g.nodes.new("NodeReroute")
        g.links.new(gi.outputs["Color"], rr.inputs[0])
        g.links.new(rr.outputs[0], b.inputs["Base Color"])
        g.links.new(b.outputs["BSDF"], go.inputs["Shader"])
    node = _group_node(tree, "SuiteGroup", ("Color", "NodeSocketColor"), ("Shader", "NodeSocketShader"), body)
    rgb = tree.nodes.new("ShaderNodeRGB")
    rgb.outputs[0].default_value = (0.2, 0.5, 0.7, 1.0)
    tree.links.new(rgb.outputs[0], node.inputs["Color"])
    return node.outputs["Shader"]


def _muted(tree):
    """A muted Hue/Saturation between an image and the base colour passes the image through."""
    t = _tex(tree, "suite_rand")
    hs = _new(tree, "ShaderNodeHueSaturation", Color=t.outputs["Color"], Hue=0.2)
    hs.mute = True
    return _principled(tree, **{"Base Color": hs.outputs["Color"], "Roughness": 0.5}).outputs["BSDF"]


def _bump(tree):
    # a height of 4 px a texel, smooth (cubic)
    t = _tex(tree, "suite_bump", tree.nodes.new("ShaderNodeTexCoord").outputs["UV"], interpolation="Cubic",
             extension="EXTEND")
    b = _new(tree, "ShaderNodeBump", Height=t.outputs["Color"], Distance=0.3, Strength=1.0)
    return _principled(tree, **{"Base Color": (0.6, 0.6, 0.6, 1), "Normal": b.outputs["Normal"]}).outputs["BSDF"]


def _bump_noise(tree):
    """Bump of a Noise whose features are 1–3 pixels wide (Cycles differentiates over 1/10 px, so
    a pixel-quad derivative would be far off here)."""
    noise = _texture("ShaderNodeTexNoise", scale=3.0, Scale=6.0, Detail=3.0)(tree)
    b = _new(tree, "ShaderNodeBump", Height=noise, Distance=0.05, Strength=0.8)
    return _principled(tree, **{"Base Color": (0.6, 0.6, 0.6, 1), "Normal": b.outputs["Normal"]}).outputs["BSDF"]


def _bump_group(tree):
    """A node group whose Bump reads its Height from a Group Input: at the bump's offsets the
    caller's value is evaluated again, in the caller's frame."""
    def body(g, gi, go):
        b = _new(g, "ShaderNodeBump", Height=gi.outputs["Height"], Distance=0.3, Strength=1.0)
        g.links.new(b.outputs["Normal"], go.inputs["Normal"])
    node = _group_node(tree, "SuiteBump", ("Height", "NodeSocketFloat"), ("Normal", "NodeSocketVector"), body)
    t = _tex(tree, "suite_bump", tree.nodes.new("ShaderNodeTexCoord").outputs["UV"], interpolation="Cubic",
             extension="EXTEND")
    tree.links.new(t.outputs["Color"], node.inputs["Height"])
    return _principled(tree, **{"Base Color": (0.6, 0.6, 0.6, 1), "Normal": node.outputs["Normal"]}).outputs["BSDF"]


def _normal_map(space):
    def build(tree):
        t = _tex(tree, "suite_normal", tree.nodes.new("ShaderNodeTexCoord").outputs["UV"])
        nm = _new(tree, "ShaderNodeNormalMap", Color=t.outputs["Color"], Strength=0.8)
        nm.space = space
        return _principled(tree, **{"Base Color": (0.5, 0.4, 0.3, 1), "Normal": nm.outputs["Normal"]}).outputs["BSDF"]
    return build


def _mix(kind_a, kind_b, fac):
    def build(tree):
        a = _new(tree, "ShaderNodeBsdfDiffuse", Color=(0.8, 0.2, 0.1, 1)) if kind_a == "diffuse" else \
            _principled(tree, **{"Base Color": (0.2, 0.3, 0.8, 1), "Roughness": 0.3})
        b = {"principled": lambda: _principled(tree, **{"Base Color": (0.9, 0.8, 0.2, 1), "Roughness": 0.2, "Metallic": 1.0}),
             "emission": lambda: _new(tree, "ShaderNodeEmission", Color=(1, 1, 1, 1)),
             "diffuse": lambda: _new(tree, "ShaderNodeBsdfDiffuse", Color=(0.1, 0.2, 0.7, 1))}[kind_b]()
        if fac is None:
            return _new(tree, "ShaderNodeAddShader", Shader=a.outputs[0], Shader_001=b.outputs[0]).outputs[0]
        m = tree.nodes.new("ShaderNodeMixShader")
        m.inputs["Fac"].default_value = fac
        tree.links.new(a.outputs[0], m.inputs[1])
        tree.links.new(b.outputs[0], m.inputs[2])
        return m.outputs[0]
    return build


#: shader cells: (name, builder of the Surface socket, the approximation it measures or None)
SHADERS = [
    ("Principled", lambda t: _principled(t, **{"Base Color": (0.8, 0.3, 0.2, 1), "Roughness": 0.4}).outputs[0], None),
    ("Principled metal+coat+tint", lambda t: _principled(t, **{
        "Base Color": (0.9, 0.6, 0.3, 1), "Metallic": 0.7, "Roughness": 0.3, "Coat Weight": 0.5,
        "Specular Tint": (1.0, 0.8, 0.7, 1), "Specular IOR Level": 0.7}).outputs[0], None),
    ("Principled textured", lambda t: _principled(t, **{
        "Base Color": _tex(t, "suite_rand").outputs["Color"],
        "Roughness": _tex(t, "suite_smooth", interpolation="Linear").outputs["Alpha"]}).outputs[0], None),
    ("Diffuse BSDF", lambda t: _new(t, "ShaderNodeBsdfDiffuse", Color=(0.2, 0.6, 0.3, 1)).outputs[0], None),
    ("Glossy BSDF", lambda t: _new(t, "ShaderNodeBsdfGlossy", Color=(0.9, 0.8, 0.5, 1), Roughness=0.3).outputs[0], None),
    ("Metallic BSDF (F82)", lambda t: _new(t, "ShaderNodeBsdfMetallic", **{
        "Base Color": (0.9, 0.6, 0.3, 1), "Edge Tint": (1.0, 0.9, 0.8, 1), "Roughness": 0.3}).outputs[0], None),
    ("Mix Shader diffuse+metal 0.3", _mix("diffuse", "principled", 0.3), "two base colours in one BSDF"),
    ("Add Shader diffuse+diffuse", _mix("diffuse", "diffuse", None), None),
    ("Mix Shader principled+emission 0.4", _mix("principled", "emission", 0.4), None),
    ("Node group + reroute", _group, None),
    ("Muted node", _muted, None),
    ("Bump (image height)", _bump, None),
    ("Bump (noise, pixel-scale detail)", _bump_noise, None),
    ("Bump in a group (height from its input)", _bump_group, None),
    ("Normal Map tangent", _normal_map("TANGENT"), None),
    ("Normal Map object", _normal_map("OBJECT"), None),
    ("Normal Map world", _normal_map("WORLD"), None),
]


def _value(kind, **kw):
    def build(tree):
        return kind(tree, **kw)
    return build


def _tc(out):
    return lambda t: t.nodes.new("ShaderNodeTexCoord").outputs[out]


def _geometry(out):
    return lambda t: t.nodes.new("ShaderNodeNewGeometry").outputs[out]


def _rgb(t):
    n = t.nodes.new("ShaderNodeRGB")
    n.outputs[0].default_value = (0.1, 0.5, 0.9, 1.0)
    return n.outputs[0]


def _object_info(out):
    return lambda t: t.nodes.new("ShaderNodeObjectInfo").outputs[out]


def _vertex_color(t):
    n = t.nodes.new("ShaderNodeVertexColor")
    n.layer_name = "Col"
    return n.outputs["Color"]


def _attribute(t):
    n = t.nodes.new("ShaderNodeAttribute")
    n.attribute_name = "height"
    return n.outputs["Fac"]


def _fresnel(t):
    return _new(t, "ShaderNodeFresnel", IOR=1.45).outputs["Fac"]


def _layer(out):
    return lambda t: _new(t, "ShaderNodeLayerWeight", Blend=0.3).outputs[out]


def _image_cell(image="suite_rand", out="Color", per_cell=False, **props):
    """An image on Object coordinates; ``per_cell``: of an empty centred on the cell, so its
    coordinates run from −0.3 to 1.3 across the plane (the extension modes' both sides)."""
    def build(t):
        if not per_cell:
            return _tex(t, image, **props).outputs[out]
        tc = t.nodes.new("ShaderNodeTexCoord")
        tc.name = "PerCell"
        return _tex(t, image, tc.outputs["Object"], **props).outputs[out]
    return build


def _by_id(sockets, identifier):
    return next(x for x in sockets if x.identifier == identifier)


def _obj(t, scale=1.0):
    """Object coordinates of the suite's empty, times ``scale`` (a Vector Math Scale)."""
    vm = t.nodes.new("ShaderNodeVectorMath")
    vm.operation = "SCALE"
    t.links.new(_coords(t), vm.inputs[0])
    _by_id(vm.inputs, "Scale").default_value = scale
    return vm.outputs["Vector"]


def _texture(kind, out="Fac", scale=1.0, **props):
    def build(t):
        n = t.nodes.new(kind)
        for k, v in props.items():
            if k in n.inputs:
                n.inputs[k].default_value = v
            else:
                setattr(n, k, v)
        t.links.new(_obj(t, scale), n.inputs["Vector"])
        return n.outputs[out]
    return build


def _mapped_image(t):
    """Mapping (scale, rotation, location) → Image Texture: the chain of most image materials."""
    mp = _new(t, "ShaderNodeMapping", Vector=t.nodes.new("ShaderNodeTexCoord").outputs["UV"],
              Location=(0.1, 0.2, 0.0), Rotation=(0.0, 0.0, 0.4), Scale=(1.5, 1.2, 1.0))
    return _tex(t, "suite_rand", mp.outputs["Vector"], interpolation="Linear")


def _wood(t):
    """Mapping → image × ColorRamp(Noise) (Mix Multiply) → Hue/Saturation: a wood floor."""
    img = _mapped_image(t)
    noise = _texture("ShaderNodeTexNoise", scale=3.0, Scale=2.0, Detail=4.0)(t)
    ramp = t.nodes.new("ShaderNodeValToRGB")
    t.links.new(noise, ramp.inputs["Fac"])
    ramp.color_ramp.elements[0].color = (0.5, 0.5, 0.5, 1)
    mix = t.nodes.new("ShaderNodeMix")
    mix.data_type, mix.blend_type = "RGBA", "MULTIPLY"
    _by_id(mix.inputs, "Factor_Float").default_value = 0.8
    t.links.new(img.outputs["Color"], _by_id(mix.inputs, "A_Color"))
    t.links.new(ramp.outputs["Color"], _by_id(mix.inputs, "B_Color"))
    return _new(t, "ShaderNodeHueSaturation", Color=_by_id(mix.outputs, "Result_Color"), Saturation=1.3,
                Hue=0.52).outputs["Color"]


def _color_op(kind, **inputs):
    def build(t):
        n = _new(t, kind, **inputs)
        t.links.new(_mapped_image(t).outputs["Color"], n.inputs["Color"])
        return n.outputs[0]
    return build


def _math(op, b=0.5, out="Value"):
    def build(t):
        sep = _new(t, "ShaderNodeSeparateXYZ", Vector=t.nodes.new("ShaderNodeTexCoord").outputs["Generated"])
        m = t.nodes.new("ShaderNodeMath")
        m.operation = op
        t.links.new(sep.outputs["X"], m.inputs[0])
        m.inputs[1].default_value = b
        return m.outputs[out]
    return build


def _map_range(t):
    sep = _new(t, "ShaderNodeSeparateXYZ", Vector=t.nodes.new("ShaderNodeTexCoord").outputs["Generated"])
    mr = _new(t, "ShaderNodeMapRange", Value=sep.outputs["Y"], **{"From Min": 0.2, "From Max": 0.8,
                                                                   "To Min": 0.1, "To Max": 0.9})
    mr.interpolation_type = "SMOOTHSTEP"
    return mr.outputs["Result"]


def _combine(t):
    sep = _new(t, "ShaderNodeSeparateXYZ", Vector=t.nodes.new("ShaderNodeTexCoord").outputs["UV"])
    return _new(t, "ShaderNodeCombineXYZ", X=sep.outputs["Y"], Y=0.3, Z=sep.outputs["X"]).outputs["Vector"]


def _rgb_curves(t):
    n = t.nodes.new("ShaderNodeRGBCurve")
    pts = n.mapping.curves[3].points
    pts[0].location, pts[1].location = (0.0, 0.1), (1.0, 0.8)
    pts.new(0.5, 0.7)
    n.mapping.update()
    t.links.new(_mapped_image(t).outputs["Color"], n.inputs["Color"])
    return n.outputs["Color"]


#: value cells: (name, builder of the socket shown as a Diffuse colour)
VALUES = [
    ("RGB", _rgb), ("Texture Coordinate UV", _tc("UV")), ("Texture Coordinate Generated", _tc("Generated")),
    ("Texture Coordinate Object (from an empty)", lambda t: _coords(t)),
    ("Texture Coordinate Normal", _tc("Normal")), ("Geometry Normal", _geometry("Normal")),
    ("Geometry Incoming", _geometry("Incoming")), ("Object Info Color", _object_info("Color")),
    ("Object Info Random", _object_info("Random")), ("Color Attribute", _vertex_color),
    ("Attribute (float)", _attribute), ("Fresnel", _fresnel), ("Layer Weight Facing", _layer("Facing")),
    ("Layer Weight Fresnel", _layer("Fresnel")),
    ("Image Linear Repeat sRGB", _image_cell()), ("Image Closest", _image_cell(interpolation="Closest")),
    ("Image Cubic", _image_cell(interpolation="Cubic")), ("Image Extend", _image_cell(extension="EXTEND", per_cell=True)),
    ("Image Clip", _image_cell(extension="CLIP", per_cell=True)),
    ("Image Mirror", _image_cell(extension="MIRROR", per_cell=True)),
    ("Image float Non-Color", _image_cell("suite_smooth")), ("Image Alpha", _image_cell("suite_smooth", "Alpha")),
    ("Image Box projection", lambda t: _tex(t, "suite_rand", projection="BOX").outputs["Color"]),
    ("Image on disk (PNG, not packed)", _image_cell("suite_disk")),
    ("Noise (3D fBM, detail 4)", _texture("ShaderNodeTexNoise", scale=3.0, Scale=2.0, Detail=4.0)),
    ("Noise colour", _texture("ShaderNodeTexNoise", "Color", scale=3.0, Scale=2.0, Detail=2.0)),
    ("Voronoi F1 distance", _texture("ShaderNodeTexVoronoi", "Distance", scale=3.0, Scale=3.0)),
    ("Wave bands", _texture("ShaderNodeTexWave", "Fac", scale=3.0, Scale=1.5)),
    ("Checker", _texture("ShaderNodeTexChecker", "Fac", scale=3.0, Scale=4.13)),
    ("Brick", _texture("ShaderNodeTexBrick", "Color", scale=3.0, Scale=2.13)),
    ("Gradient (spherical)", _texture("ShaderNodeTexGradient", "Fac", scale=0.5, gradient_type="SPHERICAL")),
    ("Magic (depth 2)", _texture("ShaderNodeTexMagic", "Color", scale=3.0, Scale=1.0)),
    ("Mapping → Image", lambda t: _mapped_image(t).outputs["Color"]),
    ("Wood chain (Mapping, Image, Noise, ColorRamp, Mix Multiply, Hue/Saturation)", _wood),
    ("Invert", _color_op("ShaderNodeInvert", Fac=0.7)),
    ("Gamma", _color_op("ShaderNodeGamma", Gamma=1.8)),
    ("Brightness/Contrast", _color_op("ShaderNodeBrightContrast", Bright=0.1, Contrast=0.3)),
    ("RGB Curves", _rgb_curves),
    ("Math (power)", _math("POWER", 2.2)), ("Math (sine)", _math("SINE", 0.0)),
    ("Map Range (smoothstep)", _map_range), ("Separate/Combine XYZ", _combine),
    ("Blackbody 4000 K", lambda t: _new(t, "ShaderNodeBlackbody", Temperature=4000.0).outputs["Color"]),
]


def _decorate(obs):
    """Per-object data the value cells read: tilt, object colour, a colour and a float attribute."""
    rng = np.random.default_rng(3)
    for ob in obs:
        ob.rotation_euler = (TILT, 0.0, 0.0)
        ob.color = (0.3, 0.7, 0.2, 1.0)
        me = ob.data
        col = me.color_attributes.new("Col", "FLOAT_COLOR", "POINT")
        col.data.foreach_set("color", rng.uniform(0.1, 0.9, (len(me.vertices), 4)).astype(np.float32).reshape(-1))
        h = me.attributes.new("height", "FLOAT", "POINT")
        h.data.foreach_set("value", np.array([0.2 + 0.3 * (v.co.x + 1) for v in me.vertices], np.float32))
        mat = me.materials[0] if me.materials else None
        tc = mat.node_tree.nodes.get("PerCell") if mat is not None else None
        if tc is not None:
            e = bpy.data.objects.new(f"Space{ob.name}", None)
            e.parent = ob                      # in the plane's own frame: −1..1 ↦ −0.3..1.3
            e.location = (-1.0 + 0.3 * 2.0 / 1.6, -1.0 + 0.3 * 2.0 / 1.6, 0.0)
            e.scale = (2.0 / 1.6,) * 3
            ob.users_collection[0].objects.link(e)
            tc.object = e


def build(kind):
    """A fresh file with the suite's grid of ``kind`` ("shaders" or "values")."""
    builds = [b for _, b, *_ in (SHADERS if kind == "shaders" else VALUES)]
    scene = (nh.shader_scene if kind == "shaders" else nh.node_scene)(builds, subdivide=2)
    _decorate([o for o in scene.collection.objects if o.name.startswith("Cell")])
    return scene


def measure(kind, tmp_path):
    """Per cell: (name, errors dict) — max and mean abs error of the diffuse albedo against Diffuse
    Color, of the glossy albedo against Glossy Color (shaders), the normal's angle in degrees
    against Normal (shaders), and the raw value against Diffuse Color (values); over the pixels
    both renderers cover, 2 px in from each cell's edge (the planes' silhouettes)."""
    p = importlib.import_module("bl_ext.user_default.vsgl.vsgl_addon.core.principled")
    scene = build(kind)
    cyc = nh.cycles_passes(scene, tmp_path)
    _, g = nh.vsgl_gbuffer(scene, tmp_path)
    mu = np.clip(np.sum(g.normal * g.view, -1), 0.0, 1.0)
    gloss = np.zeros_like(g.albedo)
    v = g.valid
    if v.any():
        gloss[v] = p.glossy_albedo(g.material.take(np.flatnonzero(v)), mu[v])
    ours = {"albedo": g.albedo, "gloss": gloss, "normal": g.normal,
            "value": np.where(v[:, None], np.maximum(g.material.base, 0.0), 0.0)}
    covered = v & (np.linalg.norm(cyc["Normal"], axis=-1) > 0.5)
    names = [c[0] for c in (SHADERS if kind == "shaders" else VALUES)]
    split = {k: nh.cells(a, scene) for k, a in {**ours, **cyc, "covered": covered[:, None]}.items()}
    inner = np.zeros((nh.CELL, nh.CELL), bool)
    inner[2:-2, 2:-2] = True
    inner = inner.reshape(-1)
    out = []
    for i, name in enumerate(names):
        m = split["covered"][i][:, 0] & inner
        err = {"pixels": int(m.sum())}

        def stats(a, b):
            d = np.abs(a[m] - b[m])
            return float(d.max()) if d.size else 0.0, float(d.mean()) if d.size else 0.0
        if kind == "shaders":
            err["albedo"] = stats(split["albedo"][i], split["DiffCol"][i])
            err["gloss"] = stats(split["gloss"][i], split["GlossCol"][i])
            a, b = split["normal"][i][m], split["Normal"][i][m]
            b = b / np.maximum(np.linalg.norm(b, axis=-1, keepdims=True), 1e-12)
            ang = np.degrees(np.arccos(np.clip(np.sum(a * b, -1), -1, 1)))
            err["normal"] = (float(ang.max()), float(ang.mean())) if ang.size else (0.0, 0.0)
        else:
            err["value"] = stats(split["value"][i], split["DiffCol"][i])
            d = np.abs(split["value"][i][m] - split["DiffCol"][i][m]).max(-1)
            err["over_1e-3"] = float(np.mean(d > 1e-3)) if d.size else 0.0
        out.append((name, err))
    return out
