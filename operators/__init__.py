"""Operators, one module per user action."""
from . import buffers, direct_pass

MODULES = (direct_pass, buffers)


def register():
    for m in MODULES:
        m.register()


def unregister():
    for m in reversed(MODULES):
        m.unregister()
