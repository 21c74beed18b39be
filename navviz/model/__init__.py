"""The path model: a pix2pix-style cGAN from (camera image, instruction) to the path.

Configs (``GeneratorConfig``, ``DiscriminatorConfig``, ``TrainConfig``), the networks,
the dataset with the training recipes (the paper's variants), training (single process or DDP), checkpoints,
the ``Predictor``, and the weights shipped in ``navviz/weights``.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Any

from navviz.errors import NavvizError
from navviz.model.config import (
    RECIPES,
    DiscriminatorConfig,
    GeneratorConfig,
    ModelConfigError,
    Recipe,
    TrainConfig,
    unet_256,
)

# Everything that needs torch is imported on first use (PEP 562), so ``import navviz.cli``
# and the configs stay light: every ``navviz`` command would otherwise pay torch's import.
# No name here may be a submodule's name: importing ``navviz.model.train`` sets the package
# attribute ``train`` to the module, so the function is ``navviz.model.train.train``.
_LAZY = {
    "CheckpointError": "checkpoint", "CheckpointInfo": "checkpoint", "load_networks": "checkpoint",
    "read_info": "checkpoint", "save_checkpoint": "checkpoint",
    "RECIPE_OFFSETS": "dataset", "PathDataset": "dataset", "Sample": "dataset", "SampleArrays": "dataset",
    "build_discriminator": "networks", "build_generator": "networks", "count_parameters": "networks",
    "Predictor": "predictor", "MeanPredictor": "predictor", "InputError": "preprocess", "TrainResult": "train",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(f"navviz.model.{_LAZY[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'navviz.model' has no attribute {name!r}")


WEIGHTS_DIR = Path(__file__).resolve().parent.parent / "weights"
# The model names, in one place: the shipped models are the three training recipes (the
# paper's variants) and two ablations without the GAN term (l1_only: the paper's L1 on
# rand_per data; bce_only: basic's settings). The baselines that are not networks
# (geometric, ...) are named in navviz.frame.predictors.
# (l1_only: L1 alone, no GAN term, on rand_per data -- an ablation of the paper's cGAN + L1, not
# the paper's recipe; bce_only: basic's settings without the GAN term).
ABLATIONS = ("l1_only", "bce_only")  # generators without the GAN (navviz.model.ship.ABLATION_OF says how)
# The paper's own training settings (cGAN + 100 L1 at lr 2e-4), trainable (navviz.model.ship.PAPER_RECIPES), not shipped yet.
TRAINABLE_ONLY = ("paper",)
# Trivial baselines: predictors that need no weights (navviz.model.baselines), beside every model.
TRIVIAL_BASELINES = ("all_path", "blank_instruction", "lane_keep")
SHIPPED = ("basic", "rand_navi", "rand_per", *ABLATIONS)
# The variant the UI opens with: the one that holds up best under localization error.
# Measured on the test drive (reports/test_0.md): rand_navi keeps IOU 84.5 % at the hard
# level (1.0 point below minor) and 82.9 % at 8 m of GPS error, where basic falls to 67.1 %
# (-19 points) and rand_per to 78.2 %; it follows 85.7 % of the junction instructions there
# (basic 90.5 %) and 95.2 % on the validation drive val_4 (basic 85.7 %).
DEFAULT_VARIANT = "rand_navi"


# Shipped networks trained on the procedural worlds (``make weights-navi-proc``), not by
# ``make weights``: ``rand_navi_proc`` is rand_navi's recipe on 8 whole procedural training
# tours (docs/training.md); it drives roundabouts, bends and wide roads the campus never had.
SHIPPED_PROC = ("rand_navi_proc",)
# Ensembles: the mean path probability of shipped networks (``navviz.model.MeanPredictor``).
# ``rand_navi_ens``, the closed loop's default (``navviz drive``): the campus-trained rand_navi
# and rand_navi_proc. Chosen on the validation worlds (reports/validation/closed_loop_val20.md):
# 55 of 60 runs completed against 53 for rand_navi and 52 for rand_navi_proc.
ENSEMBLES = {"rand_navi_ens": ("rand_navi", "rand_navi_proc")}
# Every network that loads by name, without a path: what the web tool's dropdown offers.
MODELS = (*SHIPPED, *SHIPPED_PROC, *ENSEMBLES)


def shipped_weights(name: str = DEFAULT_VARIANT) -> Path:
    """Path of the shipped generator ``navviz/weights/<name>.safetensors``."""
    if name in ENSEMBLES:
        raise NavvizError(f"{name!r} is an ensemble of {', '.join(ENSEMBLES[name])}: it has no weights of its own")
    if name not in (*SHIPPED, *SHIPPED_PROC):
        raise NavvizError(f"no shipped model {name!r}; choose one of {MODELS}")
    path = WEIGHTS_DIR / f"{name}.safetensors"
    if not path.is_file():
        from navviz.model.checkpoint import CheckpointError

        raise CheckpointError(path, "shipped weights missing (run `python -m navviz.model.ship` to make them)")
    return path


__all__ = [
    "ABLATIONS", "DEFAULT_VARIANT", "ENSEMBLES", "MODELS", "RECIPES", "RECIPE_OFFSETS", "TRAINABLE_ONLY",
    "TRIVIAL_BASELINES", "SHIPPED", "SHIPPED_PROC", "WEIGHTS_DIR",
    "CheckpointError",
    "CheckpointInfo", "DiscriminatorConfig", "GeneratorConfig", "InputError", "ModelConfigError", "PathDataset",
    "MeanPredictor", "Predictor", "Sample", "SampleArrays", "TrainConfig", "TrainResult", "Recipe", "build_discriminator",
    "build_generator", "count_parameters", "load_networks", "read_info", "save_checkpoint", "shipped_weights",
    "unet_256",
]
