"""Image error metrics (evaluation.md §1.1, §1.4)."""
from __future__ import annotations

import numpy as np


def relmse(test, reference, eps=1e-2, drop_top=1e-4):
    """Relative MSE ``mean((x − y)²/(y² + ε))`` over pixels and channels, ε = 1e-2, with the top
    ``drop_top`` fraction (0.01 %) of per-element errors discarded (the KiRaRay convention)."""
    x = np.asarray(test, dtype=np.float64).reshape(-1)
    y = np.asarray(reference, dtype=np.float64).reshape(-1)
    e = (x - y) ** 2 / (y * y + eps)
    if drop_top > 0 and e.size > 1:
        keep = max(1, int(np.floor(e.size * (1.0 - drop_top))))
        e = np.partition(e, keep - 1)[:keep]
    return float(e.mean())


def rmse(test, reference):
    x = np.asarray(test, dtype=np.float64)
    y = np.asarray(reference, dtype=np.float64)
    return float(np.sqrt(np.mean((x - y) ** 2)))


def relative_l2(test, reference):
    """``|x − y|₂ / |y|₂`` — scale-free total error of a whole buffer."""
    x = np.asarray(test, dtype=np.float64)
    y = np.asarray(reference, dtype=np.float64)
    return float(np.linalg.norm(x - y) / max(np.linalg.norm(y), 1e-300))
