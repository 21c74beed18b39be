"""``path_mask``: the thresholded path keeps only the region the vehicle drives into."""

from __future__ import annotations

import numpy as np
import pytest

from navviz.evaluate.metrics import cover_rate
from navviz.model.path import path_mask


def _prob(h: int = 40, w: int = 60) -> np.ndarray:
    return np.zeros((h, w), np.float32)


def test_island_far_from_the_vehicle_is_dropped() -> None:
    prob = _prob()
    prob[20:, 25:35] = 0.9  # the road ahead, from the bottom edge up
    prob[2:6, 50:58] = 0.8  # an island near the top-right corner
    mask = path_mask(prob)
    assert mask[20:, 25:35].all()
    assert not mask[2:6, 50:58].any()
    assert mask.sum() == 20 * 10


def test_island_moves_the_centre_line_off_the_real_path_until_dropped() -> None:
    real = np.zeros((40, 60), bool)
    real[4:, 24:36] = True
    prob = _prob()
    prob[4:, 26:34] = 0.9
    prob[4:10, 50:60] = 0.9  # drags the mean column of rows 4-9 to the right
    assert cover_rate(prob > 0.5, real) < 1.0
    assert cover_rate(path_mask(prob), real) == 1.0


def test_of_two_regions_at_the_bottom_the_one_deeper_in_the_band_wins() -> None:
    prob = _prob()
    prob[10:, 5:15] = 0.9  # 30 rows; 10 of them in the bottom quarter, 10 wide
    prob[36:, 40:44] = 0.9  # a sliver at the bottom edge: 4 rows x 4
    mask = path_mask(prob)
    assert mask[10:, 5:15].all() and not mask[:, 40:44].any()


def test_without_a_region_in_the_band_the_largest_is_kept() -> None:
    prob = _prob()
    prob[2:8, 2:8] = 0.9  # 36 px
    prob[10:20, 30:40] = 0.9  # 100 px, still above the bottom quarter
    mask = path_mask(prob)
    assert mask.sum() == 100 and mask[10:20, 30:40].all()


def test_threshold_and_diagonal_connection() -> None:
    prob = _prob()
    prob[30:, 10:20] = 0.6
    prob[29, 20] = 0.6  # touches the region only at a corner: 8-connected, kept
    prob[5:8, 40:45] = 0.4  # below the threshold
    assert path_mask(prob)[29, 20]
    assert not path_mask(prob, threshold=0.7).any()
    assert path_mask(prob).sum() == 101


def test_empty_and_bad_input() -> None:
    assert not path_mask(_prob()).any()
    with pytest.raises(ValueError, match="shape"):
        path_mask(np.zeros((2, 3, 4)))
    with pytest.raises(ValueError, match="bottom_band"):
        path_mask(_prob(), bottom_band=0.0)
