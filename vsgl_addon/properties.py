"""Settings stored in the .blend: per scene (``scene.vsgl``) and per light (``light.vsgl``)."""
from __future__ import annotations

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, PointerProperty

from .core.shading import DEFAULT_MODEL

MODEL_ITEMS = [
    ("planar", "Planar VSGLs", "ASG × SG of the paper, but a flat diffuse cluster lights glossy surfaces "
     "as the rectangle it covers: continuous reflections of walls, down to their foot"),
    ("pg2015", "ASG × SG (paper)", "PG2015: anisotropic reflection lobe at the first bounce, SG light"),
    ("sg2024", "NDF filtering (2024)", "Tokuyoshi et al. 2024 NDF-filtered SG lighting with Smith masking"),
    ("sg", "SG × SG", "Isotropic reflection SG: cheapest, wrong at grazing angles"),
    ("asg-asg", "ASG × ASG", "Two ASGs: the most expensive"),
]
CLUSTER_ITEMS = [
    ("importance", "Importance", "Power-balanced clusters (deterministic, MFIS-style)"),
    ("tiles", "Uniform tiles", "2·(N/2^L)² VSGLs from mip level L of the RSM"),
    ("two", "Two VSGLs", "One diffuse and one glossy VSGL for the whole RSM"),
]


