"""Converter and colour nodes (scene/nodes/converter.py, color.py, shaders/node_color.glsl)
against Cycles: one grid render whose cells each show up to three node results (one per colour
channel, or one vector / colour result), driven by the plane's UV so that every cell sweeps a
range of inputs. Per node (operation, blend mode, ramp mode ...) the maximum absolute error
against Cycles' Diffuse Color pass is printed in the node's own units and asserted.

The UV inputs are snapped to the pixel centres' UV (B.pixel_centre): Cycles' one sample is
jittered by up to 0.005 px, which alone moved steep results by up to 1e-2; snapped, both
renderers evaluate the same inputs and what is left is float32 GLSL (llvmpipe) against Cycles'
float32 C++: measured ≤ 3e-5 (DEGREES at ~170, a float32 ulp there is 1.5e-5), ≤ 2e-6 elsewhere.

GROUP (12) cells share a material (their planes pick their result by Object Index), so the
raster compiles one shader per twelve cells: about 10 s in all with a cold shader cache.

    cd /work/main && .venv/bin/python -m pytest -q -p no:cacheprovider tests/blender/test_node_color.py -x -s
"""
import math

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

import node_harness as nh  # noqa: E402

#: tolerance (absolute, in the node's units): measured ≤ 3e-5, see the module docstring
TOL = 1e-4
#: pixels per node with steps (floor, comparisons, constant ramps ...) allowed over TOL: an
#: input one ulp across a step (none seen with the snapped inputs)
STEP_PIXELS = 1
#: a pixel's side on a plane, in plane units (node_harness: CELL pixels per 2 + GAP metres)
PIXEL = (2.0 + nh.GAP) / nh.CELL


# ---- building node trees -----------------------------------------------------------------------

def _sock(coll, ident):
    for s in coll:
        if s.identifier == ident:
            return s
    for s in coll:
        if s.name == ident and s.enabled:
            return s
    return coll[ident]


class B:
    """Helpers on one material's node tree: ``u``, ``v`` are the UV components (0..1)."""

    def __init__(self, tree):
        self.tree = tree
        tc = self.new("ShaderNodeTexCoord")
        sep = self.new("ShaderNodeSeparateXYZ")
        self.tree.links.new(tc.outputs["UV"], sep.inputs["Vector"])
        self.u, self.v = self.pixel_centre(sep.outputs["X"]), self.pixel_centre(sep.outputs["Y"])

    def pixel_centre(self, s):
        """The UV coordinate of the pixel's centre, exactly (pixel edges lie at multiples of
        PIXEL from the plane's centre: node_harness centres each plane on its cell), so Cycles'
        jittered sample and VSGL's raster see the same input."""
        t = self.math("FLOOR", self.math("MULTIPLY_ADD", s, 2.0 / PIXEL, -1.0 / PIXEL))
        return self.math("MULTIPLY_ADD", t, PIXEL / 2.0, PIXEL / 4.0 + 0.5)

    def new(self, idname, **props):
        n = self.tree.nodes.new(idname)
        for k, val in props.items():
            setattr(n, k, val)
        return n

    def set(self, node, ident, value):
        s = _sock(node.inputs, ident)
        if isinstance(value, bpy.types.NodeSocket):
            self.tree.links.new(value, s)
        elif s.type in ("RGBA",) and len(value) == 3:
            s.default_value = tuple(value) + (1.0,)
        else:
            s.default_value = value

    def node(self, idname, inputs, out=0, **props):
        n = self.new(idname, **props)
        for ident, val in inputs.items():
            if val is not None:
                self.set(n, ident, val)
        return n.outputs[out] if isinstance(out, int) else _sock(n.outputs, out)

    def math(self, op, a, b=None, c=None, clamp=False):
        return self.node("ShaderNodeMath", {"Value": a, "Value_001": b, "Value_002": c},
                         operation=op, use_clamp=clamp)

    def lin(self, s, lo, hi):
        """lo + s·(hi − lo)"""
        return self.math("MULTIPLY_ADD", s, hi - lo, lo)

    def xyz(self, x, y, z):
        return self.node("ShaderNodeCombineXYZ", {"X": x, "Y": y, "Z": z})

    def vmath(self, op, a, b=None, c=None, scale=None, out="Vector"):
        return self.node("ShaderNodeVectorMath", {"Vector": a, "Vector_001": b, "Vector_002": c, "Scale": scale},
                         out=out, operation=op)

    def vec(self, rx, ry, rz):
        """A vector sweeping x over rx with u, y over ry with v, z over rz with u·v."""
        uv = self.math("MULTIPLY", self.u, self.v)
        return self.xyz(self.lin(self.u, *rx), self.lin(self.v, *ry), self.lin(uv, *rz))

    def color(self, rx=(0.0, 1.0), ry=(0.0, 1.0), rz=(1.0, 0.0)):
        """A colour: R over rx with u, G over ry with v, B over rz with (u + v)/2."""
        uv = self.math("MULTIPLY", self.math("ADD", self.u, self.v), 0.5)
        return self.xyz(self.lin(self.u, *rx), self.lin(self.v, *ry), self.lin(uv, *rz))

    def affine(self, s, k, o):
        """s·k + o (a float), the shown value of a result ranging beyond [0, 1]"""
        return self.math("MULTIPLY_ADD", s, k, o)

    def vaffine(self, s, k, o):
        return self.vmath("MULTIPLY_ADD", s, (k, k, k), (o, o, o))


class Cell:
    """One plane: ``build(b)`` returns the socket shown; ``labels``: a name per channel (3) or
    one name for the whole vec3; ``scale``: the factor between the node's units and the shown
    value (per channel); ``steps``: the node has discontinuities."""

    def __init__(self, build, labels, scale=1.0, steps=False):
        self.build, self.labels, self.steps = build, labels, steps
        self.scale = scale if isinstance(scale, (tuple, list)) else (scale,) * 3


CELLS = []


def cell(labels, scale=1.0, steps=False):
    def register(fn):
        CELLS.append(Cell(fn, labels, scale, steps))
        return fn
    return register


# ---- Math: 3 operations a cell (R, G, B), a over u, b over v --------------------------------------

