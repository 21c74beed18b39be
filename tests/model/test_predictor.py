"""Predictor: save/load round trip, image-resolution output, batching, thread safety."""

from __future__ import annotations

import threading

import numpy as np
import pytest
import torch

from navviz.errors import NavvizError
from navviz.model import (
    DEFAULT_VARIANT,
    SHIPPED,
    CheckpointError,
    GeneratorConfig,
    InputError,
    Predictor,
    build_generator,
    read_info,
    save_checkpoint,
    shipped_weights,
)
from navviz.model.checkpoint import load_networks

CFG = GeneratorConfig((32, 64), ngf=8, depth=5, dropout_blocks=1)


def _trained_like_generator(seed: int = 0):
    """A generator with non-trivial BatchNorm statistics (a few train-mode forwards)."""
    torch.manual_seed(seed)
    g = build_generator(CFG)
    with torch.no_grad():
        for _ in range(3):
            g(torch.randn(4, 6, 32, 64))
    return g


def _inputs(rng, n=3, hw=(94, 200)):
    images = [rng.integers(0, 255, (*hw, 3), dtype=np.uint8) for _ in range(n)]
    instructions = [rng.integers(0, 255, (48, 48, 3), dtype=np.uint8) for _ in range(n)]
    return images, instructions


def test_save_load_round_trip_gives_identical_outputs(tmp_path):
    g = _trained_like_generator()
    path = save_checkpoint(tmp_path / "g.safetensors", g, extra={"note": "test"})
    a, b = Predictor(g), Predictor.load(path)
    assert read_info(path).generator == CFG and read_info(path).extra == {"note": "test"}
    images, instructions = _inputs(np.random.default_rng(0))
    pa, pb = a.predict_batch(images, instructions), b.predict_batch(images, instructions)
    assert np.array_equal(pa, pb)
    assert pa.shape == (3, 94, 200) and pa.dtype == np.float32 and 0.0 <= pa.min() and pa.max() <= 1.0


def test_half_precision_file_is_close_and_smaller(tmp_path):
    g = _trained_like_generator()
    full = save_checkpoint(tmp_path / "f.safetensors", g)
    half = save_checkpoint(tmp_path / "h.safetensors", g, half=True)
    assert half.stat().st_size < 0.6 * full.stat().st_size
    images, instructions = _inputs(np.random.default_rng(1))
    diff = np.abs(Predictor.load(full).predict_batch(images, instructions)
                  - Predictor.load(half).predict_batch(images, instructions))
    assert diff.max() < 0.02


def test_predict_is_deterministic_and_matches_the_batch():
    p = Predictor(_trained_like_generator())
    images, instructions = _inputs(np.random.default_rng(2))
    batch = p.predict_batch(images, instructions)
    single = p.predict(images[1], instructions[1])
    assert np.allclose(single, batch[1], atol=1e-5)
    assert np.array_equal(single, p.predict(images[1], instructions[1]))


def test_dropout_at_inference_samples_differently():
    p = Predictor(_trained_like_generator(), dropout=True)
    images, instructions = _inputs(np.random.default_rng(3), n=1)
    assert not np.array_equal(p.predict(images[0], instructions[0]), p.predict(images[0], instructions[0]))


