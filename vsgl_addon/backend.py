"""Choice of the VSGL backend for a frame (scene setting ``AUTO``/``GLSL``/``NUMPY``)."""
from __future__ import annotations


def resolve(requested, precision, model):
    """Return ``(backend, message)``: ``glsl`` or ``numpy``, and why numpy was used, if it was.

    Must be called inside ``render()`` (the GPU context). GLSL is float32 only; float64 always
    runs on numpy. A GLSL failure to compile on this GPU falls back to numpy with the reason.
    """
    if requested == "NUMPY":
        return "numpy", None
    if precision == "float64":
        return "numpy", "Float64 precision runs on the NumPy backend (GLSL is float32)"
    try:
        from .gpu import generate, shade
        shade._shader(model)
        generate._vpl_shader(False)
        generate._moments_shader()
    except Exception as exc:  # no context, no compute shaders, or a driver that rejects the GLSL
        return "numpy", f"GLSL backend unavailable ({type(exc).__name__}: {exc}); using NumPy"
    return "glsl", None