#: op → (a range, b range, c, shown scale k, offset o, has steps)
MATH_CASES = {
    "ADD": ((-1, 1), (-1, 1), 0, 0.25, 0.5, False),
    "SUBTRACT": ((-1, 1), (-1, 1), 0, 0.25, 0.5, False),
    "MULTIPLY": ((-2, 2), (-2, 2), 0, 0.1, 0.5, False),
    "DIVIDE": ((-1, 1), (0.25, 2), 0, 0.1, 0.5, False),
    "MULTIPLY_ADD": ((-1, 1), (-1, 1), 0.3, 0.2, 0.5, False),
    "POWER": ((0.2, 2), (-1.5, 1.5), 0, 0.08, 0.1, False),
    "LOGARITHM": ((0.1, 4), (1.5, 4), 0, 0.1, 0.6, False),
    "SQRT": ((-1, 4), (0, 0), 0, 0.4, 0.0, False),
    "INVERSE_SQRT": ((0.2, 4), (0, 0), 0, 0.4, 0.0, False),
    "ABSOLUTE": ((-1, 1), (0, 0), 0, 0.9, 0.0, False),
    "EXPONENT": ((-2, 1.5), (0, 0), 0, 0.2, 0.0, False),
    "MINIMUM": ((-1, 1), (-0.9, 1.1), 0, 0.4, 0.5, False),
    "MAXIMUM": ((-1, 1), (-0.9, 1.1), 0, 0.4, 0.5, False),
    "LESS_THAN": ((-1, 1), (-0.93, 1.07), 0, 0.8, 0.1, True),
    "GREATER_THAN": ((-1, 1), (-0.93, 1.07), 0, 0.8, 0.1, True),
    "SIGN": ((-1, 1.3), (0, 0), 0, 0.4, 0.5, True),
    "COMPARE": ((-1, 1), (-0.93, 1.07), 0.3, 0.8, 0.1, True),
    "SMOOTH_MIN": ((-1, 1), (-1, 1), 0.5, 0.3, 0.6, False),
    "SMOOTH_MAX": ((-1, 1), (-1, 1), 0.5, 0.3, 0.4, False),
    "ROUND": ((-2.3, 2.3), (0, 0), 0, 0.15, 0.5, True),
    "FLOOR": ((-2.3, 2.3), (0, 0), 0, 0.15, 0.5, True),
    "CEIL": ((-2.3, 2.3), (0, 0), 0, 0.15, 0.5, True),
    "TRUNC": ((-2.3, 2.3), (0, 0), 0, 0.15, 0.5, True),
    "FRACT": ((-2.3, 2.3), (0, 0), 0, 0.9, 0.0, True),
    "MODULO": ((-2.3, 2.3), (0.45, 1.5), 0, 0.3, 0.5, True),
    "FLOORED_MODULO": ((-2.3, 2.3), (0.45, 1.5), 0, 0.5, 0.1, True),
    "WRAP": ((-2.3, 2.3), (0.55, 1.5), -0.3, 0.5, 0.2, True),
    "SNAP": ((-2.3, 2.3), (0.35, 1.0), 0, 0.15, 0.5, True),
    "PINGPONG": ((-2.3, 2.3), (0.35, 1.0), 0, 0.8, 0.05, False),
    "SINE": ((-4, 4), (0, 0), 0, 0.4, 0.5, False),
    "COSINE": ((-4, 4), (0, 0), 0, 0.4, 0.5, False),
    "TANGENT": ((-1.3, 1.3), (0, 0), 0, 0.12, 0.5, False),
    "ARCSINE": ((-1.2, 1.2), (0, 0), 0, 0.3, 0.5, False),
    "ARCCOSINE": ((-1.2, 1.2), (0, 0), 0, 0.3, 0.02, False),
    "ARCTANGENT": ((-4, 4), (0, 0), 0, 0.3, 0.5, False),
    "ARCTAN2": ((-1, 1.1), (-1, 1), 0, 0.15, 0.5, True),
    "SINH": ((-2, 2), (0, 0), 0, 0.12, 0.5, False),
    "COSH": ((-2, 2), (0, 0), 0, 0.2, 0.0, False),
    "TANH": ((-2, 2), (0, 0), 0, 0.4, 0.5, False),
    "RADIANS": ((-180, 180), (0, 0), 0, 0.15, 0.5, False),
    "DEGREES": ((-3, 3), (0, 0), 0, 0.0025, 0.5, False),
}
#: extra Math cases: name → (op, a range, b range, c, k, o, steps, use_clamp)
MATH_EXTRA = {
    "POWER (negative base, b = 3)": ("POWER", (-1.5, 1.5), (3, 3), 0, 0.12, 0.5, False, False),
    "POWER (negative base, b = 0.5)": ("POWER", (-1.5, 0.5), (0.5, 0.5), 0, 0.9, 0.05, False, False),
    "ADD use_clamp": ("ADD", (-1, 1), (-0.5, 1), 0, 1.0, 0.0, False, True),
    "MULTIPLY_ADD use_clamp": ("MULTIPLY_ADD", (-1, 1), (-1, 2), 0.4, 1.0, 0.0, False, True),
    # the guarded cases: division by 0, logarithms and roots of non-positive values, b ≤ 0 ...
    "DIVIDE by 0 (const)": ("DIVIDE", (-1, 1), (0, 0), 0, 1.0, 0.5, False, False),
    "LOGARITHM a <= 0": ("LOGARITHM", (-1, 2), (2, 2), 0, 0.1, 0.6, False, False),
    "LOGARITHM b <= 0 (const)": ("LOGARITHM", (0.5, 2), (-1, 0), 0, 1.0, 0.5, False, False),
    "INVERSE_SQRT a <= 0": ("INVERSE_SQRT", (-1, 0.3), (0, 0), 0, 0.03, 0.0, False, False),
    "MODULO b < 0": ("MODULO", (-2.3, 2.3), (-1.5, -0.45), 0, 0.3, 0.5, True, False),
    "FLOORED_MODULO b < 0": ("FLOORED_MODULO", (-2.3, 2.3), (-1.5, -0.45), 0, 0.3, 0.6, True, False),
    "SNAP b < 0": ("SNAP", (-2.3, 2.3), (-1.0, -0.35), 0, 0.15, 0.5, True, False),
    "PINGPONG b = 0 (const)": ("PINGPONG", (-2.3, 2.3), (0, 0), 0, 1.0, 0.5, False, False),
    "WRAP max = min (const)": ("WRAP", (-2.3, 2.3), (0.4, 0.4), 0.4, 1.0, 0.0, False, False),
    "SMOOTH_MIN c = 0": ("SMOOTH_MIN", (-1, 1), (-0.9, 1.1), 0, 0.4, 0.5, False, False),
    "POWER a = 0 (const)": ("POWER", (0, 0), (0.5, 2), 0, 1.0, 0.5, False, False),
    "POWER b = 0 (const)": ("POWER", (-2, 2), (0, 0), 0, 0.5, 0.0, False, False),
    "COMPARE c = 0 (const)": ("COMPARE", (-1, 1), (-0.93, 1.07), 0, 0.8, 0.1, True, False),
}


