"""VSGL render engine extension: register/unregister only."""
from .vsgl_addon import registration


def register():
    registration.register()


def unregister():
    registration.unregister()
