"""Training the cGAN: pix2pix's loop, seeded, resumable, and DDP-ready.

Per batch: one D step on (x, real path) vs (x, G(x).detach()) with BCE-with-logits, then
one G step on BCE(D(x, G(x)), real) * gan_weight + lambda_l1 * L1(G(x), path). The
reconstruction term may weight rows (``TrainConfig.row_weight``, mean 1): the shipped
models weight far rows up, where a pixel covers more ground and a turn shows. Adam with
the paper's rate and betas, constant for ``epochs`` then linearly to 0 over
``epochs_decay``. ``gan_weight == 0`` trains the L1-only baseline (no D at all).

Under ``torchrun --nproc-per-node N`` (``WORLD_SIZE`` > 1 in the environment) the same
call wraps both nets in DistributedDataParallel (gloo on CPU, nccl on GPU) and shards the
data with DistributedSampler; ``batch_size`` stays the global batch. Rank 0 writes the
checkpoints. Runs resume exactly at epoch boundaries (weights and Adam states are
stored; the data order, offsets and dropout masks are functions of (seed, epoch, rank)).
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch
import torch.distributed as dist
from torch import nn
from torch.nn.parallel import DistributedDataParallel
from torch.utils.data import DataLoader, DistributedSampler, RandomSampler, Sampler
from tqdm import tqdm

from navviz.model.checkpoint import load_networks, load_train_state, read_info, save_checkpoint
from navviz.model.config import DiscriminatorConfig, GeneratorConfig, ModelConfigError, TrainConfig
from navviz.model.dataset import PathDataset, SampleArrays
from navviz.model.networks import PatchDiscriminator, UnetGenerator, build_discriminator, build_generator

CHECKPOINT_NAME = "checkpoint.safetensors"  # G + D + configs, rewritten after every epoch
GENERATOR_NAME = "generator.safetensors"  # G + configs, written at the end


@dataclass(frozen=True)
class TrainResult:
    """What a run produced."""

    checkpoint: Path | None  # the full checkpoint (None on ranks other than 0)
    generator: Path | None  # the generator-only file
    epochs: int  # epochs completed in total (including resumed ones)
    steps: int  # optimizer steps in total
    wall_s: float  # seconds this call spent
    epoch_losses: list[dict[str, float]] = field(default_factory=list)  # mean losses per epoch of this call


@dataclass
class _Nets:
    G: nn.Module  # maybe DDP-wrapped
    D: nn.Module | None
    opt_G: torch.optim.Adam
    opt_D: torch.optim.Adam | None

    def raw(self, net: nn.Module) -> nn.Module:
        return net.module if isinstance(net, DistributedDataParallel) else net


def dist_env() -> tuple[int, int]:
    """(rank, world size) from torchrun's environment; (0, 1) when not launched by it."""
    return int(os.environ.get("RANK", "0")), int(os.environ.get("WORLD_SIZE", "1"))


@contextmanager
def distributed() -> Iterator[tuple[int, int, torch.device]]:
    """Join the process group torchrun set up (if any); yields (rank, world, device)."""
    rank, world = dist_env()
    cuda = torch.cuda.is_available()
    device = torch.device(f"cuda:{int(os.environ.get('LOCAL_RANK', '0'))}" if cuda else "cpu")
    own = world > 1 and not dist.is_initialized()
    if own:
        if cuda:
            torch.cuda.set_device(device)
        dist.init_process_group("nccl" if cuda else "gloo")
    try:
        yield rank, world, device
    finally:
        if own:
            dist.destroy_process_group()


def _build(gen_cfg: GeneratorConfig, disc_cfg: DiscriminatorConfig, cfg: TrainConfig, device: torch.device,
           world: int) -> _Nets:
    torch.manual_seed(cfg.seed)
    G: nn.Module = build_generator(gen_cfg).to(device)
    D: nn.Module | None = build_discriminator(disc_cfg).to(device) if cfg.gan_weight > 0 else None
    betas = (cfg.beta1, cfg.beta2)
    if world > 1:
        G = DistributedDataParallel(G)
        D = DistributedDataParallel(D) if D is not None else None
    opt_D = torch.optim.Adam(D.parameters(), lr=cfg.lr, betas=betas) if D is not None else None
    return _Nets(G, D, torch.optim.Adam(G.parameters(), lr=cfg.lr, betas=betas), opt_D)


def _recon_weight(cfg: TrainConfig, height: int, device: torch.device) -> torch.Tensor | None:
    """(1, 1, H, 1) row weights with mean 1 (so ``lambda_l1`` keeps its meaning), or None."""
    if not cfg.row_weight:
        return None
    if len(cfg.row_weight) != height:
        raise ModelConfigError(f"TrainConfig.row_weight has {len(cfg.row_weight)} rows, the input has {height}")
    w = torch.tensor(cfg.row_weight, dtype=torch.float32, device=device)
    return (w / w.mean()).view(1, 1, -1, 1)