def _math_cases():
    cases = [(op, op, *spec, False) for op, spec in MATH_CASES.items()]
    cases += [(name, *spec) for name, spec in MATH_EXTRA.items()]
    return cases


def _math_cell(group):
    def build(b):
        chans = []
        for _, op, ra, rb, c, k, o, _, clamp in group:
            a = b.lin(b.u, *ra) if ra[0] != ra[1] else ra[0]
            bb = b.lin(b.v, *rb) if rb[0] != rb[1] else rb[0]
            chans.append(b.affine(b.math(op, a, bb, c, clamp), k, o))
        while len(chans) < 3:
            chans.append(0.0)
        return b.xyz(*chans)
    labels = [g[0] for g in group] + [None] * (3 - len(group))
    scale = [g[5] for g in group] + [1.0] * (3 - len(group))
    return Cell(build, labels, scale, steps=[g[7] for g in group] + [False] * (3 - len(group)))


_mc = _math_cases()
for _i in range(0, len(_mc), 3):
    CELLS.append(_math_cell(_mc[_i:_i + 3]))


# ---- Vector Math ---------------------------------------------------------------------------------

#: component-wise operations, packed 3 a cell: op → (a ranges, b ranges, c, k, o, steps)
VMATH_COMPONENT = {
    "ADD": (((-1, 1),) * 3, ((-1, 1),) * 3, None, 0.25, 0.5, False),
    "SUBTRACT": (((-1, 1),) * 3, ((1, -1),) * 3, None, 0.25, 0.5, False),
    "MULTIPLY": (((-2, 2),) * 3, ((-1, 2),) * 3, None, 0.1, 0.5, False),
    "DIVIDE": (((-1, 1),) * 3, ((0.3, 2),) * 3, None, 0.1, 0.5, False),
    "MULTIPLY_ADD": (((-1, 1),) * 3, ((-1, 1),) * 3, (0.2, -0.1, 0.3), 0.2, 0.5, False),
    "ABSOLUTE": (((-1, 1),) * 3, ((0, 0),) * 3, None, 0.9, 0.0, False),
    "POWER": (((0.2, 2),) * 3, ((-1.5, 1.5),) * 3, None, 0.08, 0.1, False),
    "SIGN": (((-1, 1.3),) * 3, ((0, 0),) * 3, None, 0.4, 0.5, True),
    "MINIMUM": (((-1, 1),) * 3, ((-0.9, 1.1),) * 3, None, 0.4, 0.5, False),
    "MAXIMUM": (((-1, 1),) * 3, ((-0.9, 1.1),) * 3, None, 0.4, 0.5, False),
    "FLOOR": (((-2.3, 2.3),) * 3, ((0, 0),) * 3, None, 0.15, 0.5, True),
    "CEIL": (((-2.3, 2.3),) * 3, ((0, 0),) * 3, None, 0.15, 0.5, True),
    "FRACTION": (((-2.3, 2.3),) * 3, ((0, 0),) * 3, None, 0.9, 0.0, True),
    "MODULO": (((-2.3, 2.3),) * 3, ((0.45, 1.5),) * 3, None, 0.3, 0.5, True),
    "WRAP": (((-2.3, 2.3),) * 3, ((0.55, 1.5),) * 3, (-0.3, -0.2, -0.4), 0.5, 0.2, True),
    "SNAP": (((-2.3, 2.3),) * 3, ((0.35, 1.0),) * 3, None, 0.15, 0.5, True),
    "SINE": (((-4, 4),) * 3, ((0, 0),) * 3, None, 0.4, 0.5, False),
    "COSINE": (((-4, 4),) * 3, ((0, 0),) * 3, None, 0.4, 0.5, False),
    "TANGENT": (((-1.3, 1.3),) * 3, ((0, 0),) * 3, None, 0.12, 0.5, False),
}


def _vmath_component_cell(group):
    """three operations, channel i showing component i of operation i (inputs sweep each
    component differently: x with u, y with v, z with u·v)"""
    def build(b):
        chans = []
        for i, (op, (ra, rb, c, k, o, _)) in enumerate(group):
            a = b.vec(*ra)
            bb = b.vec(*rb) if rb[0][0] != rb[0][1] else (rb[0][0],) * 3
            r = b.vaffine(b.vmath(op, a, bb, c), k, o)
            chans.append(b.node("ShaderNodeSeparateXYZ", {"Vector": r}, out=i))
        while len(chans) < 3:
            chans.append(0.0)
        return b.xyz(*chans)
    labels = [f"VectorMath {g[0]}" for g in group] + [None] * (3 - len(group))
    scale = [g[1][3] for g in group] + [1.0] * (3 - len(group))
    return Cell(build, labels, scale, steps=[g[1][5] for g in group] + [False] * (3 - len(group)))


_vc = list(VMATH_COMPONENT.items())
for _i in range(0, len(_vc), 3):
    CELLS.append(_vmath_component_cell(_vc[_i:_i + 3]))


@cell("VectorMath CROSS_PRODUCT", 0.25)
def _cross(b):
    return b.vaffine(b.vmath("CROSS_PRODUCT", b.vec((-1, 1), (1, -1), (-0.5, 1)), b.vec((0.5, -1), (-1, 1), (1, 0))), 0.25, 0.5)