def test_threads_get_the_same_answers_as_serial_calls():
    p = Predictor(_trained_like_generator())
    images, instructions = _inputs(np.random.default_rng(4), n=6)
    want = [p.predict(im, ins) for im, ins in zip(images, instructions)]
    got: dict[int, np.ndarray] = {}

    def work(k: int) -> None:
        for _ in range(3):
            got[k] = p.predict(images[k], instructions[k])

    threads = [threading.Thread(target=work, args=(k,)) for k in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert all(np.array_equal(got[k], want[k]) for k in range(6))


def test_bad_inputs_and_files_raise_clear_errors(tmp_path):
    p = Predictor(_trained_like_generator())
    with pytest.raises(InputError, match="uint8"):
        p.predict(np.zeros((10, 10, 3), np.float32), np.zeros((8, 8, 3), np.uint8))
    with pytest.raises(CheckpointError, match="missing"):
        Predictor.load(tmp_path / "nope.safetensors")
    junk = tmp_path / "junk.safetensors"
    junk.write_bytes(b"not a model")
    with pytest.raises(CheckpointError, match="junk.safetensors"):
        load_networks(junk)


def test_shipped_weights_load_and_are_small():
    assert DEFAULT_VARIANT in SHIPPED
    for variant in SHIPPED:
        path = shipped_weights(variant)
        assert path.stat().st_size < 8_000_000
        info = read_info(path)
        assert info.train is not None and info.extra["model"] == variant
        pred = Predictor.load(path)
        out = pred.predict(np.zeros((60, 120, 3), np.uint8), np.zeros((40, 40, 3), np.uint8))
        assert out.shape == (60, 120)
    with pytest.raises(NavvizError, match="no shipped model"):
        shipped_weights("fancy")


def test_checkpoints_written_before_the_recipe_rename_still_load(tmp_path):
    """``TrainConfig.variant`` became ``recipe``: the shipped weights (written before) keep
    the old key in their metadata and load with the recipe they were trained with."""
    import json

    from safetensors import safe_open

    from navviz.model import RECIPES
    from navviz.model.ship import ABLATION_OF

    for name in SHIPPED:
        path = shipped_weights(name)
        with safe_open(str(path), "np") as f:
            stored = json.loads(f.metadata()["train_config"])
        assert "variant" in stored and "recipe" not in stored  # the old spelling, as shipped
        info = read_info(path)
        want = ABLATION_OF[name][0] if name in ABLATION_OF else name
        assert info.train.recipe == stored["variant"] == want and want in RECIPES
    # a new checkpoint carries the new key and reads back the same
    from navviz.model import GeneratorConfig, TrainConfig, build_generator, save_checkpoint

    cfg = TrainConfig(recipe="rand_per")
    ckpt = save_checkpoint(tmp_path / "new.safetensors", build_generator(GeneratorConfig((32, 64), ngf=4, depth=5)),
                           train=cfg)
    assert read_info(ckpt).train == cfg


def test_an_ensemble_predicts_the_mean_of_its_members_and_rejects_a_mix_of_sizes():
    from navviz.model import MeanPredictor

    rng = np.random.default_rng(3)
    images, instructions = _inputs(rng)
    a, b = Predictor(_trained_like_generator(0)), Predictor(_trained_like_generator(1))
    pa, pb = a.predict_batch(images, instructions), b.predict_batch(images, instructions)
    assert np.abs(pa - pb).mean() > 1e-3  # two different networks
    mean = MeanPredictor([a, b]).predict_batch(images, instructions)
    assert mean.shape == pa.shape and mean.dtype == np.float32
    np.testing.assert_allclose(mean, (pa + pb) / 2, atol=2e-3)  # bilinear upsampling is linear; clip is a no-op here
    np.testing.assert_allclose(MeanPredictor([a]).predict_batch(images, instructions), pa, atol=1e-6)
    with pytest.raises(InputError, match="at least one"):
        MeanPredictor([])
    other = Predictor(build_generator(GeneratorConfig((64, 128), ngf=4, depth=5)))
    with pytest.raises(InputError, match="different input sizes"):
        MeanPredictor([a, other])


def test_the_procedural_network_and_the_ensemble_ship_by_name():
    from navviz.frame import Predictors
    from navviz.model import ENSEMBLES, MODELS, SHIPPED_PROC, MeanPredictor

    for name in SHIPPED_PROC:  # rand_navi_proc: rand_navi's recipe on the procedural worlds
        info = read_info(shipped_weights(name))
        assert info.extra["model"] == name and info.extra["layout"] == "proc-v1" and info.train.recipe == "rand_navi"
        assert f"--as {name}" in info.extra["command"]
    preds = Predictors()
    assert set(MODELS) <= set(preds.names())
    for name, members in ENSEMBLES.items():
        ens = preds.model(name)
        assert isinstance(ens, MeanPredictor) and ens.members == tuple(preds.model(m) for m in members)  # shared
        with pytest.raises(NavvizError, match="is an ensemble"):
            shipped_weights(name)