def reconstruction_loss(z: torch.Tensor, y: torch.Tensor, cfg: TrainConfig) -> torch.Tensor:
    """The reconstruction term of the pre-Tanh output ``z`` against ``y`` in {-1, 1}:
    mean |tanh(z) - y| ("l1", pix2pix) or the logistic loss of (tanh(z) + 1) / 2 =
    sigmoid(2 z) against (y + 1) / 2 ("bce"), each pixel times its row's weight."""
    w = _recon_weight(cfg, y.shape[-2], y.device)
    if cfg.recon_loss == "bce":
        return nn.functional.binary_cross_entropy_with_logits(2.0 * z, (y + 1.0) * 0.5, weight=w)
    err = (torch.tanh(z) - y).abs()
    return err.mean() if w is None else (err * w).mean()


def _step(nets: _Nets, x: torch.Tensor, y: torch.Tensor, cfg: TrainConfig) -> dict[str, float]:
    """One D step then one G step on the batch; returns the losses."""
    bce = nn.functional.binary_cross_entropy_with_logits
    z = nets.G(x, pre_tanh=True)
    fake = torch.tanh(z)
    losses: dict[str, float] = {}
    if nets.D is not None:
        assert nets.opt_D is not None  # a discriminator always comes with its optimizer
        nets.opt_D.zero_grad(set_to_none=True)
        # each D forward is followed by its own backward (DDP-safe); sum = pix2pix's 0.5 (fake + real)
        pred_fake = nets.D(torch.cat([x, fake.detach()], 1))
        loss_fake = bce(pred_fake, torch.zeros_like(pred_fake))
        (0.5 * loss_fake).backward()
        pred_real = nets.D(torch.cat([x, y], 1))
        loss_real = bce(pred_real, torch.ones_like(pred_real))
        (0.5 * loss_real).backward()
        nets.opt_D.step()
        losses["D"] = 0.5 * float(loss_fake.detach() + loss_real.detach())
    nets.opt_G.zero_grad(set_to_none=True)
    loss_l1 = nn.functional.l1_loss(fake, y)
    loss_recon = reconstruction_loss(z, y, cfg)
    loss_G = cfg.lambda_l1 * loss_recon
    if cfg.recon_loss == "bce":
        losses["G_BCE"] = float(loss_recon.detach())
    if nets.D is not None:
        D_raw = nets.raw(nets.D)  # no DDP sync for D in the G step; G's DDP reduces G's grads
        for p in D_raw.parameters():
            p.requires_grad_(False)
        pred = D_raw(torch.cat([x, fake], 1))
        loss_gan = bce(pred, torch.ones_like(pred))
        loss_G = loss_G + cfg.gan_weight * loss_gan
        losses["G_GAN"] = float(loss_gan.detach())
    loss_G.backward()
    nets.opt_G.step()
    if nets.D is not None:
        for p in nets.raw(nets.D).parameters():
            p.requires_grad_(True)
    losses["G_L1"] = float(loss_l1.detach())
    return losses


def _loader(ds: PathDataset, cfg: TrainConfig, epoch: int, rank: int, world: int) -> DataLoader:
    """This rank's batches of ``epoch``, in an order fixed by (seed, epoch)."""
    per_rank = cfg.batch_size // world
    drop_last = len(ds) >= cfg.batch_size
    sampler: Sampler[int]
    if world > 1:
        sampler = DistributedSampler(ds, num_replicas=world, rank=rank, shuffle=True, seed=cfg.seed,
                                     drop_last=drop_last)
        sampler.set_epoch(epoch)
    else:
        sampler = RandomSampler(ds, generator=torch.Generator().manual_seed(cfg.seed * 100_003 + epoch))
    return DataLoader(ds, batch_size=per_rank, sampler=sampler, drop_last=drop_last, num_workers=0)


def _sync_buffers(nets: _Nets, world: int) -> None:
    """Make BatchNorm statistics equal on all ranks (DDP syncs them only at forward time)."""
    if world == 1:
        return
    for net in (nets.G, nets.D):
        if net is not None:
            for b in nets.raw(net).buffers():
                dist.broadcast(b.data, src=0)


def _save(path: Path, nets: _Nets, gen_only: bool, cfg: TrainConfig, epoch: int, step: int,
          extra: dict[str, Any]) -> Path:
    G = nets.raw(nets.G)
    D = None if gen_only or nets.D is None else nets.raw(nets.D)
    assert isinstance(G, UnetGenerator) and (D is None or isinstance(D, PatchDiscriminator))
    state = None
    if not gen_only:
        state = {"opt_G": nets.opt_G.state_dict()}
        if nets.opt_D is not None:
            state["opt_D"] = nets.opt_D.state_dict()
    return save_checkpoint(path, G, discriminator=D, train=cfg, epoch=epoch, step=step, extra=extra,
                           train_state=state)