@cell("VectorMath PROJECT", 0.25)
def _project(b):
    return b.vaffine(b.vmath("PROJECT", b.vec((-1, 1), (1, -1), (-0.5, 1)), b.vec((0.5, -1), (-1, 1), (1, 0.2))), 0.25, 0.5)


@cell("VectorMath REFLECT", 0.25)
def _reflect(b):
    return b.vaffine(b.vmath("REFLECT", b.vec((-1, 1), (1, -1), (-0.5, 1)), b.vec((0.5, -1), (-1, 1), (1, 0.2))), 0.25, 0.5)


@cell("VectorMath REFRACT", 0.25, steps=True)
def _refract(b):
    inc = b.vmath("NORMALIZE", b.vec((-1, 1), (1, -1), (-1, -0.3)))
    return b.vaffine(b.vmath("REFRACT", inc, b.vec((0.2, -0.3), (-0.3, 0.2), (1, 1)), scale=1.45), 0.25, 0.5)


@cell("VectorMath FACEFORWARD", 0.25, steps=True)
def _faceforward(b):
    return b.vaffine(b.vmath("FACEFORWARD", b.vec((-1, 1), (1, -1), (-0.5, 1)), b.vec((0.5, -1), (-1, 1), (1, 0.2)),
                             b.vec((0.3, -0.7), (0.5, -0.2), (0.1, 0.4))), 0.25, 0.5)


@cell("VectorMath NORMALIZE", 0.4)
def _normalize(b):
    return b.vaffine(b.vmath("NORMALIZE", b.vec((-1, 1), (1, -1), (-0.5, 1))), 0.4, 0.5)


@cell("VectorMath SCALE", 0.2)
def _scale(b):
    return b.vaffine(b.vmath("SCALE", b.vec((-1, 1), (1, -1), (-0.5, 1)), scale=b.lin(b.u, -2, 2)), 0.2, 0.5)


@cell(["VectorMath DOT_PRODUCT", "VectorMath DISTANCE", "VectorMath LENGTH"], (0.2, 0.25, 0.4))
def _value_ops(b):
    a, c = b.vec((-1, 1), (1, -1), (-0.5, 1)), b.vec((0.5, -1), (-1, 1), (1, 0.2))
    return b.xyz(b.affine(b.vmath("DOT_PRODUCT", a, c, out="Value"), 0.2, 0.5),
                 b.affine(b.vmath("DISTANCE", a, c, out="Value"), 0.25, 0.0),
                 b.affine(b.vmath("LENGTH", a, out="Value"), 0.4, 0.0))


# ---- Mix -------------------------------------------------------------------------------------------

COMPONENT_BLENDS = ["MIX", "DARKEN", "MULTIPLY", "BURN", "LIGHTEN", "SCREEN", "DODGE", "ADD", "OVERLAY",
                    "SOFT_LIGHT", "LINEAR_LIGHT", "DIFFERENCE", "EXCLUSION", "SUBTRACT", "DIVIDE"]
HSV_BLENDS = ["HUE", "SATURATION", "VALUE", "COLOR"]
STEP_BLENDS = {"BURN", "DODGE", "OVERLAY"}


def _mix_rgba(b, blend, fac, a, c, clamp_factor=True, clamp_result=False):
    return b.node("ShaderNodeMix", {"Factor_Float": fac, "A_Color": a, "B_Color": c}, out="Result_Color",
                  data_type="RGBA", blend_type=blend, clamp_factor=clamp_factor, clamp_result=clamp_result)


def _blend(b, legacy, blend, fac, a, c):
    if legacy:   # MixRGB: its factor is always clamped
        return b.node("ShaderNodeMixRGB", {"Fac": fac, "Color1": a, "Color2": c}, out="Color", blend_type=blend)
    return _mix_rgba(b, blend, fac, a, c)


def _blend_cell(group, legacy=False):
    """three per-component blend modes, channel i showing channel i of blend i; A sweeps
    0..1 with u, B 0..1.3 with v, the factor 0.2..1 with u·v (MixRGB: -0.2..1.2)"""
    def build(b):
        chans = []
        for i, blend in enumerate(group):
            a = b.color((0, 1), (1, 0), (0, 1))
            c = b.xyz(b.lin(b.v, 0, 1.3), b.lin(b.u, 0.1, 1.2), b.lin(b.v, 1.3, 0))
            fac = b.lin(b.math("MULTIPLY", b.u, b.v), -0.2 if legacy else 0.2, 1.2 if legacy else 1.0)
            shown = b.vaffine(_blend(b, legacy, blend, fac, a, c), 0.5, 0.25)
            chans.append(b.node("ShaderNodeSeparateXYZ", {"Vector": shown}, out=i))
        return b.xyz(*chans)
    name = "MixRGB" if legacy else "Mix"
    return Cell(build, [f"{name} {g}" for g in group], 0.5, steps=[g in STEP_BLENDS for g in group])


def _hsv_blend_cell(blend, legacy=False):
    def build(b):
        a = b.color((0.1, 0.9), (0.8, 0.2), (0.3, 1.0))
        c = b.color((0.9, 0.0), (0.2, 1.0), (0.5, 0.5))
        return _blend(b, legacy, blend, b.lin(b.v, 0.3, 1.0), a, c)
    return Cell(build, f"{'MixRGB' if legacy else 'Mix'} {blend}", steps=True)


for _legacy in (False, True):
    for _i in range(0, len(COMPONENT_BLENDS), 3):
        CELLS.append(_blend_cell(COMPONENT_BLENDS[_i:_i + 3], _legacy))
    for _bl in HSV_BLENDS:
        CELLS.append(_hsv_blend_cell(_bl, _legacy))


