"""Checkpoints: safetensors weights with the configs that built the networks inside.

``<stem>.safetensors`` holds the generator tensors under ``G.`` (and, for a training
checkpoint, the discriminator under ``D.``); its metadata holds the ``GeneratorConfig``,
``DiscriminatorConfig`` and ``TrainConfig`` as JSON, the epoch and step, so loading needs
no flags. ``<stem>.train.pt`` holds what resuming needs besides weights (the Adam states):
plain tensors and numbers, readable with ``torch.load(weights_only=True)``.
Neither file can run code when loaded.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, safe_open, save_file
from torch import nn

from navviz.errors import NavvizError
from navviz.model.config import DiscriminatorConfig, GeneratorConfig, TrainConfig
from navviz.model.networks import PatchDiscriminator, UnetGenerator

FORMAT = "navviz-pix2pix/1"


class CheckpointError(NavvizError):
    """A checkpoint file is missing, unreadable or not a navviz model."""

    def __init__(self, path: Path | str, problem: str) -> None:
        self.path = Path(path)
        super().__init__(f"{self.path}: {problem}")


@dataclass(frozen=True)
class CheckpointInfo:
    """What a checkpoint's metadata says about it."""

    generator: GeneratorConfig
    discriminator: DiscriminatorConfig | None
    train: TrainConfig | None
    epoch: int  # epochs completed
    step: int  # optimizer steps completed
    extra: dict[str, Any]  # free-form provenance (sessions, wall time, losses)


def train_state_path(path: Path) -> Path:
    """Where the optimizer state of checkpoint ``path`` lives."""
    return path.with_suffix(".train.pt")


def save_checkpoint(path: Path | str, generator: UnetGenerator, *, discriminator: PatchDiscriminator | None = None,
                    train: TrainConfig | None = None, epoch: int = 0, step: int = 0,
                    extra: dict[str, Any] | None = None, half: bool = False,
                    train_state: dict[str, Any] | None = None) -> Path:
    """Write ``path`` (.safetensors); ``half`` stores float16 weights (for small shipped files)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tensors = _prefixed("G.", generator, half)
    meta = {"format": FORMAT, "generator_config": json.dumps(generator.cfg.to_dict()),
            "epoch": str(epoch), "step": str(step), "extra": json.dumps(extra or {})}
    if discriminator is not None:
        tensors.update(_prefixed("D.", discriminator, half))
        meta["discriminator_config"] = json.dumps(discriminator.cfg.to_dict())
    if train is not None:
        meta["train_config"] = json.dumps(train.to_dict())
    tmp = path.with_name(path.name + ".tmp")
    save_file(tensors, str(tmp), metadata=meta)
    tmp.chmod(0o644)  # safetensors writes 0600; a model file is meant to be shared
    tmp.replace(path)
    if train_state is not None:
        tmp_state = path.with_name(path.name + ".state.tmp")
        torch.save(train_state, tmp_state)
        tmp_state.replace(train_state_path(path))
    return path


def _prefixed(prefix: str, net: nn.Module, half: bool) -> dict[str, torch.Tensor]:
    out = {}
    for k, v in net.state_dict().items():
        v = v.detach().cpu()
        if half and v.is_floating_point():
            v = v.half()
        out[prefix + k] = v.contiguous().clone()
    return out


def read_info(path: Path | str) -> CheckpointInfo:
    """Parse a checkpoint's metadata (no tensors are read)."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(path, "missing checkpoint file")
    try:
        with safe_open(str(path), framework="pt") as f:
            meta = f.metadata() or {}
    except (SafetensorError, OSError) as exc:
        raise CheckpointError(path, f"not a readable safetensors file ({exc})") from None
    if meta.get("format") != FORMAT:
        raise CheckpointError(path, f"not a navviz model checkpoint (format {meta.get('format')!r}, want {FORMAT!r})")
    try:
        gen = GeneratorConfig.from_dict(json.loads(meta["generator_config"]))
        disc = (DiscriminatorConfig.from_dict(json.loads(meta["discriminator_config"]))
                if "discriminator_config" in meta else None)
        train = TrainConfig.from_dict(json.loads(meta["train_config"])) if "train_config" in meta else None
        return CheckpointInfo(gen, disc, train, int(meta.get("epoch", 0)), int(meta.get("step", 0)),
                              json.loads(meta.get("extra", "{}")))
    except (KeyError, ValueError, TypeError, AttributeError, RecursionError, NavvizError) as exc:
        raise CheckpointError(path, f"bad model metadata ({exc})") from None


def load_networks(path: Path | str) -> tuple[UnetGenerator, PatchDiscriminator | None, CheckpointInfo]:
    """Rebuild the generator (and the discriminator, if stored) from a checkpoint, float32 on CPU."""
    path = Path(path)
    info = read_info(path)
    try:
        tensors = load_file(str(path))
    except (SafetensorError, OSError, ValueError) as exc:
        raise CheckpointError(path, f"unreadable tensors ({exc})") from None
    gen = UnetGenerator(info.generator)
    _load_into(gen, tensors, "G.", path)
    disc = None
    if info.discriminator is not None:
        disc = PatchDiscriminator(info.discriminator)
        _load_into(disc, tensors, "D.", path)
    return gen, disc, info


def _load_into(net: nn.Module, tensors: dict[str, torch.Tensor], prefix: str, path: Path) -> None:
    state = {k[len(prefix):]: v for k, v in tensors.items() if k.startswith(prefix)}
    ref = net.state_dict()
    if set(state) != set(ref) or any(state[k].shape != ref[k].shape for k in ref):
        raise CheckpointError(path, f"{prefix[:-1]} tensors do not match the stored config")
    bad = [k for k, v in state.items() if v.is_floating_point() and not torch.isfinite(v).all()]
    if bad:
        raise CheckpointError(path, f"{prefix[:-1]} weights with NaN or infinite values ({len(bad)} tensors, "
                              f"first {prefix}{bad[0]}): the model would predict NaN")
    net.load_state_dict({k: v.to(ref[k].dtype) for k, v in state.items()})


def load_train_state(path: Path | str) -> dict[str, Any]:
    """The optimizer state saved beside checkpoint ``path`` (weights-only load)."""
    state_path = train_state_path(Path(path))
    if not state_path.is_file():
        raise CheckpointError(state_path, "missing training state (needed to resume)")
    try:
        return torch.load(state_path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises several types for corrupt or foreign files
        raise CheckpointError(state_path, f"unreadable training state ({exc})") from None
