"""The training view of a demonstration store: a ``torch.utils.data.Dataset`` of steps.

A sample is one planning step ``t`` of one episode, with the last ``history`` steps of
that episode (padded at the episode's start by repeating its first step, as the episode
loop pads the observation). Every tensor is float32 (frames as in
:mod:`pilot.data.schema`: heading frame relative to the vehicle at step ``t``):

================================  ================  ==============================================
key                               shape             meaning
================================  ================  ==============================================
``depth_m``                       [k, h, w]         depth history, oldest first (m; 0 invalid)
``velocity_h``                    [k, 3]            velocity at each history step, its own heading
                                                    frame (m/s); the last row is the current one
``goal_h``                        [3]               the goal relative to the vehicle (m)
``control_points_h``              [M, m+1, n]       the expert's plan (m)
``accel_cmd_h``                   [H, n]            the expert's acceleration commands (m/s²)
``halfspace_normals_h``           [H, K, n]         obstacle half-spaces nᵀp(t_i) ≥ o
``halfspace_offsets_h``           [H, K]            their offsets (m)
``velocity_normals_h``            [F, n]            velocity polytope facets
``acceleration_normals_h``        [F, n]            acceleration polytope facets
``headings_h``                    [J, n]            min-speed headings (zeros: none)
================================  ================  ==============================================

The polytope right-hand sides and the minimum speed are the same for every step:
:attr:`DemoDataset.bounds`. The arrays are read into memory once, chunk by chunk, after the
cheap part of :meth:`~pilot.data.store.DemoStore.check` (attributes, array presence, dtypes
and shapes, ``meta/`` consistency): a store that fails it, a corrupt or missing chunk, or a
non-finite value raises one :class:`~pilot.errors.DatasetError` line naming the store and
the array, never a ``KeyError`` or garbage in a batch.
"""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import torch

from pilot.data.schema import OUTCOMES
from pilot.data.store import DemoStore
from pilot.errors import ConfigError

PER_STEP = ("control_points_h", "accel_cmd_h", "halfspace_normals_h", "halfspace_offsets_h",
            "velocity_normals_h", "acceleration_normals_h", "headings_h")


class DemoDataset(torch.utils.data.Dataset):
    """Steps of a store, optionally restricted to some episodes.

    Args:
        path: the store.
        history: k, frames per sample.
        episodes: indices of the episodes to use (e.g. a train/validation split); all if None.
        success_only: drop episodes that did not end in success.
        skip_fallbacks: drop steps at which the expert fell back (its plan is a brake).
    """

    def __init__(self, path: str | Path, history: int = 10, episodes=None,
                 success_only: bool = False, skip_fallbacks: bool = True) -> None:
        if not isinstance(history, int) or history < 1:
            raise ConfigError(f"history must be a positive integer, got {history!r}")
        self.store = store = DemoStore(path)
        store.verify(full=False)
        self.history = history
        self.ends = ends = store.episode_ends()  # int[E] exclusive end step per episode
        self.starts = starts = np.concatenate([[0], ends[:-1]])
        chosen = np.arange(len(ends)) if episodes is None else np.asarray(episodes, dtype=int)
        if chosen.ndim != 1:
            raise ConfigError(f"episodes must be a list of episode indices, got {episodes!r}")
        if len(chosen) and (chosen.min() < 0 or chosen.max() >= len(ends)):
            bad = chosen.min() if chosen.min() < 0 else chosen.max()
            raise ConfigError(f"{store.path} has {len(ends)} episodes; asked for {bad}")
        if success_only:
            outcomes = store.read("episode_outcome")
            chosen = chosen[outcomes[chosen] == OUTCOMES.index("success")]
        self.episodes = chosen
        self.depth_mm = store.read("depth_mm")
        self.velocity_h = store.read("velocity_h")
        self.goal_h = store.read("goal_h")
        self.per_step = {name: store.read(name) for name in PER_STEP}
        self.fallback = fallback = store.read("fallback")
        self._episode_start = np.zeros(store.committed.steps, dtype=np.int64)
        steps = []
        for e in chosen:
            self._episode_start[starts[e]:ends[e]] = starts[e]
            steps.append(np.arange(starts[e], ends[e]))
        index = np.concatenate(steps) if steps else np.zeros(0, dtype=np.int64)
        self.index = index[~fallback[index]] if skip_fallbacks else index
        bounds = store.bounds
        #: velocity and acceleration facet bounds (float[F]) and the minimum speed (m/s)
        self.bounds = {"velocity": np.asarray(bounds["velocity"], dtype=np.float32),
                       "acceleration": np.asarray(bounds["acceleration"], dtype=np.float32),
                       "min_speed": float(bounds["min_speed"])}

    def __len__(self) -> int:
        return len(self.index)

    def history_steps(self, step: int) -> np.ndarray:
        """int[k] store steps of the history of ``step``, oldest first, padded at the
        episode start."""
        return np.maximum(np.arange(step - self.history + 1, step + 1),
                          self._episode_start[step])

    def __getitem__(self, i: int) -> dict[str, torch.Tensor]:
        t = int(self.index[i])
        past = self.history_steps(t)
        sample = {
            "depth_m": torch.from_numpy(self.depth_mm[past].astype(np.float32) / 1000.0),
            "velocity_h": torch.from_numpy(self.velocity_h[past].astype(np.float32)),
            "goal_h": torch.from_numpy(self.goal_h[t].astype(np.float32)),
        }
        for name, values in self.per_step.items():
            sample[name] = torch.from_numpy(values[t].astype(np.float32))
        return sample


