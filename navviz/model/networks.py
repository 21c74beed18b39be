"""The pix2pix networks: a UNet generator with skip connections and the PatchGAN.

Built as in pix2pix's ``networks.py`` (``UnetSkipConnectionBlock``, ``NLayerDiscriminator``)
with BatchNorm, so conv layers followed by a norm carry no bias, and initialised with
N(0, 0.02) (BatchNorm weight N(1, 0.02), biases 0). The generator is generic in depth,
width and input size; ``unet_256()`` with 6 in / 1 out channels has 54,412,929 parameters
and the default ``DiscriminatorConfig`` 2,769,729, the reference counts.
"""

from __future__ import annotations

from typing import TypeVar

import torch
from torch import nn

from navviz.model.config import DiscriminatorConfig, GeneratorConfig

ModuleT = TypeVar("ModuleT", bound=nn.Module)


class UnetBlock(nn.Module):
    """One level of the UNet: down conv, the inner levels, up conv; concatenates the skip.

    Input (B, outer_nc or input_nc, H, W) -> output (B, 2 * outer_nc, H, W), except the
    outermost block, which returns (B, outer_nc, H, W) after Tanh.
    """

    def __init__(self, outer_nc: int, inner_nc: int, input_nc: int | None = None,
                 submodule: nn.Module | None = None, outermost: bool = False, innermost: bool = False,
                 use_dropout: bool = False) -> None:
        super().__init__()
        self.outermost = outermost
        input_nc = outer_nc if input_nc is None else input_nc
        downconv = nn.Conv2d(input_nc, inner_nc, kernel_size=4, stride=2, padding=1, bias=False)
        downrelu = nn.LeakyReLU(0.2, True)
        uprelu = nn.ReLU(True)
        if outermost:
            assert submodule is not None  # every block but the innermost wraps one
            upconv = nn.ConvTranspose2d(inner_nc * 2, outer_nc, kernel_size=4, stride=2, padding=1)
            layers = [downconv, submodule, uprelu, upconv, nn.Tanh()]
        elif innermost:
            upconv = nn.ConvTranspose2d(inner_nc, outer_nc, kernel_size=4, stride=2, padding=1, bias=False)
            layers = [downrelu, downconv, uprelu, upconv, nn.BatchNorm2d(outer_nc)]
        else:
            assert submodule is not None
            upconv = nn.ConvTranspose2d(inner_nc * 2, outer_nc, kernel_size=4, stride=2, padding=1, bias=False)
            layers = [downrelu, downconv, nn.BatchNorm2d(inner_nc), submodule, uprelu, upconv,
                      nn.BatchNorm2d(outer_nc)]
            if use_dropout:
                layers.append(nn.Dropout(0.5))
        self.model = nn.Sequential(*layers)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if self.outermost:
            return self.model(x)
        return torch.cat([x, self.model(x)], 1)


class UnetGenerator(nn.Module):
    """(B, in_channels, H, W) in [-1, 1] -> (B, out_channels, H, W) in [-1, 1]."""

    def __init__(self, cfg: GeneratorConfig) -> None:
        super().__init__()
        self.cfg = cfg
        nc = [cfg.ngf * min(2**i, 8) for i in range(cfg.depth)]  # channels after down block i
        block = UnetBlock(nc[-1], nc[-1], innermost=True)
        for level in range(cfg.depth - 2, 0, -1):  # from the innermost outwards
            dropout = (cfg.depth - 2 - level) < cfg.dropout_blocks
            block = UnetBlock(nc[level - 1], nc[level], submodule=block, use_dropout=dropout)
        self.model = UnetBlock(cfg.out_channels, nc[0], input_nc=cfg.in_channels, submodule=block, outermost=True)

    def forward(self, x: torch.Tensor, pre_tanh: bool = False) -> torch.Tensor:
        """The output in [-1, 1], or with ``pre_tanh`` the value z before the final Tanh."""
        if pre_tanh:
            return self.model.model[:-1](x)
        return self.model(x)


class PatchDiscriminator(nn.Module):
    """(B, in_channels, H, W) -> (B, 1, h, w) real/fake logits, one per ~70x70 patch."""

    def __init__(self, cfg: DiscriminatorConfig) -> None:
        super().__init__()
        self.cfg = cfg
        ndf = cfg.ndf
        layers: list[nn.Module] = [nn.Conv2d(cfg.in_channels, ndf, 4, 2, 1), nn.LeakyReLU(0.2, True)]
        mult = 1
        for n in range(1, cfg.n_layers + 1):
            prev, mult = mult, min(2**n, 8)
            stride = 2 if n < cfg.n_layers else 1
            layers += [nn.Conv2d(ndf * prev, ndf * mult, 4, stride, 1, bias=False),
                       nn.BatchNorm2d(ndf * mult), nn.LeakyReLU(0.2, True)]
        layers.append(nn.Conv2d(ndf * mult, 1, 4, 1, 1))
        self.model = nn.Sequential(*layers)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.model(x)


def init_weights(net: ModuleT, gain: float = 0.02) -> ModuleT:
    """pix2pix 'normal' init: conv weights N(0, gain), BatchNorm weights N(1, gain), biases 0."""
    for m in net.modules():
        if isinstance(m, nn.Conv2d | nn.ConvTranspose2d):
            nn.init.normal_(m.weight, 0.0, gain)
            if m.bias is not None:
                nn.init.zeros_(m.bias)
        elif isinstance(m, nn.BatchNorm2d):
            nn.init.normal_(m.weight, 1.0, gain)
            nn.init.zeros_(m.bias)
    return net


def build_generator(cfg: GeneratorConfig) -> UnetGenerator:
    """A freshly initialised UNet generator (uses the torch RNG: seed it first)."""
    return init_weights(UnetGenerator(cfg))


def build_discriminator(cfg: DiscriminatorConfig | None = None) -> PatchDiscriminator:
    """A freshly initialised PatchGAN discriminator (uses the torch RNG: seed it first)."""
    return init_weights(PatchDiscriminator(cfg or DiscriminatorConfig()))


def count_parameters(net: nn.Module) -> int:
    """Number of trainable parameters."""
    return sum(p.numel() for p in net.parameters() if p.requires_grad)
