"""Node type → GLSL emitter. A handler is ``fn(ctx, node) -> {output identifier: expr}``
(compiler.Context): it reads its inputs with ``ctx.inp``, declares what it computes with
``ctx.var`` and returns one GLSL expression per output it supports (an output it leaves out is
0). Handlers are registered by ``bl_idname`` (``ShaderNodeTexNoise``) with :func:`handler`."""

HANDLERS = {}


def handler(*idnames):
    def register(fn):
        for name in idnames:
            HANDLERS[name] = fn
        return fn
    return register
