"""Operators, one module per user action; each module lists its classes in ``CLASSES``."""
import bpy

from . import buffers, direct_pass

CLASSES = direct_pass.CLASSES + buffers.CLASSES


def register():
    for c in CLASSES:
        bpy.utils.register_class(c)


def unregister():
    for c in reversed(CLASSES):
        bpy.utils.unregister_class(c)