def _resume(nets: _Nets, path: Path, cfg: TrainConfig, gen_cfg: GeneratorConfig) -> tuple[int, int]:
    """Load weights and Adam states from ``path``; returns (epoch, step)."""
    info = read_info(path)
    if info.generator != gen_cfg:
        raise ModelConfigError(f"{path}: stored generator {info.generator} differs from the requested {gen_cfg}")
    G, D, _ = load_networks(path)
    nets.raw(nets.G).load_state_dict(G.state_dict())
    if nets.D is not None:
        if D is None:
            raise ModelConfigError(f"{path}: has no discriminator to resume a GAN run from")
        nets.raw(nets.D).load_state_dict(D.state_dict())
    state = load_train_state(path)
    nets.opt_G.load_state_dict(state["opt_G"])
    if nets.opt_D is not None and "opt_D" in state:
        nets.opt_D.load_state_dict(state["opt_D"])
    return info.epoch, info.step


def train(samples: SampleArrays, gen_cfg: GeneratorConfig, cfg: TrainConfig, out_dir: Path | str, *,
          disc_cfg: DiscriminatorConfig | None = None, resume: Path | str | None = None,
          progress: bool = True, save_every_rank: bool = False,
          extra: dict[str, Any] | None = None) -> TrainResult:
    """Train a generator on ``samples``; writes ``checkpoint.safetensors`` and ``generator.safetensors``.

    ``resume`` continues from a full checkpoint written by an earlier call (same configs).
    ``save_every_rank`` also writes ``rank<r>.safetensors`` on every rank (to check DDP sync).
    """
    if samples.input_hw != gen_cfg.input_hw:
        raise ModelConfigError(f"samples are {samples.input_hw} but the generator takes {gen_cfg.input_hw}")
    out_dir = Path(out_dir)
    disc_cfg = disc_cfg or DiscriminatorConfig(in_channels=gen_cfg.in_channels + gen_cfg.out_channels)
    t0 = time.perf_counter()
    with distributed() as (rank, world, device):
        if cfg.batch_size % world:
            raise ModelConfigError(f"batch_size {cfg.batch_size} is not divisible by {world} processes")
        nets = _build(gen_cfg, disc_cfg, cfg, device, world)
        epoch, step = _resume(nets, Path(resume), cfg, gen_cfg) if resume else (0, 0)
        ds = PathDataset(samples, cfg.recipe, cfg.max_offset_rate, cfg.seed, cfg.flip_prob, cfg.along_offset_rate)
        extra = dict(extra or {}, world_size=world)
        history: list[dict[str, float]] = []
        while epoch < cfg.total_epochs and not (cfg.max_steps and step >= cfg.max_steps):
            means, step = _run_epoch(nets, ds, cfg, epoch, step, rank, world, device, progress)
            epoch += 1
            history.append(means)
            if progress and rank == 0:
                tqdm.write(f"epoch {epoch}/{cfg.total_epochs} step {step}: "
                           + "  ".join(f"{k} {v:.4f}" for k, v in means.items()))
            if rank == 0:
                _save(out_dir / CHECKPOINT_NAME, nets, False, cfg, epoch, step,
                      dict(extra, losses=means, epoch_losses=history, wall_s=time.perf_counter() - t0))
        _sync_buffers(nets, world)
        ckpt = gen = None
        if rank == 0:
            info = dict(extra, losses=history[-1] if history else {}, epoch_losses=history,
                        wall_s=time.perf_counter() - t0)
            ckpt = _save(out_dir / CHECKPOINT_NAME, nets, False, cfg, epoch, step, info)
            gen = _save(out_dir / GENERATOR_NAME, nets, True, cfg, epoch, step, info)
        if save_every_rank:
            _save(out_dir / f"rank{rank}.safetensors", nets, False, cfg, epoch, step, extra)
    return TrainResult(ckpt, gen, epoch, step, time.perf_counter() - t0, history)


def _run_epoch(nets: _Nets, ds: PathDataset, cfg: TrainConfig, epoch: int, step: int, rank: int, world: int,
               device: torch.device, progress: bool) -> tuple[dict[str, float], int]:
    """One pass over this rank's shard; returns the mean losses and the new step count."""
    for opt in (nets.opt_G, nets.opt_D):
        if opt is not None:
            for group in opt.param_groups:
                group["lr"] = cfg.lr * cfg.lr_factor(epoch)
    nets.G.train()
    if nets.D is not None:
        nets.D.train()
    ds.set_epoch(epoch)
    torch.manual_seed(cfg.seed * 1_000_003 + 7919 * epoch + rank)  # dropout masks: per epoch and rank
    sums: dict[str, float] = {}
    n = 0
    bar = tqdm(_loader(ds, cfg, epoch, rank, world), desc=f"epoch {epoch + 1}/{cfg.total_epochs}",
               unit="batch", disable=not progress or rank != 0, leave=False)
    for x, y in bar:
        losses = _step(nets, x.to(device), y.to(device), cfg)
        step += 1
        n += 1
        for k, v in losses.items():
            sums[k] = sums.get(k, 0.0) + v
        bar.set_postfix({k: f"{v:.3f}" for k, v in losses.items()}, refresh=False)
        if cfg.max_steps and step >= cfg.max_steps:
            break
    bar.close()
    return {k: v / max(n, 1) for k, v in sums.items()}, step