@cell(["Mix FLOAT", "Mix FLOAT clamp_factor", "Mix VECTOR"], (0.5, 0.5, 0.5))
def _mix_float(b):
    fac = b.lin(b.v, -0.5, 1.5)
    a, c = b.lin(b.u, -1, 1), b.lin(b.u, 1, 0)
    f1 = b.node("ShaderNodeMix", {"Factor_Float": fac, "A_Float": a, "B_Float": c}, out="Result_Float",
                data_type="FLOAT", clamp_factor=False)
    f2 = b.node("ShaderNodeMix", {"Factor_Float": fac, "A_Float": a, "B_Float": c}, out="Result_Float",
                data_type="FLOAT", clamp_factor=True)
    vec = b.node("ShaderNodeMix", {"Factor_Float": fac, "A_Vector": b.vec((-1, 1), (0, 1), (1, -1)),
                                   "B_Vector": (0.3, -0.2, 0.9)}, out="Result_Vector", data_type="VECTOR",
                 factor_mode="UNIFORM", clamp_factor=False)
    z = b.node("ShaderNodeSeparateXYZ", {"Vector": vec}, out=2)
    return b.xyz(b.affine(f1, 0.5, 0.5), b.affine(f2, 0.5, 0.5), b.affine(z, 0.5, 0.5))


@cell("Mix VECTOR non-uniform", 0.4)
def _mix_vector_nu(b):
    fac = b.vec((-0.3, 1.2), (1.2, -0.3), (0, 1))
    out = b.node("ShaderNodeMix", {"Factor_Vector": fac, "A_Vector": b.vec((-1, 1), (0, 1), (1, -1)),
                                   "B_Vector": b.vec((0.5, 0.5), (1, -1), (0, 1))}, out="Result_Vector",
                 data_type="VECTOR", factor_mode="NON_UNIFORM", clamp_factor=True)
    return b.vaffine(out, 0.4, 0.5)


@cell("Mix clamp_result, unclamped factor", 0.5)
def _mix_clamps(b):
    a = b.color((0, 1), (1, 0), (0, 1))
    c = b.color((1.5, 0), (0, 1.5), (0.5, 1.5))
    out = _mix_rgba(b, "ADD", b.lin(b.v, -0.5, 1.5), a, c, clamp_factor=False, clamp_result=True)
    return b.vaffine(out, 0.5, 0.25)


@cell(["Mix BURN unclamped factor", "Mix DODGE unclamped factor", "Mix SCREEN unclamped factor"], 0.5, steps=True)
def _mix_unclamped(b):
    chans = []
    for i, blend in enumerate(("BURN", "DODGE", "SCREEN")):
        a = b.color((0, 1), (1, 0), (0, 1))
        c = b.xyz(b.lin(b.v, 0, 1.3), b.lin(b.u, 0.1, 1.2), b.lin(b.v, 1.3, 0))
        out = _mix_rgba(b, blend, b.lin(b.math("MULTIPLY", b.u, b.v), -0.5, 1.5), a, c, clamp_factor=False)
        chans.append(b.node("ShaderNodeSeparateXYZ", {"Vector": b.vaffine(out, 0.5, 0.25)}, out=i))
    return b.xyz(*chans)


@cell(["MixRGB use_clamp (MIX)", "MixRGB use_clamp (OVERLAY)", "MixRGB use_clamp (LINEAR_LIGHT)"], 0.5,
      steps=[False, True, False])
def _mix_legacy(b):
    chans = []
    for i, blend in enumerate(("MIX", "OVERLAY", "LINEAR_LIGHT")):
        a = b.color((0, 1), (1, 0), (0, 1))
        c = b.color((1.2, 0), (0, 1.2), (0.5, 1.0))
        out = b.node("ShaderNodeMixRGB", {"Fac": b.lin(b.v, -0.5, 1.5), "Color1": a, "Color2": c}, out="Color",
                     blend_type=blend, use_clamp=True)
        chans.append(b.node("ShaderNodeSeparateXYZ", {"Vector": b.vaffine(out, 0.5, 0.25)}, out=i))
    return b.xyz(*chans)


# ---- Color Ramp, curves -----------------------------------------------------------------------------

RAMP_ELEMENTS = ((0.1, (0.9, 0.1, 0.1, 1.0)), (0.35, (0.1, 0.8, 0.2, 0.6)), (0.6, (0.2, 0.3, 0.95, 0.2)),
                 (0.85, (0.95, 0.9, 0.1, 0.9)))


def _ramp(b, fac, interpolation="LINEAR", color_mode="RGB", hue="NEAR"):
    n = b.new("ShaderNodeValToRGB")
    r = n.color_ramp
    r.color_mode = color_mode
    if color_mode != "RGB":
        r.hue_interpolation = hue
    else:
        r.interpolation = interpolation
    els = r.elements
    els[0].position, els[0].color = RAMP_ELEMENTS[0]
    els[1].position, els[1].color = RAMP_ELEMENTS[-1]
    for pos, col in RAMP_ELEMENTS[1:-1]:
        e = els.new(pos)
        e.color = col
    b.set(n, "Fac", fac)
    return n


RAMPS = [("LINEAR", "RGB", None), ("CONSTANT", "RGB", None), ("EASE", "RGB", None), ("CARDINAL", "RGB", None),
         ("B_SPLINE", "RGB", None), (None, "HSV", "NEAR"), (None, "HSV", "FAR"), (None, "HSV", "CW"),
         (None, "HSV", "CCW"), (None, "HSL", "NEAR")]


def _ramp_label(interp, mode, hue):
    return f"ColorRamp {interp}" if mode == "RGB" else f"ColorRamp {mode} {hue}"


for _interp, _mode, _hue in RAMPS:
    def _build(b, _interp=_interp, _mode=_mode, _hue=_hue):
        fac = b.lin(b.u, -0.1, 1.1)
        return _ramp(b, fac, _interp or "LINEAR", _mode, _hue or "NEAR").outputs["Color"]
    CELLS.append(Cell(_build, _ramp_label(_interp, _mode, _hue), steps=_interp == "CONSTANT"))


@cell(["ColorRamp Alpha LINEAR", "ColorRamp Alpha CONSTANT", "ColorRamp Alpha B_SPLINE"], steps=[False, True, False])
def _ramp_alpha(b):
    fac = b.lin(b.u, -0.1, 1.1)
    return b.xyz(*[_ramp(b, fac, m).outputs["Alpha"] for m in ("LINEAR", "CONSTANT", "B_SPLINE")])


