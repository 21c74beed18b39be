"""Run under torchrun by test_ddp.py: a tiny GAN training where every rank saves its weights."""

from __future__ import annotations

import sys
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).parent))
from synthetic import synthetic_samples  # noqa: E402

from navviz.model import DiscriminatorConfig, GeneratorConfig, TrainConfig, train  # noqa: E402

if __name__ == "__main__":
    torch.set_num_threads(1)
    out = Path(sys.argv[1])
    train(synthetic_samples(24, (32, 64)), GeneratorConfig((32, 64), ngf=8, depth=5, dropout_blocks=1),
          TrainConfig(recipe="rand_per", epochs=2, epochs_decay=1, batch_size=6, seed=2), out,
          disc_cfg=DiscriminatorConfig(ndf=8, n_layers=2), progress=False, save_every_rank=True)
