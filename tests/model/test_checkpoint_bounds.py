"""A checkpoint is untrusted input: metadata that would make torch or cv2 allocate terabytes
is refused before any network is built, and NaN / infinite weights are refused at load."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch
from safetensors import safe_open
from safetensors.torch import load_file, save_file

from navviz.model.checkpoint import CheckpointError, load_networks, read_info, save_checkpoint
from navviz.model.config import GeneratorConfig
from navviz.model.networks import UnetGenerator


@pytest.fixture
def ckpt(tmp_path: Path) -> Path:
    return save_checkpoint(tmp_path / "g.safetensors", UnetGenerator(GeneratorConfig((32, 32), ngf=4, depth=3,
                                                                                      dropout_blocks=1)))


def _rewrite(path: Path, edit_config=None, edit_tensors=None) -> Path:  # noqa: ANN001
    with safe_open(str(path), framework="pt") as f:
        meta = dict(f.metadata())
    tensors = load_file(str(path))
    if edit_config:
        cfg = json.loads(meta["generator_config"])
        edit_config(cfg)
        meta["generator_config"] = json.dumps(cfg)
    if edit_tensors:
        edit_tensors(tensors)
    out = path.with_name("bad.safetensors")
    save_file(tensors, str(out), metadata=meta)
    return out


@pytest.mark.parametrize("key,value", [
    ("ngf", 100000), ("input_hw", [65536, 131072]), ("depth", 40), ("in_channels", 10**6),
    ("ngf", "64"), ("ngf", 6.5), ("ngf", True), ("input_hw", "ab"), ("dropout_at_inference", "no"),
])
def test_unbounded_or_mistyped_metadata_is_refused(ckpt: Path, key: str, value: object) -> None:
    bad = _rewrite(ckpt, edit_config=lambda c: c.__setitem__(key, value))
    with pytest.raises(CheckpointError, match="bad model metadata"):
        read_info(bad)
    with pytest.raises(CheckpointError):
        load_networks(bad)


@pytest.mark.parametrize("value", [float("nan"), float("inf")])
def test_non_finite_weights_are_refused(ckpt: Path, value: float) -> None:
    def poison(t: dict) -> None:
        name = next(k for k, v in t.items() if v.is_floating_point() and v.numel() > 1)
        t[name] = t[name].clone()
        t[name].view(-1)[0] = value
    bad = _rewrite(ckpt, edit_tensors=poison)
    with pytest.raises(CheckpointError, match="NaN or infinite"):
        load_networks(bad)
    gen, _, _ = load_networks(ckpt)  # the untouched file loads
    assert all(torch.isfinite(p).all() for p in gen.parameters())
