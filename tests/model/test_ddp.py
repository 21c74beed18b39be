"""DistributedDataParallel: 2 CPU processes (gloo) under torchrun end with identical weights."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import torch
from safetensors.torch import load_file

from navviz.model import GeneratorConfig, build_generator
from navviz.model.checkpoint import read_info


def test_two_ranks_end_with_identical_weights(tmp_path):
    worker = Path(__file__).with_name("ddp_worker.py")
    cmd = [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc-per-node", "2",
           str(worker), str(tmp_path)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300,
                          env={**os.environ, "OMP_NUM_THREADS": "1"})
    assert proc.returncode == 0, proc.stderr[-3000:]
    r0, r1 = load_file(str(tmp_path / "rank0.safetensors")), load_file(str(tmp_path / "rank1.safetensors"))
    assert set(r0) == set(r1) and any(k.startswith("D.") for k in r0)
    for k in r0:
        assert torch.equal(r0[k], r1[k]), k
    info = read_info(tmp_path / "checkpoint.safetensors")
    assert info.extra["world_size"] == 2 and info.epoch == 3
    # 24 samples, global batch 6 -> 4 steps per epoch on each rank (3 samples per rank per step)
    assert info.step == 12
    # and training moved them away from the seeded init
    torch.manual_seed(2)
    init = build_generator(GeneratorConfig((32, 64), ngf=8, depth=5, dropout_blocks=1)).state_dict()
    assert not torch.equal(init["model.model.0.weight"], r0["G.model.model.0.weight"])
