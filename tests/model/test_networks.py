"""The pix2pix networks: reference parameter counts, shapes, init, dropout placement."""

from __future__ import annotations

import pytest
import torch
from torch import nn

from navviz.model import (
    DiscriminatorConfig,
    GeneratorConfig,
    ModelConfigError,
    build_discriminator,
    build_generator,
    count_parameters,
    unet_256,
)


def test_reference_parameter_counts():
    assert count_parameters(build_generator(unet_256(6, 1))) == 54_412_929
    assert count_parameters(build_discriminator(DiscriminatorConfig(in_channels=7, ndf=64, n_layers=3))) == 2_769_729


def test_unet_256_has_dropout_in_the_three_blocks_next_to_the_innermost():
    g = build_generator(unet_256())
    dropouts = [m for m in g.modules() if isinstance(m, nn.Dropout)]
    assert len(dropouts) == 3 and all(d.p == 0.5 for d in dropouts)
    # walk inwards: outermost, then 7 nested blocks; dropout sits in nesting levels 4, 5, 6 of 1..7
    block, levels = g.model, []
    for level in range(8):
        inner = [m for m in block.model if m.__class__.__name__ == "UnetBlock"]
        if any(isinstance(m, nn.Dropout) for m in block.model):
            levels.append(level)
        if not inner:
            break
        block = inner[0]
    assert levels == [4, 5, 6]


@pytest.mark.parametrize("hw,depth", [((128, 256), 7), ((64, 128), 6), ((32, 64), 5)])
def test_non_square_inputs_keep_their_shape(hw, depth):
    g = build_generator(GeneratorConfig(hw, ngf=4, depth=depth, dropout_blocks=1))
    out = g(torch.randn(2, 6, *hw))
    assert out.shape == (2, 1, *hw)
    assert out.abs().max() <= 1.0  # Tanh


def test_patchgan_gives_a_grid_of_logits():
    d = build_discriminator(DiscriminatorConfig(ndf=8))
    assert d(torch.randn(2, 7, 64, 128)).shape == (2, 1, 6, 14)


def test_init_is_normal_0_02():
    torch.manual_seed(0)
    g = build_generator(GeneratorConfig((64, 64), ngf=32, depth=6))
    convs = torch.cat([m.weight.detach().flatten() for m in g.modules() if isinstance(m, nn.Conv2d | nn.ConvTranspose2d)])
    bns = torch.cat([m.weight.detach().flatten() for m in g.modules() if isinstance(m, nn.BatchNorm2d)])
    biases = torch.cat([m.bias.detach().flatten() for m in g.modules() if getattr(m, "bias", None) is not None])
    assert abs(float(convs.mean())) < 1e-3 and abs(float(convs.std()) - 0.02) < 1e-3
    assert abs(float(bns.mean()) - 1.0) < 5e-3 and abs(float(bns.std()) - 0.02) < 5e-3
    assert float(biases.abs().max()) == 0.0


@pytest.mark.parametrize("kwargs", [dict(input_hw=(100, 256), depth=7), dict(depth=1), dict(ngf=0),
                                    dict(depth=5, dropout_blocks=4, input_hw=(64, 64))])
def test_bad_generator_configs_are_refused(kwargs):
    with pytest.raises(ModelConfigError):
        GeneratorConfig(**kwargs)