def _shape_curve(curve, pts):
    """curve points: the two defaults moved to pts[0], pts[-1], the rest added"""
    curve.points[0].location = pts[0]
    curve.points[1].location = pts[-1]
    for p in pts[1:-1]:
        curve.points.new(*p)


@cell("RGBCurves (C then R, G, B; extrapolated)")
def _rgb_curves(b):
    n = b.new("ShaderNodeRGBCurve")
    m = n.mapping
    _shape_curve(m.curves[3], [(0.0, 0.1), (0.4, 0.6), (1.0, 0.9)])     # C
    _shape_curve(m.curves[0], [(0.0, 0.0), (0.3, 0.5), (1.0, 1.0)])
    _shape_curve(m.curves[1], [(0.0, 0.2), (0.7, 0.3), (1.0, 0.8)])
    _shape_curve(m.curves[2], [(0.1, 0.9), (0.5, 0.4), (0.9, 0.2)])
    m.curves[2].points[1].handle_type = "VECTOR"
    m.extend = "EXTRAPOLATED"
    m.update()
    b.set(n, "Color", b.color((-0.2, 1.2), (1.1, -0.1), (0.0, 1.0)))
    b.set(n, "Fac", 0.85)
    return n.outputs["Color"]


@cell(["FloatCurve (extrapolated)", "FloatCurve (horizontal)", "VectorCurves X"], (0.5, 1.0, 0.5))
def _float_curves(b):
    outs = []
    for ext in ("EXTRAPOLATED", "HORIZONTAL"):
        n = b.new("ShaderNodeFloatCurve")
        m = n.mapping
        _shape_curve(m.curves[0], [(0.0, 0.2), (0.3, 0.8), (0.6, 0.4), (1.0, 0.9)])
        m.extend = ext
        m.update()
        b.set(n, "Value", b.lin(b.u, -0.3, 1.3))
        b.set(n, "Factor", 0.9)
        outs.append(n.outputs["Value"])
    n = b.new("ShaderNodeVectorCurve")
    m = n.mapping
    _shape_curve(m.curves[0], [(-1.0, -0.5), (0.0, 0.5), (1.0, 0.8)])
    m.update()
    b.set(n, "Vector", b.vec((-1.2, 1.2), (0, 1), (-1, 0)))
    b.set(n, "Fac", 1.0)
    x = b.node("ShaderNodeSeparateXYZ", {"Vector": n.outputs["Vector"]}, out=0)
    return b.xyz(b.affine(outs[0], 0.5, 0.25), outs[1], b.affine(x, 0.5, 0.5))


# ---- colour adjustments and conversions ----------------------------------------------------------

@cell("HueSaturation")
def _hue_sat(b):
    return b.node("ShaderNodeHueSaturation", {"Hue": b.lin(b.v, 0.1, 0.9), "Saturation": 1.4, "Value": 0.9,
                                              "Fac": 0.8, "Color": b.color((0.1, 0.9), (0.9, 0.3), (0.2, 0.6))})


@cell("HueSaturation (saturation 0 .. 2, value 1.3)")
def _hue_sat2(b):
    return b.node("ShaderNodeHueSaturation", {"Hue": 0.3, "Saturation": b.lin(b.v, 0.0, 2.0), "Value": 1.3,
                                              "Fac": b.lin(b.u, 0.2, 1.0), "Color": b.color((0.9, 0.1), (0.2, 0.8), (0.5, 0.5))})


@cell("BrightContrast")
def _bright(b):
    return b.node("ShaderNodeBrightContrast", {"Color": b.color(), "Bright": b.lin(b.v, -0.2, 0.2),
                                               "Contrast": b.lin(b.u, -0.5, 0.8)})


@cell("Invert")
def _invert(b):
    return b.node("ShaderNodeInvert", {"Fac": b.lin(b.v, 0, 1), "Color": b.color((0, 1), (0.2, 0.9), (1, 0))})


@cell("Gamma")
def _gamma(b):
    return b.node("ShaderNodeGamma", {"Color": b.color((0, 1), (1, 0), (0.1, 0.9)), "Gamma": b.lin(b.v, 0.3, 2.5)})


for _mode in ("RGB", "HSV", "HSL"):
    def _sep(b, _mode=_mode):
        col = b.color((0, 1.1), (1, 0.05), (0.2, 0.95))
        n = b.new("ShaderNodeSeparateColor", mode=_mode)
        b.set(n, "Color", col)
        return b.xyz(n.outputs[0], n.outputs[1], n.outputs[2])
    CELLS.append(Cell(_sep, f"SeparateColor {_mode}", steps=_mode != "RGB"))

    def _comb(b, _mode=_mode):
        n = b.new("ShaderNodeCombineColor", mode=_mode)
        b.set(n, "Red", b.lin(b.u, -0.2, 1.2))
        b.set(n, "Green", b.lin(b.v, 0.1, 1.0))
        b.set(n, "Blue", b.lin(b.math("MULTIPLY", b.u, b.v), 0.8, 0.3))
        return n.outputs[0]
    CELLS.append(Cell(_comb, f"CombineColor {_mode}", steps=_mode == "HSV"))


@cell(["Clamp MINMAX", "Clamp RANGE", "RGBToBW"], steps=[False, False, False])
def _clamp(b):
    x = b.lin(b.u, -0.2, 1.2)
    c1 = b.node("ShaderNodeClamp", {"Value": x, "Min": 0.2, "Max": b.lin(b.v, 0.5, 0.9)}, clamp_type="MINMAX")
    c2 = b.node("ShaderNodeClamp", {"Value": x, "Min": 0.8, "Max": b.lin(b.v, 0.1, 0.5)}, clamp_type="RANGE")
    bw = b.node("ShaderNodeRGBToBW", {"Color": b.color((0, 1), (1, 0.2), (0.3, 0.9))})
    return b.xyz(c1, c2, bw)


def _map_range(b, mode, clamp, value):
    return b.node("ShaderNodeMapRange", {"Value": value, "From Min": 0.2, "From Max": 0.8, "To Min": 0.9,
                                         "To Max": 0.1, "Steps": 4.0}, out="Result",
                  data_type="FLOAT", interpolation_type=mode, clamp=clamp)


