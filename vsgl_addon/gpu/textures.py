"""numpy ↔ ``gpu.types.GPUTexture`` at the boundary of the GLSL backend (RGBA32F only).

Rows are bottom-to-top as in OpenGL; a flat array of n items is laid out row-major in a
``width × ceil(n/width)`` texture, padded with zeros.
"""
from __future__ import annotations

import os

import numpy as np

_SHADER_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "shaders")

#: pairs per dispatch band of a resumable kernel call (a frame run in slices, the viewport's):
#: short units, so a slice never waits long for one
SLICE_BAND_PAIRS = 1 << 20


def shader_source(*names):
    """Concatenated GLSL sources from ``shaders/`` (the toolbox first, then the kernel)."""
    parts = []
    for name in names:
        with open(os.path.join(_SHADER_DIR, name), encoding="utf-8") as fh:
            parts.append(fh.read())
    return "\n".join(parts)


def upload(rgba, width, height):
    """A ``width × height`` RGBA32F texture holding ``rgba`` (any shape with 4·w·h floats)."""
    import gpu
    data = np.ascontiguousarray(rgba, np.float32).reshape(-1)
    if data.size != 4 * width * height:
        raise ValueError(f"texture data has {data.size} floats, expected {4 * width * height}")
    buf = gpu.types.Buffer("FLOAT", data.size, data)
    return gpu.types.GPUTexture((width, height), format="RGBA32F", data=buf)


def empty(width, height):
    import gpu
    return gpu.types.GPUTexture((width, height), format="RGBA32F")


def download(tex):
    """(h·w, 4) float32 array, row-major (blender-5.md §7: the Buffer view is Fortran-strided)."""
    buf = tex.read()
    h, w = tex.height, tex.width
    # .T.reshape copies once into row-major order; that copy is the result (no second one)
    out = np.asarray(buf).T.reshape(-1).reshape(h * w, 4)
    del buf
    return out.astype(np.float32, copy=False)


def pack(columns, n, width):
    """Stack per-item columns (each (n,) or (n, k)) into (rows·width, 4) RGBA, zero padded."""
    height = max(1, -(-n // width))
    out = np.zeros((height * width, 4), np.float32)
    c = 0
    for col in columns:
        col = np.asarray(col, np.float32).reshape(n, -1)
        out[:n, c:c + col.shape[1]] = col
        c += col.shape[1]
    return out, width, height


#: width of the per-item tables (VSGLs, clusters): a row of items wraps at it, so any count fits
#: the 16 384-texel limit of a texture side
TABLE_WIDTH = 4096


def table_layout(n):
    """(width, height) of one row band of a table of ``n`` items."""
    w = min(max(int(n), 1), TABLE_WIDTH)
    return w, -(-max(int(n), 1) // w)


def pack_table(rows):
    """Upload a table: ``rows`` is a list of (n, 4) arrays; item i of row r lands at
    ``(i % w, r·h + i // w)`` (GLSL ``TAB_AT``). Returns ``(texture, w, h)``."""
    n = rows[0].shape[0]
    w, h = table_layout(n)
    data = np.zeros((len(rows) * h * w, 4), np.float32)
    for r, arr in enumerate(rows):
        data[r * h * w:r * h * w + n] = arr
    return upload(data, w, len(rows) * h), w, h


def unpack_table(tex, n, nrows):
    """(nrows, n, 4) float32 array of a table written with the ``TAB_AT`` layout."""
    w, h = table_layout(n)
    flat = download(tex)
    return np.stack([flat[r * h * w:r * h * w + n] for r in range(nrows)])
