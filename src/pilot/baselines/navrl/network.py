"""NavRL's actor-critic network in plain PyTorch (docs/baselines.md; torch only).

Layout, as ``ppo.py`` / ``utils.make_mlp`` build it (177,388 parameters, as the released
``checkpoint_13000``):

- ``lidar`` (input 1 × 36 × 4): Conv2d(1→4, (5, 3), pad (2, 1)) ELU → Conv2d(4→16, (5, 3),
  stride (2, 1), pad (2, 1)) ELU → Conv2d(16→16, (5, 3), stride (2, 2), pad (2, 1)) ELU →
  flatten (288) → Linear(288→128) → LayerNorm;
- ``dynamic`` (input 50, zeros in static arenas): Linear(50→128) LeakyReLU LayerNorm →
  Linear(128→64) LeakyReLU LayerNorm;
- ``trunk`` (input [lidar 128, state 8, dynamic 64] = 200): Linear(200→256) LeakyReLU LN →
  Linear(256→256) LeakyReLU LN;
- ``alpha``, ``beta``: Linear(256→3), α = 1 + softplus(·) + 10⁻⁶ (an independent Beta per
  axis); ``critic``: Linear(256→1).

The input is the flat observation float32[N, 152] of :mod:`pilot.baselines.navrl.observation`.
:data:`NAVRL_KEYS` maps the released checkpoint's key prefixes onto this module's, 1:1.
"""

from __future__ import annotations

import itertools
import warnings
from pathlib import Path

import torch
from torch import nn
from torch.nn import functional as F

from pilot.baselines.navrl.observation import HORIZONTAL_RAYS, OBSERVATION_SIZE, STATE_SIZE
from pilot.errors import CheckpointError

DYNAMIC_SIZE = 50
FEATURE_SIZE = 256
#: the released checkpoint's prefix → ours (value_norm and gae entries are not weights)
NAVRL_KEYS = {
    "feature_extractor.module.0.module.": "lidar.",
    "feature_extractor.module.1.module.1.": "dynamic.",
    "feature_extractor.module.3.module.": "trunk.",
    "actor.module.0.module.alpha_layer.": "alpha.",
    "actor.module.0.module.beta_layer.": "beta.",
    "critic.module.": "critic.",
}
NOT_WEIGHTS = ("value_norm.", "gae.")


def lidar_encoder() -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(1, 4, (5, 3), padding=(2, 1)), nn.ELU(),
        nn.Conv2d(4, 16, (5, 3), stride=(2, 1), padding=(2, 1)), nn.ELU(),
        nn.Conv2d(16, 16, (5, 3), stride=(2, 2), padding=(2, 1)), nn.ELU(),
        nn.Flatten(), nn.Linear(288, 128), nn.LayerNorm(128))


def mlp(sizes: tuple[int, ...]) -> nn.Sequential:
    """NavRL's ``make_mlp``: Linear, LeakyReLU, LayerNorm per layer."""
    layers: list[nn.Module] = []
    for n_in, n_out in itertools.pairwise(sizes):
        layers += [nn.Linear(n_in, n_out), nn.LeakyReLU(), nn.LayerNorm(n_out)]
    return nn.Sequential(*layers)


def encode(lidar: nn.Module, dynamic: nn.Module, trunk: nn.Module,
           observation: torch.Tensor) -> torch.Tensor:
    """The shared trunk: observation float32[N, 152] → features float32[N, 256]."""
    n = observation.shape[0]
    state = observation[:, :STATE_SIZE]
    rays = observation[:, STATE_SIZE:].reshape(n, 1, HORIZONTAL_RAYS, -1)
    dyn = dynamic(observation.new_zeros(n, DYNAMIC_SIZE))
    return trunk(torch.cat([lidar(rays), state, dyn], dim=1))


