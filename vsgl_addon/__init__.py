"""VSGL add-on internals.

Kept import-free on purpose: ``vsgl_addon.core`` must be importable without ``bpy``
(plain-pytest tests and the bench import it directly).
"""
