#!/usr/bin/python3
"""The reference for df3d's Watershed: skimage.segmentation.watershed(image) with its defaults.

Usage: skimage_watershed.py IN.npy OUT.npy [IN2.npy OUT2.npy ...]
Each IN is a 2D float64 image; each OUT gets the int32 labels. Several pairs share one start of
Python. Exits with 77 (the tests skip) when numpy or skimage is not installed.
"""
import sys
import types

try:
    import numpy as np
    import skimage

    # skimage.segmentation's __init__ imports every segmentation method (scipy.signal, pywt, ...),
    # half a second or more that the tests would wait for. An empty package in its place lets
    # the watershed module itself load, unchanged, with its own imports.
    _package = types.ModuleType("skimage.segmentation")
    _package.__path__ = [skimage.__path__[0] + "/segmentation"]
    sys.modules.setdefault("skimage.segmentation", _package)
    from skimage.segmentation._watershed import watershed
except ImportError as error:
    print(f"skimage_watershed.py: {error}", file=sys.stderr)
    sys.exit(77)


def main(args):
    if len(args) < 2 or len(args) % 2:
        sys.exit(__doc__)
    for source, target in zip(args[0::2], args[1::2]):
        image = np.load(source)
        if image.ndim != 2 or image.dtype != np.float64:
            sys.exit(f"{source}: expected a 2D float64 image, got {image.dtype} {image.shape}")
        np.save(target, watershed(image).astype(np.int32))


if __name__ == "__main__":
    main(sys.argv[1:])