def beta_parameters(alpha: nn.Linear, beta: nn.Linear,
                    features: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(α, β) float32[N, 3] each, both > 1, of features float32[N, 256]."""
    return 1.0 + F.softplus(alpha(features)) + 1e-6, 1.0 + F.softplus(beta(features)) + 1e-6


def orthogonal_small(layer: nn.Linear) -> nn.Linear:
    """NavRL's head init: orthogonal, gain 0.01, bias 0."""
    nn.init.orthogonal_(layer.weight, 0.01)
    nn.init.zeros_(layer.bias)
    return layer


class NavRLFeatures(nn.Module):
    """The trunk alone (what the PPO policy shares between actor and critic)."""

    def __init__(self) -> None:
        super().__init__()
        self.lidar = lidar_encoder()
        self.dynamic = mlp((DYNAMIC_SIZE, 128, 64))
        self.trunk = mlp((128 + STATE_SIZE + 64, FEATURE_SIZE, FEATURE_SIZE))

    def forward(self, observation: torch.Tensor) -> torch.Tensor:
        return encode(self.lidar, self.dynamic, self.trunk, observation)


class BetaHead(nn.Module):
    """features float32[N, 256] → (α, β) float32[N, 3] each."""

    def __init__(self, action_dim: int = 3) -> None:
        super().__init__()
        self.alpha = orthogonal_small(nn.Linear(FEATURE_SIZE, action_dim))
        self.beta = orthogonal_small(nn.Linear(FEATURE_SIZE, action_dim))

    def forward(self, features: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return beta_parameters(self.alpha, self.beta, features)


class NavRLNetwork(NavRLFeatures):
    """The whole network (the layout of the released checkpoint, see the module docstring);
    ``forward`` is the deterministic action."""

    def __init__(self) -> None:
        super().__init__()
        head = BetaHead()
        self.alpha, self.beta = head.alpha, head.beta
        self.critic = orthogonal_small(nn.Linear(FEATURE_SIZE, 1))

    def features(self, observation: torch.Tensor) -> torch.Tensor:
        return encode(self.lidar, self.dynamic, self.trunk, observation)

    def forward(self, observation: torch.Tensor) -> torch.Tensor:
        """The Beta mean α / (α + β) float32[N, 3] in [0, 1]."""
        alpha, beta = beta_parameters(self.alpha, self.beta, self.features(observation))
        return alpha / (alpha + beta)

    def value(self, observation: torch.Tensor) -> torch.Tensor:
        return self.critic(self.features(observation))


def from_navrl_state(state: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """A released-NavRL state dict (keys of ``checkpoint_13000``) → this module's keys.

    Raises:
        CheckpointError: a key of neither layout, or one missing (the message names it).
    """
    mapped: dict[str, torch.Tensor] = {}
    for key, tensor in state.items():
        if key.startswith(NOT_WEIGHTS):
            continue
        prefix = next((p for p in NAVRL_KEYS if key.startswith(p)), None)
        if prefix is None:
            raise CheckpointError(f"not a NavRL checkpoint: unexpected key {key!r}")
        mapped[NAVRL_KEYS[prefix] + key[len(prefix):]] = tensor
    return mapped


def load_network(path: str | Path) -> NavRLNetwork:
    """A :class:`NavRLNetwork` from ``path``: our ``.safetensors`` or a released NavRL
    ``.pt`` checkpoint (read with ``weights_only=True``: no code runs).

    Raises:
        CheckpointError: a missing or unreadable file, or keys or shapes of another network.
    """
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"NavRL checkpoint {str(path)!r} does not exist")
    try:
        if path.suffix == ".safetensors":
            from safetensors.torch import load_file
            state = load_file(str(path))
        else:
            state = torch.load(str(path), map_location="cpu", weights_only=True)
            state = from_navrl_state(state.get("state_dict", state) if isinstance(state, dict)
                                     else {})
    except CheckpointError:
        raise
    except Exception as err:  # torch and safetensors raise many kinds on a bad file
        raise CheckpointError(f"cannot read NavRL checkpoint {str(path)!r}: "
                              f"{str(err).splitlines()[0] if str(err) else type(err).__name__}"
                              ) from None
    network = NavRLNetwork()
    expected = network.state_dict()
    missing = sorted(set(expected) - set(state))
    unexpected = sorted(set(state) - set(expected))
    if missing or unexpected:
        raise CheckpointError(f"{path.name}: not a NavRL network (missing "
                              f"{missing[:3]}, unexpected {unexpected[:3]})")
    for key, tensor in state.items():
        if tuple(tensor.shape) != tuple(expected[key].shape):
            raise CheckpointError(f"{path.name}: {key} has shape {list(tensor.shape)}, the "
                                  f"network needs {list(expected[key].shape)}")
    if not all(bool(torch.isfinite(t).all()) for t in state.values()):
        raise CheckpointError(f"{path.name}: the weights hold NaN or inf")
    network.load_state_dict(state)
    return network.eval()


def export_onnx(network: NavRLNetwork, out: str | Path) -> Path:
    """The deterministic actor as ONNX: ``observation`` float32[N, 152] → ``action``
    float32[N, 3] (the Beta mean in [0, 1])."""
    out = Path(out)
    example = torch.zeros(1, OBSERVATION_SIZE)
    with torch.no_grad(), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the legacy exporter's deprecation notes
        torch.onnx.export(network.eval(), (example,), str(out), dynamo=False, opset_version=17,
                          input_names=["observation"], output_names=["action"],
                          dynamic_axes={"observation": {0: "batch"}, "action": {0: "batch"}})
    return out