class WindowDataset(DemoDataset):
    """Windows of ``window`` consecutive steps of one episode, for training: the frames
    consecutive samples share are returned (and encoded) once.

    Item shapes: ``depth_m`` [W + k − 1, h, w] and ``velocity_h`` [W + k − 1, 3] (the k − 1
    history steps before the window, padded at the episode start, then the window);
    ``goal_h`` [W, 3]; the per-step targets and constraints with a leading W axis;
    ``valid`` [W] (0 where the expert fell back: leave those out of the loss). Each episode
    is tiled from its start; its last window is shifted back to end at the episode's end
    (episodes shorter than ``window`` are left out).
    """

    def __init__(self, path: str | Path, history: int = 10, window: int = 8, episodes=None,
                 success_only: bool = False) -> None:
        super().__init__(path, history, episodes, success_only, skip_fallbacks=False)
        if not isinstance(window, int) or window < 1:
            raise ConfigError(f"window must be a positive integer, got {window!r}")
        self.window = window
        firsts = []
        for e in self.episodes:
            s, t = int(self.starts[e]), int(self.ends[e])
            if t - s >= window:
                firsts += [min(a, t - window) for a in range(s, t, window)]
        self.firsts = np.asarray(sorted(set(firsts)), dtype=np.int64)

    def __len__(self) -> int:
        return len(self.firsts)

    def subset(self, episodes) -> WindowDataset:
        """The windows of ``episodes`` only (e.g. a train/validation split), sharing this
        dataset's arrays: the store is read once."""
        view = copy.copy(self)
        view.episodes = np.intersect1d(self.episodes, np.asarray(episodes, dtype=int))
        episode_of = np.searchsorted(self.ends, self.firsts, side="right")
        view.firsts = self.firsts[np.isin(episode_of, view.episodes)]
        return view

    def __getitem__(self, i: int) -> dict[str, torch.Tensor]:
        first = int(self.firsts[i])
        steps = np.arange(first, first + self.window)
        frames = np.concatenate([self.history_steps(first)[:-1], steps])
        goal = self.goal_h[steps].astype(np.float32)
        sample = {
            "depth_m": torch.from_numpy(self.depth_mm[frames].astype(np.float32) / 1000.0),
            "velocity_h": torch.from_numpy(self.velocity_h[frames].astype(np.float32)),
            "goal_h": torch.from_numpy(goal),
            "valid": torch.from_numpy((~self.fallback[steps]).astype(np.float32)),
        }
        for name, values in self.per_step.items():
            sample[name] = torch.from_numpy(values[steps].astype(np.float32))
        return sample