class VSGLSceneSettings(bpy.types.PropertyGroup):
    quality: EnumProperty(name="Quality", items=[
        ("CUSTOM", "Custom", "RSM resolution, clustering and VSGL count as set below"),
        ("DRAFT", "Draft", "RSM 64², 16 importance VSGLs per light"),
        ("STANDARD", "Standard", "RSM 128², 64 importance VSGLs per light"),
        ("HIGH", "High", "RSM 256², 256 importance VSGLs per light"),
        ("BUDGET", "Time Budget", "As many VSGLs as the shading time budget allows at the stated throughput"),
    ], default="CUSTOM")
    time_budget_ms: FloatProperty(name="Budget (ms)", default=100.0, min=1.0,
                                  description="Shading time budget per frame")
    throughput: FloatProperty(name="Throughput (M pairs/s)", default=100.0, min=0.1,
                              description="Pixel × VSGL pairs per second of this machine's backend: a "
                                          "render's pixels × VSGLs over its shading time (both printed "
                                          "with its timings); fixed, so K never flickers")
    rsm_resolution: IntProperty(name="RSM Resolution", default=128, min=8, max=2048,
                                description="Texels per side of each light's reflective shadow map")
    clustering: EnumProperty(name="Clustering", items=CLUSTER_ITEMS, default="importance")
    vsgl_count: IntProperty(name="VSGL Count", default=64, min=2, max=16384,
                            description="VSGLs per light for importance clustering")
    level: IntProperty(name="Tile Level", default=4, min=0, max=11,
                       description="Mip level L of the uniform tiles (tile = 2^L texels)")
    model: EnumProperty(name="Receiver Model", items=MODEL_ITEMS, default=DEFAULT_MODEL)
    precision: EnumProperty(name="Precision", items=[("float32", "Float32", ""), ("float64", "Float64", "")],
                            default="float32")
    backend: EnumProperty(name="Backend", items=[
        ("AUTO", "Auto", "GLSL on the GPU when it works, NumPy otherwise (the render reports why)"),
        ("GLSL", "GLSL (GPU)", "VSGL generation and shading in compute shaders (float32)"),
        ("NUMPY", "NumPy", "Reference backend on the CPU, always available (float32 or float64)"),
    ], default="AUTO")
    fit_rsm: BoolProperty(name="Fit RSM to Lit Geometry", default=True,
                          description="Fit each RSM face to the geometry it sees and skip faces that see none")
    # off by default: in a sunlit closed room the finer clusters straddle the walls' corners and
    # leak more (bench/light_views.py: 1.80 → 2.85 of the ray-cast bounce with shadows on)
    fit_sun_to_camera: BoolProperty(name="Fit Sun to Camera", default=False,
                                    description="Experimental: give a sun's reflective shadow map a second "
                                                "view fitted to where its bounce reaches what the camera "
                                                "sees (the whole scene stays behind it, nothing is cut)")
    world_bounce: BoolProperty(name="World Bounce", default=True,
                               description="The world (a constant colour or an equirectangular HDRI) "
                                           "lights the scene's bounce as a few suns sampled from it")
    world_samples: IntProperty(name="World Suns", default=8, min=1, max=64,
                               description="Suns the world is cut into (cells of equal power); they "
                                           "share one light's VSGL budget")
    emitter_pieces: IntProperty(name="Emitter Pieces", default=0, min=0, max=8,
                                description="Pieces per side each area light and emissive patch is cut "
                                            "into (0: automatic — one for an ordinary area light, more "
                                            "for a narrow Spread lighting surfaces close to it)")
    # default 0.45 by measurement: the ASG × SG product loses 8–25 % of a lobe as wide as
    # r ≥ 0.7 (bench/diffuse_emission.py --rough) and is 15 % high / 20 % low at r = 0.5 on the
    # material sweep's floor (30–60° / 10° elevation), where the BRDF at the light's axis is
    # within 4 % of Cycles (docs/benchmarks.md, material response)
    rough_shortcut: FloatProperty(name="Rough Shortcut From Roughness", default=0.45, min=0.0, max=1.0,
                                  description="Receivers at least this rough take the BRDF at the light "
                                              "lobe's axis instead of the lobe product (1 = off)")
    tile_culling: BoolProperty(name="Tile Culling", default=True,
                               description="Skip, per 16×16 pixel tile, the VSGLs whose bounded "
                                           "contribution is negligible (error bound below); frames "
                                           "where it would still shade over 70 % of the pairs shade all")
    cull_tolerance: FloatProperty(name="Cull Tolerance", default=0.01, min=0.0, max=1.0, precision=4,
                                  description="Largest error tile culling may add at any pixel, as a "
                                              "fraction of the frame's mean indirect radiance")
    indirect_shadows: BoolProperty(name="Indirect Shadows", default=True,
                                   description="Bounce light stops at walls and casts shadows: cube "
                                               "distance maps seen from points of each VSGL's cluster")
    # the identifiers are older than the labels: shadow_resolution is the maps' size
    # (visibility_resolution), shadow_scale the image resolution of the shadows (visibility_scale);
    # kept, as saved files store them
    shadow_resolution: IntProperty(name="Shadow Map Size", default=32, min=8, max=256,
                                   description="Texels per side of each of a visibility map's six cube "
                                               "faces. All maps share one 16384² atlas: where Shadow Maps "
                                               "of this size do not fit, fewer maps are shared by more VSGLs")
    # 4 by measurement (docs/visibility.md, bench/vis_kernel.py): a VSGL's shadows seen from one
    # point leak through a door or over-shadow an open court; from 4 points of its cluster the
    # shadowed/unshadowed energy of every standard shot but washitsu is within 5 % of the ray-cast
    # brute force's (2 points: Veach Ajar 9 % short)
    shadow_points: IntProperty(name="Shadow Points", default=4, min=1, max=16,
                               description="Points of each VSGL's cluster its indirect shadows are seen "
                                           "from (its cluster split this many times, a visibility map each)")
    # 256: at the default count each visibility cluster of a light has its own map; shared maps
    # (k-means seeded by the most powerful) regroup as a light turns — sponza_sun_moving's
    # per-frame change 0.51 with 32 maps, 0.20 with 64 (one per VSGL, docs/real_scenes.md)
    shadow_maps: IntProperty(name="Shadow Maps", default=256, min=1, max=4096,
                             description="Visibility maps at most; more shadow points share them (nearest "
                                         "centres, power-weighted); each map costs six draws of the scene")
    shadow_scale: EnumProperty(name="Shadow Resolution", description="Image resolution the indirect "
                               "shadows are evaluated at (the maps' own is Shadow Map Size)", items=[
        ("1", "Full", "Visibility at every pixel"),
        ("2", "Half", "Per 2×2 block, upsampled along depth and normals"),
        ("4", "Quarter", "Per 4×4 block, upsampled along depth and normals"),
    ], default="2")
    indirect: EnumProperty(name="Indirect", items=[
        ("VSGL", "VSGLs", "The VSGL approximation"),
        ("REFERENCE", "Brute-force VPLs", "Reference: every RSM texel as a VPL (same RSM, slow)"),
    ], default="VSGL")
    direct_source: EnumProperty(name="Direct Light", items=[
        ("EEVEE", "EEVEE twin scene", "Composite over EEVEE's direct lighting (set up with the operator; "
         "until then VSGL draws the direct light itself)"),
        ("VSGL", "VSGL", "VSGL draws the direct light itself: lights shadowed by their RSM depths, the world "
         "as ambient light and background, emission (fast; what the Rendered viewport shows)"),
        ("NONE", "None", "Output the indirect term only"),
    ], default="EEVEE")
    viewport_quality: EnumProperty(name="Viewport Quality", items=[
        ("DRAFT", "Draft", "RSM 64², 16 importance VSGLs per light"),
        ("STANDARD", "Standard", "RSM 128², 64 importance VSGLs per light"),
        ("HIGH", "High", "RSM 256², 256 importance VSGLs per light"),
        ("RENDER", "As Render", "The render settings above"),
    ], default="STANDARD", description="The Rendered viewport's refined image")
    viewport_coarse: EnumProperty(name="First Image", items=[
        ("1", "Full", "No coarse image: every change renders the refined image at once"),
        ("2", "Half", "Right after a change, half the resolution, a quarter of the VSGLs, no indirect "
         "shadows; refined while idle"),
        ("4", "Quarter", "Right after a change, a quarter of the resolution, a quarter of the VSGLs, no "
         "indirect shadows; refined while idle"),
    ], default="2", description="The Rendered viewport's first image after a change")
    area_samples: IntProperty(name="Area Light Samples", default=4, min=1, max=16,
                              description="Elements per side each area light piece is cut into for its "
                                          "direct light (VSGL direct path)")


