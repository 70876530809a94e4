"""NavRL's batched training scenes (:class:`~pilot.sim.navrl_vector.NavRLVectorEnv`) as
Stable-Baselines3's own ``VecEnv``, for ``pilot train-rl`` (torch and
``stable-baselines3``)."""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnv

from pilot.sim.navrl_vector import NavRLVectorEnv


class SB3VectorEnv(VecEnv):
    """A :class:`NavRLVectorEnv` as SB3's ``VecEnv``: SB3 autoresets in the step that ends
    an episode, as the batch does (``SAME_STEP``); each ended scene's info carries SB3's
    ``terminal_observation``, ``TimeLimit.truncated`` and ``is_success``. ``seed(s)`` (SB3's
    call) seeds the next ``reset`` with s + i for scene i, as SB3 seeds its own vectors."""

    def __init__(self, batch: NavRLVectorEnv) -> None:
        self.batch = batch  # before VecEnv's __init__, which reads its render_mode
        super().__init__(batch.num_envs, batch.single_observation_space,
                         batch.single_action_space)
        self._actions: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        seed = self._seeds[0]
        observation, _ = self.batch.reset(seed=seed)
        self._reset_seeds()
        return observation

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self):
        observation, rewards, terminated, truncated, infos = self.batch.step(self._actions)
        dones = terminated | truncated
        out: list[dict[str, Any]] = [{"TimeLimit.truncated": bool(truncated[b])}
                                     for b in range(self.num_envs)]
        for b in np.flatnonzero(dones):
            out[b]["terminal_observation"] = infos["final_obs"][b]
            out[b]["is_success"] = bool(infos["final_info"]["is_success"][b])
        return observation, rewards.astype(np.float32), dones, out

    def close(self) -> None:
        self.batch.close()

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [getattr(self.batch, attr_name)] * len(self._get_indices(indices))

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        raise AttributeError("the NavRL scenes share one batch: set its attributes directly")

    def env_method(self, method_name: str, *args, indices=None, **kwargs) -> list[Any]:
        raise AttributeError("the NavRL scenes share one batch: call its methods directly")

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False] * len(self._get_indices(indices))
