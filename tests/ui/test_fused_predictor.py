"""The predictor's inference copy (BatchNorm folded into the convolutions, channels-last)
gives the plain eval forward of the generator, and leaves the generator itself alone."""

from __future__ import annotations

import copy

import numpy as np
import torch

from navviz.model import GeneratorConfig, Predictor, build_generator, shipped_weights
from navviz.model.checkpoint import load_networks
from navviz.model.predictor import fold_batchnorm
from navviz.model.preprocess import network_input, resize_rgb


def _generator_with_statistics(cfg: GeneratorConfig, seed: int = 0) -> torch.nn.Module:
    """Non-trivial BatchNorm running statistics and affine terms (as after training)."""
    torch.manual_seed(seed)
    g = build_generator(cfg)
    with torch.no_grad():
        for _ in range(3):
            g(torch.randn(4, cfg.in_channels, *cfg.input_hw) * 0.7)
        for m in g.modules():
            if isinstance(m, torch.nn.BatchNorm2d):
                m.weight.mul_(torch.empty_like(m.weight).uniform_(0.5, 1.5))
                m.bias.add_(torch.randn_like(m.bias) * 0.1)
    return g


def _plain(g: torch.nn.Module, x: np.ndarray) -> np.ndarray:
    ref = copy.deepcopy(g).eval()
    with torch.no_grad():
        return ref(torch.from_numpy(x)).numpy()


def test_folded_forward_equals_the_plain_eval_forward() -> None:
    cfg = GeneratorConfig((64, 128), ngf=16, depth=6)  # the shipped architecture
    g = _generator_with_statistics(cfg)
    before = {k: v.clone() for k, v in g.state_dict().items()}
    p = Predictor(g)
    x = np.random.default_rng(0).uniform(-1, 1, (3, 6, 64, 128)).astype(np.float32)
    want = _plain(g, x)
    got = p.forward(x)
    assert got.shape == want.shape == (3, 1, 64, 128)
    assert np.abs(got - want).max() < 1e-4
    assert not any(isinstance(m, torch.nn.BatchNorm2d) for m in fold_batchnorm(g).modules())
    assert all(torch.equal(before[k], v) for k, v in g.state_dict().items()), "the generator is untouched"
    assert any(isinstance(m, torch.nn.BatchNorm2d) for m in g.modules())


def test_predict_batch_equals_the_plain_pipeline_on_shipped_weights() -> None:
    gen, _, _ = load_networks(shipped_weights("rand_navi"))
    p = Predictor(gen)
    rng = np.random.default_rng(1)
    image = rng.integers(0, 255, (314, 648, 3), dtype=np.uint8)
    insts = [rng.integers(0, 255, (256, 256, 3), dtype=np.uint8) for _ in range(3)]
    got = p.predict_batch([image] * 3, insts)  # one image repeated: resized once
    x = np.stack([network_input(resize_rgb(image, (64, 128)), resize_rgb(i, (64, 128))) for i in insts])
    out = (_plain(gen, x)[:, 0] + 1.0) * 0.5
    import cv2

    want = np.stack([np.clip(cv2.resize(o, (648, 314), interpolation=cv2.INTER_LINEAR), 0, 1) for o in out])
    assert got.shape == (3, 314, 648) and got.dtype == np.float32
    assert np.abs(got - want).max() < 1e-4
    assert np.abs(p.predict(image, insts[1]) - got[1]).max() < 1e-5
