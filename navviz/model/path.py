"""From the predictor's path probability to the path the vehicle can drive: one region.

The generator scores every pixel on its own, so a thresholded output can hold small
islands far from the vehicle (a patch of sky-line, a strip of pavement across a
junction). A path is what the vehicle drives into, so ``path_mask`` keeps only the one
connected region that the vehicle enters: the component with the most pixels in the
bottom band of the image (the vehicle sits just below it). All path metrics, the
instruction-compliance probes, the UI's centre line and the Rerun export use it, so they
agree on what "the predicted path" is.
"""

from __future__ import annotations

import cv2
import numpy as np

PATH_THRESHOLD = 0.5  # path probability above which a pixel is path
BOTTOM_BAND = 0.25  # share of the image rows, from the bottom, where the vehicle's region is looked for


def path_mask(prob: np.ndarray, threshold: float = PATH_THRESHOLD, bottom_band: float = BOTTOM_BAND) -> np.ndarray:
    """(H, W) bool: pixels of ``prob`` (H, W) above ``threshold`` in the region the vehicle enters.

    That region is the 8-connected component with the most pixels in the bottom
    ``bottom_band`` of the rows; when no component reaches the band, the largest one
    (a path cut short right in front of the vehicle still shows). Empty stays empty.
    """
    prob = np.asarray(prob)
    if prob.ndim != 2:
        raise ValueError(f"path_mask: expected an (H, W) probability, got shape {prob.shape}")
    if not 0.0 < bottom_band <= 1.0:
        raise ValueError(f"path_mask: bottom_band must lie in (0, 1], got {bottom_band}")
    above = np.ascontiguousarray(prob > threshold, dtype=np.uint8)
    # plain labelling: 0.2 ms on a 314x648 frame, the WithStats variant 1.1 ms (it runs per redraw)
    n, labels = cv2.connectedComponents(above, connectivity=8)
    if n <= 2:  # background only, or one component: nothing to choose
        return above.astype(bool)
    top = int(np.floor(prob.shape[0] * (1.0 - bottom_band)))
    in_band = np.bincount(labels[top:].ravel(), minlength=n)
    in_band[0] = 0
    if in_band.max() == 0:
        in_band = np.bincount(labels.ravel(), minlength=n)  # areas
        in_band[0] = 0
    return labels == int(in_band.argmax())
