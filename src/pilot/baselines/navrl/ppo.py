"""NavRL's Beta policy for Stable-Baselines3's PPO (torch and ``stable-baselines3``).

SB3 has no Beta distribution (DLR-RM/stable-baselines3 #2142), so :class:`BetaDistribution`
adds one (an independent Beta per axis; the deterministic action is the mean α / (α + β),
as NavRL's ``ExplorationType.MEAN``), and :class:`NavRLPolicy` is an ``ActorCriticPolicy``
whose trunk, heads and init are NavRL's (:mod:`pilot.baselines.navrl.network`), shared by
actor and critic. :func:`network_from_policy` copies the trained weights into a
:class:`~pilot.baselines.navrl.network.NavRLNetwork` (what is shipped and exported).
"""

from __future__ import annotations

import gymnasium as gym
import torch
from stable_baselines3.common.distributions import Distribution
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn
from torch.distributions import Beta, Independent

from pilot.baselines.navrl.network import (
    FEATURE_SIZE,
    BetaHead,
    NavRLFeatures,
    NavRLNetwork,
    orthogonal_small,
)

#: samples are clamped into the open interval before ``log_prob`` (NavRL's ``utils.py``)
EPS = 1e-6


class BetaDistribution(Distribution):
    """An independent Beta per action axis on [0, 1]; its parameters are (α, β)."""

    def __init__(self, action_dim: int) -> None:
        super().__init__()
        self.action_dim = action_dim

    def proba_distribution_net(self, latent_dim: int) -> nn.Module:
        return BetaHead(self.action_dim)

    def proba_distribution(self, params: tuple[torch.Tensor, torch.Tensor]) -> BetaDistribution:
        self.distribution = Independent(Beta(*params), 1)
        return self

    def log_prob(self, actions: torch.Tensor) -> torch.Tensor:
        return self.distribution.log_prob(actions.clamp(EPS, 1.0 - EPS))

    def entropy(self) -> torch.Tensor:
        return self.distribution.entropy()

    def sample(self) -> torch.Tensor:
        return self.distribution.sample()

    def mode(self) -> torch.Tensor:
        return self.distribution.mean

    def actions_from_params(self, params, deterministic: bool = False) -> torch.Tensor:
        self.proba_distribution(params)
        return self.get_actions(deterministic=deterministic)

    def log_prob_from_params(self, params) -> tuple[torch.Tensor, torch.Tensor]:
        actions = self.actions_from_params(params)
        return actions, self.log_prob(actions)


class NavRLExtractor(BaseFeaturesExtractor):
    """NavRL's trunk as SB3's features extractor: float32[N, 152] → float32[N, 256]."""

    def __init__(self, observation_space: gym.Space) -> None:
        super().__init__(observation_space, FEATURE_SIZE)
        self.net = NavRLFeatures()

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        return self.net(observations)


class NavRLPolicy(ActorCriticPolicy):
    """NavRL's network under SB3: shared trunk, no extra MLP, Beta actor, linear critic,
    NavRL's init (orthogonal gain 0.01 heads, PyTorch defaults elsewhere)."""

    def __init__(self, observation_space, action_space, lr_schedule, **kwargs) -> None:
        kwargs.update(features_extractor_class=NavRLExtractor, net_arch={"pi": [], "vf": []},
                      ortho_init=False, share_features_extractor=True)
        super().__init__(observation_space, action_space, lr_schedule, **kwargs)

    def _build(self, lr_schedule) -> None:
        self._build_mlp_extractor()
        self.action_dist = BetaDistribution(int(self.action_space.shape[0]))
        self.action_net = self.action_dist.proba_distribution_net(FEATURE_SIZE)
        self.value_net = orthogonal_small(nn.Linear(FEATURE_SIZE, 1))
        self.optimizer = self.optimizer_class(self.parameters(), lr=lr_schedule(1),
                                              **self.optimizer_kwargs)

    def _get_action_dist_from_latent(self, latent_pi: torch.Tensor) -> Distribution:
        return self.action_dist.proba_distribution(self.action_net(latent_pi))


def network_from_policy(policy: NavRLPolicy) -> NavRLNetwork:
    """The policy's weights in a :class:`NavRLNetwork` (the shipped layout)."""
    state = {}
    for key, tensor in policy.state_dict().items():
        if key.startswith("features_extractor.net."):
            state[key[len("features_extractor.net."):]] = tensor
        elif key.startswith("action_net."):
            state[key[len("action_net."):]] = tensor
        elif key.startswith("value_net."):
            state["critic." + key[len("value_net."):]] = tensor
    network = NavRLNetwork()
    network.load_state_dict(state)
    return network.eval()
