"""The path model: a pix2pix-style cGAN from (camera image, instruction) to the path.

Configs (``GeneratorConfig``, ``DiscriminatorConfig``, ``TrainConfig``), the networks,
the dataset with the training variants, training (single process or DDP), checkpoints,
the ``Predictor``, and the weights shipped in ``navviz/weights``.
"""

from __future__ import annotations

from pathlib import Path

from navviz.errors import NavvizError
from navviz.model.checkpoint import CheckpointError, CheckpointInfo, load_networks, read_info, save_checkpoint
from navviz.model.config import (
    VARIANTS,
    DiscriminatorConfig,
    GeneratorConfig,
    ModelConfigError,
    TrainConfig,
    Variant,
    unet_256,
)
from navviz.model.dataset import VARIANT_OFFSETS, PathDataset, Sample, SampleArrays
from navviz.model.networks import build_discriminator, build_generator, count_parameters
from navviz.model.predictor import Predictor
from navviz.model.preprocess import InputError
from navviz.model.train import TrainResult, train

WEIGHTS_DIR = Path(__file__).resolve().parent.parent / "weights"
# The shipped models: the three variants and the L1-only baseline (rand_per data, no GAN term).
SHIPPED = ("basic", "rand_navi", "rand_per", "l1_only")
# The variant the UI opens with: the one that holds up best under localization error.
DEFAULT_VARIANT = "rand_per"


def shipped_weights(variant: str = DEFAULT_VARIANT) -> Path:
    """Path of the shipped generator ``navviz/weights/<variant>.safetensors``."""
    if variant not in SHIPPED:
        raise NavvizError(f"no shipped model {variant!r}; choose one of {SHIPPED}")
    path = WEIGHTS_DIR / f"{variant}.safetensors"
    if not path.is_file():
        raise CheckpointError(path, "shipped weights missing (run `python -m navviz.model.ship` to make them)")
    return path


__all__ = [
    "DEFAULT_VARIANT", "SHIPPED", "VARIANTS", "VARIANT_OFFSETS", "WEIGHTS_DIR", "CheckpointError",
    "CheckpointInfo", "DiscriminatorConfig", "GeneratorConfig", "InputError", "ModelConfigError", "PathDataset",
    "Predictor", "Sample", "SampleArrays", "TrainConfig", "TrainResult", "Variant", "build_discriminator",
    "build_generator", "count_parameters", "load_networks", "read_info", "save_checkpoint", "shipped_weights",
    "train", "unet_256",
]
