"""The PILOT student network (paper §III-C/D, docs/design.md §10).

::

    depth o_t [H, W] (m) ──► /max_depth ──► ResNet-18 (1-channel stem) ──► F_t [D]
    F̄_t = [F_t, v_t / v_max]  over the last k steps  ──► causal TCN (dilations 1, 2, 4)
        ──► h_o (its output at the newest step)        (pilot-s: h_o = F̄_t)
    [h_o, g_d] ──► MLP (2 × 256, ReLU) ──► mean + std ⊙ y  (element-wise: control points, m;
                                                           or accelerations, m/s²)

g_d is the goal direction of paper eq. (14), pointing *toward* the goal (the paper writes
p_t − p_g; the sign is immaterial to the network): g_d = Δ/‖Δ‖ when ‖Δ‖ ≥ r, else Δ/r, with
Δ the goal relative to the vehicle in the heading frame and r = ``goal_saturation_m``
(the paper's 1 m, as the shipped quadrotor models; lab/first-student's
``pilot-cpu-g45.yaml`` tried 4.5 m, the plan's reach at full speed, since with 1 m the
network cannot tell a goal 1.5 m away from one 10 m away; the fixed-wing models use 18 m).
Normalisation (depth, velocity, target mean/std) lives in the module's buffers, so inputs
and outputs are in SI units.

The encoder is torchvision's ResNet-18 layout built from torchvision's ``BasicBlock`` with a
configurable base width (64: the standard network, with its stem taking one channel), last
stage width and output stride (the CPU preset's last stage: 4 × width at stride 1; see
:mod:`pilot.policy.config`).
Every convolution runs in ``channels_last``, the fast CPU path, when the base width is at
least 8: below it, the backward pass of torch 2.14's CPU convolutions in ``channels_last``
crashes the process (a segmentation fault seen on AMD EPYC), so such toy widths run in the
default layout (the same numbers, slower).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn
from torchvision.models.resnet import BasicBlock

from pilot.errors import ConfigError
from pilot.policy.config import PolicyConfig

DILATIONS = (1, 2, 4)
CHANNELS_LAST_MIN_WIDTH = 8


def resnet18_encoder(width: int = 64, last_multiplier: int = 8,
                     output_stride: int = 32) -> nn.Sequential:
    """ResNet-18 on one-channel images → float[B, last_multiplier·width] (global average
    pooling of the last feature map). Stage channels width, 2·width, 4·width,
    last_multiplier·width; the last stage at stride 2 (output stride 32, the standard
    network) or 1 (output stride 16)."""
    layers: list[nn.Module] = [nn.Conv2d(1, width, 7, 2, 3, bias=False), nn.BatchNorm2d(width),
                               nn.ReLU(inplace=True), nn.MaxPool2d(3, 2, 1)]
    inplanes = width
    stages = (width, 2 * width, 4 * width, last_multiplier * width)
    for planes, stride in zip(stages, (1, 2, 2, output_stride // 16), strict=True):
        down = None
        if stride != 1 or inplanes != planes:
            down = nn.Sequential(nn.Conv2d(inplanes, planes, 1, stride, bias=False),
                                 nn.BatchNorm2d(planes))
        layers += [BasicBlock(inplanes, planes, stride, down), BasicBlock(planes, planes)]
        inplanes = planes
    layers += [nn.AdaptiveAvgPool2d(1), nn.Flatten()]
    return nn.Sequential(*layers)


class CausalConv(nn.Module):
    """Conv1d over time padded on the left only: output t sees inputs ≤ t."""

    def __init__(self, channels_in: int, channels_out: int, kernel: int, dilation: int):
        super().__init__()
        self.pad = (kernel - 1) * dilation
        self.conv = nn.Conv1d(channels_in, channels_out, kernel, dilation=dilation)

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # [B, C, T]
        return self.conv(F.pad(x, (self.pad, 0)))


class TCN(nn.Module):
    """Three residual layers of dilated causal convolutions: float[B, T, C_in] →
    float[B, T, C]; receptive field 1 + (kernel − 1)·7 steps."""

    def __init__(self, channels_in: int, channels: int, kernel: int):
        super().__init__()
        self.layers = nn.ModuleList(
            CausalConv(channels_in if i == 0 else channels, channels, kernel, d)
            for i, d in enumerate(DILATIONS))
        self.project = nn.Conv1d(channels_in, channels, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = x.transpose(1, 2)
        for i, layer in enumerate(self.layers):
            residual = self.project(x) if i == 0 else x
            x = F.relu(layer(x)) + residual
        return x.transpose(1, 2)


def goal_feature(goal_h: torch.Tensor, saturation_m: float = 1.0) -> torch.Tensor:
    """Paper eq. (14), toward the goal: Δ / max(‖Δ‖, saturation) (the paper: 1 m);
    float[..., 3] → float[..., 3]."""
    distance = goal_h.norm(dim=-1, keepdim=True)
    return goal_h / distance.clamp(min=saturation_m)


class PilotPolicy(nn.Module):
    """The student: ``forward(depth_m, velocity_h, goal_h)``.

    Shapes: depth float[B, k, H, W] (m, z-depth; 0 = invalid), velocity float[B, k, 3]
    (m/s, each step's heading frame), goal float[B, 3] (m, relative, heading frame) → float[B,
    *config.output_shape] (control points in m, heading frame relative to the vehicle; or,
    for ``pilot-a``, accelerations in m/s²).
    """

    def __init__(self, config: PolicyConfig) -> None:
        super().__init__()
        self.config = c = config
        self.encoder = resnet18_encoder(c.encoder_width, c.encoder_last_multiplier,
                                        c.encoder_output_stride)
        #: channels_last, the fast CPU path, from CHANNELS_LAST_MIN_WIDTH on
        self.memory_format = (torch.channels_last if c.encoder_width >= CHANNELS_LAST_MIN_WIDTH
                              else torch.contiguous_format)
        self.encoder = self.encoder.to(memory_format=self.memory_format)
        #: D, the size of F̄ (encoder features and the 3 velocity components)
        self.feature_dim = feature = c.encoder_last_multiplier * c.encoder_width + 3
        if c.temporal == "tcn":
            self.tcn = TCN(feature, c.tcn_channels, c.tcn_kernel)
            embedding = c.tcn_channels
        else:
            self.tcn = None
            embedding = feature
        outputs = 1
        for s in c.output_shape:
            outputs *= s
        self.mlp = nn.Sequential(nn.Linear(embedding + 3, c.mlp_hidden), nn.ReLU(),
                                 nn.Linear(c.mlp_hidden, c.mlp_hidden), nn.ReLU(),
                                 nn.Linear(c.mlp_hidden, outputs))
        self.register_buffer("target_mean", torch.zeros(c.output_shape))
        self.register_buffer("target_std", torch.ones(c.output_shape))

    def set_target_statistics(self, mean, std) -> None:
        """Element-wise mean and std (float[*output_shape]) of the targets."""
        self.target_mean.copy_(torch.as_tensor(mean, dtype=torch.float32))
        self.target_std.copy_(torch.as_tensor(std, dtype=torch.float32).clamp(min=1e-3))

    # --- the two halves, for streaming ------------------------------------------------
    def encode(self, depth_m: torch.Tensor, velocity_h: torch.Tensor) -> torch.Tensor:
        """F̄: depth float[N, H, W], velocity float[N, 3] → float[N, D] (D = feature_dim)."""
        c = self.config
        if tuple(depth_m.shape[-2:]) != (c.depth_height, c.depth_width):
            raise ConfigError(f"the model takes {c.depth_height}×{c.depth_width} depth, got "
                              f"{tuple(depth_m.shape[-2:])}")
        x = (depth_m / c.max_depth_m).unsqueeze(1).contiguous(
            memory_format=self.memory_format)
        return torch.cat([self.encoder(x), velocity_h / c.max_speed_mps], dim=-1)

    def head(self, features: torch.Tensor, goal_h: torch.Tensor) -> torch.Tensor:
        """features float[B, k, D] (oldest first), goal float[B, 3] → the output."""
        if self.tcn is not None:
            embedding = self.tcn(features)[:, -1]
        else:
            embedding = features[:, -1]
        goal = goal_feature(goal_h, self.config.goal_saturation_m)
        y = self.mlp(torch.cat([embedding, goal], dim=-1))
        return self.target_mean + self.target_std * y.reshape(len(y), *self.config.output_shape)

    def forward(self, depth_m: torch.Tensor, velocity_h: torch.Tensor,
                goal_h: torch.Tensor) -> torch.Tensor:
        B, k = depth_m.shape[:2]
        if k != self.config.history:
            raise ConfigError(f"the model takes {self.config.history} frames, got {k}")
        features = self.encode(depth_m.flatten(0, 1), velocity_h.flatten(0, 1))
        return self.head(features.reshape(B, k, -1), goal_h)

    def forward_windows(self, depth_m: torch.Tensor, velocity_h: torch.Tensor,
                        goal_h: torch.Tensor) -> torch.Tensor:
        """Every step of windows of consecutive steps, each frame encoded once.

        depth float[B, W + k − 1, H, W] and velocity float[B, W + k − 1, 3] (the k − 1
        steps before the window, then the window), goal float[B, W, 3] → float[B, W,
        *output_shape]; equal to ``forward`` on each step's own k frames.
        """
        B, T = depth_m.shape[:2]
        k = self.config.history
        W = T - k + 1
        features = self.encode(depth_m.flatten(0, 1), velocity_h.flatten(0, 1))
        features = features.reshape(B, T, -1)
        windows = features.unfold(1, k, 1)  # [B, W, D, k]
        windows = windows.permute(0, 1, 3, 2).reshape(B * W, k, -1)
        out = self.head(windows, goal_h.reshape(B * W, 3))
        return out.reshape(B, W, *self.config.output_shape)