@cell(["MapRange LINEAR clamp", "MapRange LINEAR", "MapRange STEPPED clamp"], (1.0, 0.5, 1.0),
      steps=[False, False, True])
def _map_range_a(b):
    x = b.lin(b.u, -0.1, 1.1)
    return b.xyz(_map_range(b, "LINEAR", True, x), b.affine(_map_range(b, "LINEAR", False, x), 0.5, 0.25),
                 _map_range(b, "STEPPED", True, x))


@cell(["MapRange SMOOTHSTEP", "MapRange SMOOTHERSTEP", "MapRange from-range reversed"])
def _map_range_b(b):
    x = b.lin(b.u, -0.1, 1.1)
    rev = b.node("ShaderNodeMapRange", {"Value": x, "From Min": 0.9, "From Max": 0.1, "To Min": 0.0, "To Max": 1.0},
                 out="Result", data_type="FLOAT", interpolation_type="SMOOTHSTEP")
    return b.xyz(_map_range(b, "SMOOTHSTEP", False, x), _map_range(b, "SMOOTHERSTEP", False, x), rev)


for _mode in ("LINEAR", "STEPPED", "SMOOTHSTEP", "SMOOTHERSTEP"):
    def _mrv(b, _mode=_mode):
        out = b.node("ShaderNodeMapRange", {"Vector": b.vec((-0.1, 1.1), (1.1, -0.1), (0, 1)),
                                            "From_Min_FLOAT3": (0.2, 0.1, 0.0), "From_Max_FLOAT3": (0.8, 0.9, 0.7),
                                            "To_Min_FLOAT3": (0.9, 0.0, 0.2), "To_Max_FLOAT3": (0.1, 1.0, 0.8),
                                            "Steps_FLOAT3": (3.0, 4.0, 5.0)},
                     out="Vector", data_type="FLOAT_VECTOR", interpolation_type=_mode, clamp=True)
        return out
    CELLS.append(Cell(_mrv, f"MapRange vector {_mode}", steps=_mode == "STEPPED"))


@cell(["MapRange empty source range clamp (const)", "MapRange empty source range (const)",
       "MapRange vector empty x range"])
def _map_range_empty(b):
    x = b.lin(b.u, -0.1, 1.1)
    ins = {"Value": x, "From Min": 0.5, "From Max": 0.5, "To Min": 0.2, "To Max": 0.8}
    c1 = b.node("ShaderNodeMapRange", ins, out="Result", data_type="FLOAT", clamp=True)
    c2 = b.node("ShaderNodeMapRange", ins, out="Result", data_type="FLOAT", clamp=False)
    v = b.node("ShaderNodeMapRange", {"Vector": b.vec((-0.1, 1.1), (1.1, -0.1), (0, 1)),
                                      "From_Min_FLOAT3": (0.5, 0.1, 0.0), "From_Max_FLOAT3": (0.5, 0.9, 0.7),
                                      "To_Min_FLOAT3": (0.3, 0.0, 0.2), "To_Max_FLOAT3": (0.1, 1.0, 0.8)},
               out="Vector", data_type="FLOAT_VECTOR", clamp=True)
    return b.xyz(c1, b.affine(c2, 1.0, 0.5), b.vmath("DOT_PRODUCT", v, (1.0, 0.3, 0.2), out="Value"))


@cell("Mapping TEXTURE, a zero scale", 0.3)
def _mapping_zero(b):
    out = b.node("ShaderNodeMapping", {"Vector": b.vec((-1, 1), (1, -1), (-0.5, 1)), "Location": (0.2, -0.3, 0.1),
                                       "Rotation": (0.4, -0.7, 1.1), "Scale": (1.3, 0.0, -0.8)},
                 vector_type="TEXTURE")
    return b.vaffine(out, 0.3, 0.5)


@cell("Wavelength", 0.5)
def _wavelength(b):
    return b.vmath("SCALE", b.node("ShaderNodeWavelength", {"Wavelength": b.lin(b.u, 360, 800)}), scale=0.5)


@cell("Blackbody", 0.2)
def _blackbody(b):
    t = b.math("POWER", 10.0, b.lin(b.u, math.log10(600), math.log10(14000)))
    return b.vmath("SCALE", b.node("ShaderNodeBlackbody", {"Temperature": t}), scale=0.2)


for _kind in ("POINT", "TEXTURE", "VECTOR", "NORMAL"):
    def _mapping(b, _kind=_kind):
        out = b.node("ShaderNodeMapping", {"Vector": b.vec((-1, 1), (1, -1), (-0.5, 1)), "Location": (0.2, -0.3, 0.1),
                                           "Rotation": (0.4, -0.7, 1.1), "Scale": (1.3, 0.6, -0.8)},
                     vector_type=_kind)
        return b.vaffine(out, 0.3, 0.5)
    CELLS.append(Cell(_mapping, f"Mapping {_kind}", 0.3))


for _kind, _inv in (("AXIS_ANGLE", False), ("X_AXIS", True), ("Y_AXIS", False), ("Z_AXIS", False),
                    ("EULER_XYZ", False), ("EULER_XYZ", True)):
    def _rot(b, _kind=_kind, _inv=_inv):
        out = b.node("ShaderNodeVectorRotate", {"Vector": b.vec((-1, 1), (1, -1), (-0.5, 1)), "Center": (0.1, 0.2, -0.1),
                                                "Axis": (0.3, -0.5, 0.8), "Angle": b.lin(b.v, -2, 2),
                                                "Rotation": (0.4, -0.7, 1.1)},
                     rotation_type=_kind, invert=_inv)
        return b.vaffine(out, 0.3, 0.5)
    CELLS.append(Cell(_rot, f"VectorRotate {_kind}{' invert' if _inv else ''}", 0.3))


# ---- the render and the checks ------------------------------------------------------------------

#: cells per material: the planes of one material pick their cell's result by Object Index, so
#: the raster compiles len(CELLS) / GROUP shaders instead of one per cell (shader compilation
#: dominates the run time on llvmpipe)
GROUP = 12


