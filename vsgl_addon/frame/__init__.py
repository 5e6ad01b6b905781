"""One frame of VSGL, in stages (run.py reads top to bottom): settings, draw lists, light kinds and
their views, emitters, casters, the NumPy and GLSL backends, visibility, the direct path's inputs,
the oracle and the output passes."""
from .casters import occluders
from .run import frame_buffers, run_frame
from .settings import QUALITY_PRESETS, FrameResult, FrameSettings, budget_vsgl_count

__all__ = ["FrameResult", "FrameSettings", "QUALITY_PRESETS", "budget_vsgl_count", "frame_buffers", "occluders",
           "run_frame"]
