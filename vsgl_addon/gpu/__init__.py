"""GPU stages through Blender's ``gpu`` module (only usable inside ``render()`` with a GPU context)."""


def release_shaders():
    """Free every compiled kernel and raster shader (each module's ``_SHADERS`` cache) while
    Blender's GPU backend is still up: at the extension's unregister, which Blender also runs at
    exit. Kept until Python tears the modules down, they are freed after the GPU backend has gone
    (a SIGSEGV after the render was written)."""
    from . import cull, direct, generate, raster, shade, visibility
    for module in (cull, direct, generate, shade, visibility):
        module._SHADERS.clear()
    with raster._LOCK:                      # the raster's cache is shared by threads (gpu/raster.py)
        raster._SHADERS.clear()