def node_color_scene():
    """node_harness.grid_scene with CELLS; plane i shows CELLS[i] (its pass_index is i)."""
    scene, obs = nh.grid_scene(len(CELLS))
    for k in range(0, len(CELLS), GROUP):
        mat, tree, color = nh.new_material(f"NodeColor{k:03d}", diffuse=True)
        b = B(tree)
        index = b.new("ShaderNodeObjectInfo").outputs["Object Index"]
        shown = None
        for j, c in enumerate(CELLS[k:k + GROUP]):
            value = c.build(b)
            if shown is None:
                shown = value
            else:
                pick = b.math("COMPARE", index, float(k + j), 0.25)
                shown = b.node("ShaderNodeMix", {"Factor_Float": pick, "A_Vector": shown, "B_Vector": value},
                               out="Result_Vector", data_type="VECTOR", clamp_factor=False)
            ob = obs[k + j]
            ob.pass_index = k + j
            ob.data.materials.clear()
            ob.data.materials.append(mat)
        tree.links.new(shown, color)
    return scene


@pytest.fixture(scope="module")
def rendered(vsgl_module, tmp_path_factory):
    import time
    tmp = tmp_path_factory.mktemp("node_color")
    t0 = time.perf_counter()
    scene = node_color_scene()
    t1 = time.perf_counter()
    ref = nh.cycles_diffcol(scene, tmp)
    t2 = time.perf_counter()
    got = nh.vsgl_albedo_input(scene, tmp)
    t3 = time.perf_counter()
    print(f"\n{len(CELLS)} cells: scene {t1 - t0:.1f} s, Cycles {t2 - t1:.1f} s, VSGL {t3 - t2:.1f} s")
    return nh.cells(ref, scene), nh.cells(got, scene)


def _errors(rendered):
    """label → (max error in node units, pixels over TOL, steps?)"""
    ref_cells, got_cells = rendered
    out = {}
    for c, ref, got in zip(CELLS, ref_cells, got_cells):
        valid = ref.any(axis=1) | got.any(axis=1)        # pixels on the plane
        labels = c.labels if isinstance(c.labels, list) else [c.labels] * 3
        steps = c.steps if isinstance(c.steps, list) else [c.steps] * 3
        for ch in range(3):
            if labels[ch] is None:
                continue
            e = np.abs(ref[valid, ch] - got[valid, ch]) / c.scale[ch]
            m, n, s = out.get(labels[ch], (0.0, 0, steps[ch]))
            out[labels[ch]] = (max(m, float(e.max()) if e.size else 0.0), n + int((e > TOL).sum()), s)
    return out


def test_nodes_match_cycles(rendered):
    errs = _errors(rendered)
    print(f"\n{'node':48s} {'max |err|':>10s} {'px > tol':>9s}")
    for label, (m, n, s) in errs.items():
        print(f"{label:48s} {m:10.2e} {n:9d}{'  (steps)' if s else ''}")
    bad = [(k, m, n) for k, (m, n, s) in errs.items() if (n > STEP_PIXELS if s else m > TOL)]
    assert not bad, bad


def test_cells_sweep_their_inputs(rendered):
    """every result varies over its cell (a builder that shows a constant tests little), except
    the cases that are constant by design"""
    ref_cells, _ = rendered
    spread = {}
    for c, ref in zip(CELLS, ref_cells):
        labels = c.labels if isinstance(c.labels, list) else [c.labels] * 3
        valid = ref.any(axis=1)
        for ch in range(3):
            if labels[ch] is None or "(const)" in labels[ch]:
                continue
            r = ref[valid, ch]
            spread[labels[ch]] = max(spread.get(labels[ch], 0.0), float(r.max() - r.min()) / c.scale[ch] if r.size else 0.0)
    flat = [k for k, v in spread.items() if not v > 1e-2]
    assert not flat, flat


def _compile(tree_builder):
    import importlib
    nodes = importlib.import_module("bl_ext.user_default.vsgl.vsgl_addon.scene.nodes")
    mat, tree, color = nh.new_material("NodeColorCompile", diffuse=True)
    tree.links.new(tree_builder(B(tree)), color)
    try:
        return nodes.compile_material(mat, "bsdf_none()")
    finally:
        bpy.data.materials.remove(mat)


def test_every_mode_has_code(vsgl_module):
    """every Math / Vector Math operation and every blend mode of this Blender compiles without
    an 'unsupported' warning (a mode a later Blender adds fails here)"""
    def enum(idname, prop):
        return [i.identifier for i in getattr(bpy.types, idname).bl_rna.properties[prop].enum_items]
    missing = []
    for op in enum("ShaderNodeMath", "operation"):
        if _compile(lambda b: b.math(op, b.u, b.v, 0.5)).warnings:
            missing.append(f"Math {op}")
    for op in enum("ShaderNodeVectorMath", "operation"):
        w = _compile(lambda b: b.vmath(op, b.vec((0, 1), (0, 1), (0, 1)), (0.5, 0.5, 0.5))).warnings
        w += _compile(lambda b: b.vmath(op, b.vec((0, 1), (0, 1), (0, 1)), (0.5, 0.5, 0.5), out="Value")).warnings
        if w:
            missing.append(f"VectorMath {op}")
    for blend in enum("ShaderNodeMix", "blend_type"):
        if _compile(lambda b: _mix_rgba(b, blend, b.u, b.color(), (0.5, 0.2, 0.1))).warnings:
            missing.append(f"Mix {blend}")
    assert not missing, missing


def test_stale_curve_table_warns(vsgl_module):
    """a curve whose points changed without mapping.update() renders its old table here (Cycles
    rebuilds it): the compiler says so"""
    def build(b, update):
        n = b.new("ShaderNodeFloatCurve")
        n.mapping.evaluate(n.mapping.curves[0], 0.5)     # the table exists (as after any render)
        n.mapping.curves[0].points.new(0.5, 0.9)
        if update:
            n.mapping.update()
        b.set(n, "Value", b.u)
        return n.outputs["Value"]
    stale = _compile(lambda b: build(b, False)).warnings
    fresh = _compile(lambda b: build(b, True)).warnings
    assert any("out of date" in w for w in stale), stale
    assert not fresh, fresh
