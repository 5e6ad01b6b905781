"""Write ``vsgl_addon/core/principled_tables.npz``: the GGX directional-albedo tables of
:mod:`vsgl_addon.core.principled_tables`, by deterministic quadrature (≈ 1 min on 2 cores).

    python tools/principled_tables.py [--n 256]
"""
import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from vsgl_addon.core import principled_tables  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=256, help="midpoint rule N×N per table cell")
    args = ap.parse_args()
    tables = principled_tables.compute_tables(args.n)
    np.savez_compressed(principled_tables.DATA, **{k: v.astype(np.float32) for k, v in tables.items()})
    print(f"wrote {principled_tables.DATA}: " + ", ".join(f"{k} {v.shape}" for k, v in tables.items()))


if __name__ == "__main__":
    main()
