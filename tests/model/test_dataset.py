"""The training variants: which inputs get offsets, how far, reproducibly."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from navviz.model import RECIPE_OFFSETS, RECIPES, InputError, ModelConfigError, PathDataset, SampleArrays
from navviz.model.preprocess import resize_mask, shift_horizontal


def _offsets(ds: PathDataset, epochs: int = 3) -> np.ndarray:
    out = []
    for e in range(epochs):
        ds.set_epoch(e)
        out += [(ds.sample(i).image_offset_px, ds.sample(i).instruction_offset_px) for i in range(len(ds))]
    return np.array(out)


def test_every_variant_is_registered():
    assert set(RECIPE_OFFSETS) == set(RECIPES) == {"basic", "rand_navi", "rand_per"}


def test_basic_never_shifts(samples):
    ds = PathDataset(samples, "basic", 0.2)
    assert not _offsets(ds).any()
    s = ds.sample(3)
    assert np.array_equal(s.image, samples.images[3]) and np.array_equal(s.instruction, samples.instructions[3])


def test_rand_navi_shifts_the_instruction_only(samples):
    ds = PathDataset(samples, "rand_navi", 0.2)
    off = _offsets(ds)
    assert not off[:, 0].any() and off[:, 1].any()
    for i in range(len(ds)):
        s = ds.sample(i)
        assert np.array_equal(s.image, samples.images[i]) and np.array_equal(s.mask, samples.masks[i])
        assert np.array_equal(s.instruction, shift_horizontal(samples.instructions[i], s.instruction_offset_px))


def test_rand_per_shifts_image_with_mask_and_instruction_independently(samples):
    ds = PathDataset(samples, "rand_per", 0.2)
    off = _offsets(ds)
    assert off[:, 0].any() and off[:, 1].any() and (off[:, 0] != off[:, 1]).any()
    max_px = round(0.2 * samples.input_hw[1])
    assert np.abs(off).max() <= max_px and np.abs(off).max() >= max_px - 2
    s = next(ds.sample(i) for i in range(len(ds)) if ds.sample(i).image_offset_px > 0)
    i = next(i for i in range(len(ds)) if ds.sample(i).image_offset_px > 0)
    d = s.image_offset_px
    assert np.array_equal(s.image[:, d:], samples.images[i][:, :-d])
    assert np.array_equal(s.mask[:, d:], samples.masks[i][:, :-d]) and not s.mask[:, :d].any()


def test_offsets_are_reproducible_and_change_per_epoch(samples):
    a, b = PathDataset(samples, "rand_per", 0.2, seed=5), PathDataset(samples, "rand_per", 0.2, seed=5)
    assert np.array_equal(_offsets(a), _offsets(b))
    a.set_epoch(0)
    e0 = [a.sample(i).image_offset_px for i in range(len(a))]
    a.set_epoch(1)
    assert e0 != [a.sample(i).image_offset_px for i in range(len(a))]


def test_tensors_are_scaled(samples):
    x, y = PathDataset(samples, "basic")[0]
    assert x.shape == (6, *samples.input_hw) and x.dtype == torch.float32
    assert float(x.min()) >= -1.0 and float(x.max()) <= 1.0
    assert set(torch.unique(y).tolist()) <= {-1.0, 1.0}


def test_shift_round_trip_keeps_the_overlap():
    a = np.arange(5 * 10, dtype=np.uint8).reshape(5, 10)
    assert np.array_equal(shift_horizontal(a, -3)[:, :7], a[:, 3:])
    assert np.array_equal(shift_horizontal(a, 3)[:, :3], np.repeat(a[:, :1], 3, 1))


def test_resize_mask_keeps_majority():
    m = np.zeros((40, 80), bool)
    m[:, :40] = True
    r = resize_mask(m, (10, 20))
    assert r.dtype == np.uint8 and r[:, :10].all() and not r[:, 10:].any()


def test_bad_inputs_are_refused(samples):
    with pytest.raises(ModelConfigError):
        PathDataset(samples, "rand_everything")
    with pytest.raises(InputError):
        SampleArrays(samples.images, samples.instructions[:, :8], samples.masks)


def test_flip_mirrors_all_three_together(samples):
    ds = PathDataset(samples, "basic", 0.2, flip_prob=0.5)
    flips = [ds.sample(i).flipped for i in range(len(ds))]
    assert any(flips) and not all(flips)
    i = flips.index(True)
    s = ds.sample(i)
    assert np.array_equal(s.image, samples.images[i][:, ::-1])
    assert np.array_equal(s.instruction, samples.instructions[i][:, ::-1])
    assert np.array_equal(s.mask, samples.masks[i][:, ::-1])


def test_oversample_turns_repeats_only_bending_paths() -> None:
    from navviz.model.dataset import SampleArrays, oversample_turns, turning_samples

    h, w = 32, 64
    masks = np.zeros((3, h, w), np.uint8)
    masks[0, 10:, 28:36] = 1  # straight ahead
    masks[1, 24:, 28:36] = 1  # bends left: bottom at the centre, upper part far left
    masks[1, 10:24, 4:12] = 1
    masks[2, 10:, 30:38] = 1  # straight, slightly off centre
    images = np.zeros((3, h, w, 3), np.uint8)
    samples = SampleArrays(images, images.copy(), masks)
    assert turning_samples(samples).tolist() == [False, True, False]
    out = oversample_turns(samples, 4)
    assert len(out) == 3 + 3 and (np.asarray(out.masks)[3:] == masks[1]).all()
    assert len(oversample_turns(samples, 1)) == 3


def test_along_offsets_move_the_instruction_vertically_and_leave_old_draws_alone(samples):
    """``along_offset_rate``: the instruction of rand_navi also moves along the route (rows),
    within [-a H, a H]; the horizontal offsets and flips are the ones drawn without it, and
    ``basic`` never moves."""
    from navviz.model.preprocess import shift_vertical

    plain = PathDataset(samples, "rand_navi", 0.2, seed=3, flip_prob=0.5)
    along = PathDataset(samples, "rand_navi", 0.2, seed=3, flip_prob=0.5, along_offset_rate=0.2)
    max_px = round(0.2 * samples.input_hw[0])
    seen = []
    for i in range(len(along)):
        a, p = along.sample(i), plain.sample(i)
        assert (a.instruction_offset_px, a.flipped) == (p.instruction_offset_px, p.flipped) and p.instruction_along_px == 0
        assert abs(a.instruction_along_px) <= max_px
        assert np.array_equal(a.instruction, shift_vertical(p.instruction, a.instruction_along_px))
        assert np.array_equal(a.image, p.image) and np.array_equal(a.mask, p.mask)
        seen.append(a.instruction_along_px)
    assert len(set(seen)) > 1 and any(seen)
    d = next(v for v in seen if v > 0)
    k = seen.index(d)
    a, p = along.sample(k), plain.sample(k)
    assert np.array_equal(a.instruction[d:], p.instruction[:-d]) and (a.instruction[:d] == p.instruction[:1]).all()
    assert not any(PathDataset(samples, "basic", 0.2, along_offset_rate=0.2).sample(i).instruction_along_px
                   for i in range(len(samples)))
    with pytest.raises(ModelConfigError):
        PathDataset(samples, "rand_navi", 0.2, along_offset_rate=0.5)
