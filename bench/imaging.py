"""Image helpers of the benchmarks: tone mapping, PNG output, HDR-FLIP with a fixed exposure range
(evaluation.md §1.2: the automatic range breaks on mostly-black indirect buffers)."""
import numpy as np


def tonemap(img, exposure=0.0):
    """Linear HDR → display sRGB in [0, 1] (exposure in stops, Reinhard on luminance-free RGB)."""
    x = np.maximum(np.asarray(img, np.float64), 0.0) * 2.0 ** exposure
    x = x / (1.0 + x)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055).clip(0, 1)


def save_png(path, rgb):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    plt.imsave(path, np.clip(np.asarray(rgb, np.float64), 0, 1))


def hdr_flip(reference, test, start=-4.0, stop=2.0, steps=7):
    """Mean HDR-FLIP and its error map (flip-evaluator), exposures fixed to [start, stop]."""
    import flip_evaluator as flip
    ref = np.ascontiguousarray(np.maximum(reference, 0.0), np.float32)
    tst = np.ascontiguousarray(np.maximum(test, 0.0), np.float32)
    err, mean, _ = flip.evaluate(ref, tst, "HDR", inputsRGB=False, applyMagma=True, computeMeanError=True,
                                 parameters={"startExposure": start, "stopExposure": stop,
                                             "numExposures": steps})
    return float(mean), np.asarray(err)


def side_by_side(images, gap=4):
    """Concatenate equally sized (h, w, 3) images horizontally with a white gap."""
    h = images[0].shape[0]
    sep = np.ones((h, gap, 3))
    out = []
    for i, im in enumerate(images):
        out.append(np.asarray(im, np.float64)[..., :3])
        if i + 1 < len(images):
            out.append(sep)
    return np.concatenate(out, 1)
