"""Image Texture → a sampler of the material (compiler.Context.image) and a GLSL lookup
(shaders/node_image.glsl) with the node's interpolation (Closest, Linear, Cubic = Cycles' cubic
B-spline, Smart = Cubic), extension (Repeat, Extend, Clip, Mirror) and projection (Flat; Box
with its blend, Sphere and Tube). Pixels are decoded on the CPU (scene/images.image_pixels) to
alpha-associated RGBA as Cycles stores them (scene linear; 8-bit sRGB images stay encoded and are
decoded after interpolation, as Cycles does); the Color output is unassociated when
the Alpha output is used (Cycles svm_image_texture, NODE_IMAGE_ALPHA_UNASSOCIATE)."""
from .compiler import lit
from .registry import handler

INTERPOLATION = {"Closest": 0, "Linear": 1, "Cubic": 2, "Smart": 2}
EXTENSION = {"REPEAT": 0, "EXTEND": 1, "CLIP": 2, "MIRROR": 3}


class ImageRef:
    """An image as a material samples it: decoded once per (image, colour space, alpha mode)."""

    def __init__(self, image):
        self.image = image
        cs = image.colorspace_settings.name
        self.key = (image.name, cs, image.alpha_mode, image.source)
        #: 8-bit sRGB pixels stay encoded and are decoded after interpolation (Cycles)
        self.srgb_bytes = (not image.is_float) and cs == "sRGB"
        w, h = image.size
        tiles = [t.number for t in image.tiles] if image.source == "TILED" else []
        self.signature = f"{image.name} {w}x{h} {cs} {image.alpha_mode} {image.source} {tiles}"


@handler("ShaderNodeTexImage")
def image_texture(ctx, node):
    img = node.image
    if img is None:
        # Cycles' missing-image colour (TEX_IMAGE_MISSING_*: magenta), alpha 1
        return {"Color": "vec3(1.0, 0.0, 1.0)", "Alpha": "1.0"}
    ref = ImageRef(img)
    sampler = ctx.image(ref)
    if sampler is None:
        return {"Color": "vec3(0.0)", "Alpha": "1.0"}
    if img.source == "TILED" and len(img.tiles) > 1:
        ctx.warn(f"UDIM image '{img.name}': only tile 1001 is read")
    co = ctx.inp(node, "Vector") if ctx.linked(node, "Vector") else ctx.uv()
    interp, ext = INTERPOLATION.get(node.interpolation, 1), EXTENSION.get(node.extension, 0)
    unassociate = "true" if node.outputs["Alpha"].is_linked and img.alpha_mode not in ("CHANNEL_PACKED", "NONE") else "false"
    proj = node.projection
    if proj == "BOX":
        rgba = ctx.var("vec4", f"node_image_box({sampler}, {co}, node_normal_to_object(g_N), "
                               f"{lit(node.projection_blend)}, {interp}, {ext})")
    else:
        if proj == "SPHERE":
            co = ctx.var("vec3", f"node_image_sphere_map({co})")
        elif proj == "TUBE":
            co = ctx.var("vec3", f"node_image_tube_map({co})")
        rgba = ctx.var("vec4", f"node_image_sample({sampler}, {co}.xy, {interp}, {ext})")
    srgb = "true" if ImageRef(img).srgb_bytes else "false"
    rgba = ctx.var("vec4", f"node_image_finish({rgba}, {unassociate}, {srgb})")
    return {"Color": f"{rgba}.rgb", "Alpha": f"{rgba}.a"}
