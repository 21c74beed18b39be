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
    cfg = TrainConfig(recipe="basic", epochs=15, epochs_decay=0, batch_size=6, seed=1)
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
    cfg = TrainConfig(recipe="rand_per", epochs=2, epochs_decay=2, batch_size=6, seed=3)
    full = train(samples, GEN, cfg, tmp_path / "full", disc_cfg=DISC, progress=False)
    again = train(samples, GEN, cfg, tmp_path / "again", disc_cfg=DISC, progress=False)
    # stop after 2 of 4 epochs, then resume from that checkpoint to the end
    half_cfg = TrainConfig(recipe="rand_per", epochs=2, epochs_decay=2, batch_size=6, seed=3, max_steps=8)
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
        TrainConfig(recipe="fancy")


def test_bce_reconstruction_trains_and_is_logged(samples, tmp_path):
    cfg = TrainConfig(recon_loss="bce", epochs=3, epochs_decay=0, batch_size=6, lr=1e-3)
    res = train(samples, GEN, cfg, tmp_path, disc_cfg=DISC, progress=False)
    first, last = res.epoch_losses[0], res.epoch_losses[-1]
    assert {"G_BCE", "G_L1", "D", "G_GAN"} <= set(last) and last["G_BCE"] < first["G_BCE"]
    assert read_info(res.checkpoint).train.recon_loss == "bce"


def test_reconstruction_loss_weights_rows_by_hand():
    from navviz.model.train import reconstruction_loss

    z = torch.tensor([[[[0.0, 1.0], [-2.0, 0.5]]]])  # (1, 1, 2, 2): two rows
    y = torch.tensor([[[[1.0, -1.0], [-1.0, 1.0]]]])
    err = np.abs(np.tanh(z.numpy()) - y.numpy())[0, 0]
    w = np.array([1.0, 3.0]) / 2.0  # normalised to mean 1
    l1 = reconstruction_loss(z, y, TrainConfig(row_weight=(1.0, 3.0)))
    assert float(l1) == pytest.approx(float((err * w[:, None]).mean()), rel=1e-6)
    assert float(reconstruction_loss(z, y, TrainConfig())) == pytest.approx(float(err.mean()), rel=1e-6)
    t, p = (y.numpy()[0, 0] + 1) / 2, 1 / (1 + np.exp(-2 * z.numpy()[0, 0]))
    bce = -(t * np.log(p) + (1 - t) * np.log(1 - p))
    got = reconstruction_loss(z, y, TrainConfig(recon_loss="bce", row_weight=(1.0, 3.0)))
    assert float(got) == pytest.approx(float((bce * w[:, None]).mean()), rel=1e-5)


def test_row_weights_of_wrong_length_are_refused(samples, tmp_path):
    cfg = TrainConfig(epochs=1, epochs_decay=0, batch_size=6, row_weight=(1.0, 2.0))
    with pytest.raises(ModelConfigError, match="row_weight has 2 rows"):
        train(samples, GEN, cfg, tmp_path, disc_cfg=DISC, progress=False)
    with pytest.raises(ModelConfigError, match="must be > 0"):
        TrainConfig(row_weight=(1.0, 0.0))


def test_weighted_run_stores_its_row_weights(samples, tmp_path):
    weights = tuple(float(1 + r) for r in range(GEN.input_hw[0]))
    cfg = TrainConfig(recon_loss="bce", epochs=2, epochs_decay=0, batch_size=6, lr=1e-3, row_weight=weights)
    res = train(samples, GEN, cfg, tmp_path, disc_cfg=DISC, progress=False)
    assert res.epoch_losses[-1]["G_BCE"] < res.epoch_losses[0]["G_BCE"]
    assert read_info(res.checkpoint).train.row_weight == weights


def test_ground_row_weight_grows_towards_the_horizon():
    from factories import tiny_calibration

    from navviz.labels.projection import pixel_ground_xy
    from navviz.model.dataset import ground_row_weight

    calib = tiny_calibration(64, 96)
    w = np.array(ground_row_weight(calib, (32, 64), ref_m=2.0, max_weight=5.0))
    hit = pixel_ground_xy(calib)[2][:, 48]
    first_ground = int(np.argmax(hit)) // 2 + 1  # first network row wholly on the ground
    assert len(w) == 32 and np.all(w >= 1.0) and np.all(w <= 5.0)
    assert np.all(w[: max(int(np.argmax(hit)) // 2, 0)] == 1.0)  # sky rows: no path can be there
    ground = w[first_ground:]
    assert np.all(np.diff(ground) <= 1e-9) and ground[0] > ground[-1]  # farther rows weigh more
