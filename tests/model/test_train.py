"""Training: the loss falls, runs are reproducible, resume matches an uninterrupted run."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from navviz.model import DiscriminatorConfig, GeneratorConfig, ModelConfigError, Predictor, TrainConfig, train
from navviz.model.checkpoint import load_networks, load_train_state, read_info

GEN = GeneratorConfig((32, 64), ngf=8, depth=5, dropout_blocks=1)
DISC = DiscriminatorConfig(ndf=8, n_layers=2)


def _l1_of(generator_path, samples) -> float:
    """Mean |prob - mask| of a generator over the samples (eval mode)."""
    pred = Predictor.load(generator_path)
    prob = pred.predict_batch(list(samples.images), list(samples.instructions))
    return float(np.abs(prob - samples.masks).mean())


def test_a_few_steps_reduce_the_loss(samples, tmp_path):
    cfg = TrainConfig(variant="basic", epochs=15, epochs_decay=0, batch_size=6, seed=1)
    before = _l1_of(train(samples, GEN, TrainConfig(epochs=1, epochs_decay=0, max_steps=1, lr=1e-12),
                          tmp_path / "init", disc_cfg=DISC, progress=False).generator, samples)
    res = train(samples, GEN, cfg, tmp_path / "run", disc_cfg=DISC, progress=False)
    assert res.epochs == 15 and res.steps == 15 * 4
    first, last = res.epoch_losses[0], res.epoch_losses[-1]
    assert last["G_L1"] < 0.8 * first["G_L1"]
    assert {"D", "G_GAN", "G_L1"} <= set(last)
    assert _l1_of(res.generator, samples) < 0.8 * before


def test_l1_only_trains_no_discriminator(samples, tmp_path):
    res = train(samples, GEN, TrainConfig(gan_weight=0.0, epochs=2, epochs_decay=0, batch_size=6), tmp_path,
                progress=False)
    assert set(res.epoch_losses[-1]) == {"G_L1"}
    assert read_info(res.checkpoint).discriminator is None


def test_same_seed_same_weights_and_resume_matches(samples, tmp_path):
    cfg = TrainConfig(variant="rand_per", epochs=2, epochs_decay=2, batch_size=6, seed=3)
    full = train(samples, GEN, cfg, tmp_path / "full", disc_cfg=DISC, progress=False)
    again = train(samples, GEN, cfg, tmp_path / "again", disc_cfg=DISC, progress=False)
    # stop after 2 of 4 epochs, then resume from that checkpoint to the end
    half_cfg = TrainConfig(variant="rand_per", epochs=2, epochs_decay=2, batch_size=6, seed=3, max_steps=8)
    half = train(samples, GEN, half_cfg, tmp_path / "half", disc_cfg=DISC, progress=False)
    assert half.epochs == 2
    assert "opt_G" in load_train_state(half.checkpoint)
    rest = train(samples, GEN, cfg, tmp_path / "rest", disc_cfg=DISC, resume=half.checkpoint, progress=False)
    assert rest.epochs == 4 and rest.steps == full.steps
    ref = load_networks(full.checkpoint)
    for other in (again, rest):
        got = load_networks(other.checkpoint)
        for a, b in ((ref[0], got[0]), (ref[1], got[1])):
            for (k, va), vb in zip(a.state_dict().items(), b.state_dict().values()):
                assert torch.equal(va, vb), k


def test_lr_schedule_is_constant_then_linear():
    cfg = TrainConfig(epochs=3, epochs_decay=3)
    assert [round(cfg.lr_factor(e), 4) for e in range(6)] == [1.0, 1.0, 1.0, 0.75, 0.5, 0.25]


def test_mismatched_sizes_are_refused(samples, tmp_path):
    with pytest.raises(ModelConfigError):
        train(samples, GeneratorConfig((64, 64), ngf=4, depth=5), TrainConfig(), tmp_path, progress=False)
    with pytest.raises(ModelConfigError):
        TrainConfig(variant="fancy")


def test_bce_reconstruction_trains_and_is_logged(samples, tmp_path):
    cfg = TrainConfig(recon_loss="bce", epochs=3, epochs_decay=0, batch_size=6, lr=1e-3)
    res = train(samples, GEN, cfg, tmp_path, disc_cfg=DISC, progress=False)
    first, last = res.epoch_losses[0], res.epoch_losses[-1]
    assert {"G_BCE", "G_L1", "D", "G_GAN"} <= set(last) and last["G_BCE"] < first["G_BCE"]
    assert read_info(res.checkpoint).train.recon_loss == "bce"
