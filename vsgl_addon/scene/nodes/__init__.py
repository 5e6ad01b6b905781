"""Node trees → GLSL (compiler.py); one module of handlers per family of nodes (registry.py)."""
from . import closures, color, converter, image, inputs, procedural, vector  # noqa: F401  (registration)
from .compiler import CompiledMaterial, compile_material  # noqa: F401