class VSGLLightSettings(bpy.types.PropertyGroup):
    cast_indirect: BoolProperty(name="Casts VSGL Indirect", default=True,
                                description="Build an RSM and VSGLs for this light. Off, VSGL leaves the "
                                            "light out altogether: no bounce light from it, and no direct "
                                            "light in VSGL's own direct path either (an EEVEE twin still "
                                            "lights with it)")


CLASSES = (VSGLSceneSettings, VSGLLightSettings)


def register():
    for c in CLASSES:
        bpy.utils.register_class(c)
    bpy.types.Scene.vsgl = PointerProperty(type=VSGLSceneSettings)
    bpy.types.Light.vsgl = PointerProperty(type=VSGLLightSettings)


def unregister():
    del bpy.types.Light.vsgl
    del bpy.types.Scene.vsgl
    for c in reversed(CLASSES):
        bpy.utils.unregister_class(c)


def world_samples(scene):
    """Suns the world is exported as (scene/world.py): 0 with World Bounce off."""
    s = scene.vsgl
    return s.world_samples if s.world_bounce else 0


def frame_settings(scene, quality=None):
    """Scene properties → :class:`frame.FrameSettings` (quality presets resolved here);
    ``quality``: a preset instead of the scene's (the viewport's)."""
    from .frame import QUALITY_PRESETS, FrameSettings
    s = scene.vsgl
    rsm, clustering, count, budget = s.rsm_resolution, s.clustering, s.vsgl_count, None
    quality = s.quality if quality in (None, "RENDER") else quality
    if quality in QUALITY_PRESETS:
        (rsm, count), clustering = QUALITY_PRESETS[quality], "importance"
    elif quality == "BUDGET":     # the count follows from the frame's pixels and sources (frame/run.py)
        budget, clustering = (s.time_budget_ms, s.throughput), "importance"
    return FrameSettings(rsm_resolution=rsm, clustering=clustering, level=s.level, budget=budget,
                         vsgl_count=count, model=s.model, precision=s.precision,
                         backend=s.backend, indirect=s.indirect.lower(), fit_rsm=s.fit_rsm,
                         fit_camera=s.fit_sun_to_camera,
                         emitter_pieces=s.emitter_pieces or None,
                         rough_cutoff=None if s.rough_shortcut >= 1.0 else s.rough_shortcut ** 2,
                         cull_tolerance=s.cull_tolerance if s.tile_culling else None,
                         visibility="maps" if s.indirect_shadows else "off",
                         visibility_resolution=s.shadow_resolution, visibility_maps=s.shadow_maps,
                         visibility_points=s.shadow_points,
                         visibility_scale=int(s.shadow_scale), direct=s.direct_source == "VSGL",
                         area_samples=s.area_samples, transparent=scene.render.film_transparent)
