"""A frame's settings (plain data: scene properties → properties.frame_settings → here), the
quality presets and the Time Budget rule, and the frame's result."""
from __future__ import annotations

from dataclasses import dataclass, field

from ..core import shading, vsgl


@dataclass
class FrameSettings:
    rsm_resolution: int = 128
    clustering: str = "importance"
    level: int = 4
    vsgl_count: int = 64
    model: str = shading.DEFAULT_MODEL
    precision: str = "float32"
    backend: str = "numpy"
    fit_rsm: bool = True            # fit each RSM face's window to the geometry it sees; cull empty faces
    fit_camera: bool = False        # with fit_rsm, a sun's view also to the camera's receivers (views.sun_views)
    emitter_pieces: int | None = None  # pieces per side of every area emitter; None: the near-field rule
    rough_cutoff: float | None = 0.2025  # GGX α (roughness 0.45) from which receivers take the rough shortcut
    indirect: str = "vsgl"          # or "reference": brute-force VPL sum over the same RSMs
    cull_tolerance: float | None = None  # per-tile VSGL culling at error ≤ ε·L_ref (core.culling); None: off
    visibility: str = "maps"        # indirect shadows: "maps" (core/visibility.py) or "off"
    visibility_scale: int = 2       # the visibility ratio per block of scale × scale pixels
    visibility_resolution: int = 32  # cube-face side of each visibility map
    visibility_points: int = 4      # each VSGL's cluster split into this many, each seen from its own point
    visibility_maps: int = 256      # maps at most (one per visibility cluster at the default count); more share them
    chunk_pairs: int = 32768
    budget: tuple | None = None     # Time Budget quality: (ms, M pairs/s); vsgl_count from :func:`budget_vsgl_count`
    direct: bool = False            # the VSGL direct path: lights (RSM depths as shadows), world, emission
    area_samples: int = 4           # elements per side of each area piece in the direct path (frame/direct.py)
    transparent: bool = False       # Film > Transparent: no world behind geometry, alpha = coverage
    present: bool = False           # keep the composited image on the GPU (FrameResult.image; the viewport)


NO_SOURCE = ("No light or emissive surface casts VSGL indirect light: indirect passes are black "
             "(spot, point, sun and area lights and emissive materials do)")

#: Quality presets: (RSM resolution, VSGL count per light), importance clustering.
QUALITY_PRESETS = {"DRAFT": (64, 16), "STANDARD": (128, 64), "HIGH": (256, 256)}


def budget_vsgl_count(pixels, budget_ms, throughput_mpairs, lights=1):
    """VSGL count per light whose shading fits ``budget_ms`` at ``throughput_mpairs`` million
    (pixel × VSGL) pairs per second: K = budget·throughput/(pixels·lights), clamped to [2, 4096]
    and rounded down to a power of two. ``lights``: the frame's VSGL sources — lights, emissive
    patches and the world (one, whatever its suns) — each of which gets K in all (views.light_faces).
    A fixed function of the settings and the scene, never of a timing, so a static scene never
    flickers and every farm node picks the same K."""
    k = budget_ms * 1e-3 * throughput_mpairs * 1e6 / max(1, pixels * max(1, lights))
    k = int(min(max(k, 2.0), 4096.0))
    return 1 << (k.bit_length() - 1)


@dataclass
class FrameResult:
    passes: dict
    timings: dict = field(default_factory=dict)
    stats: dict = field(default_factory=dict)
    messages: list = field(default_factory=list)
    rsms: list = field(default_factory=list)
    gbuffer: shading.GBuffer | None = None
    vsgls: vsgl.VSGLSet | None = None
    image: object = None            # with FrameSettings.present: the RGBA GPUTexture of the frame
