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
MIRROR_Y = np.array([1.0, -1.0, 1.0])  # a heading-frame vector's mirror image (n = 2 or 3)
#: the keys whose last axis is a heading-frame vector (y at index 1)
VECTORS = ("velocity_h", "goal_h", "control_points_h", "accel_cmd_h", "halfspace_normals_h",
           "velocity_normals_h", "acceleration_normals_h", "headings_h")


def mirror(sample: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """A sample's left–right mirror image: the depth frames flipped across their columns
    and y negated in every heading-frame vector (velocities, goal, targets, the half-space
    and polytope normals, the min-speed headings). The polytopes are symmetric in y (their
    facets map onto facets with the same bounds), so the mirror is a sample of the mirrored
    scene under the same limits; offsets and validity are unchanged."""
    out = dict(sample)
    out["depth_m"] = sample["depth_m"].flip(-1)
    for key in VECTORS:
        if key in out:
            flipped = out[key].clone()
            flipped[..., 1] = -flipped[..., 1]
            out[key] = flipped
    return out


class DemoDataset(torch.utils.data.Dataset):
    """Steps of one store or of several (their episodes concatenated in the order given),
    optionally restricted to some episodes.

    Args:
        path: the store, or a list of stores (e.g. the expert's demonstrations and a DAgger
            run's rounds) with the same row shapes and the same polytope bounds.
        history: k, frames per sample.
        episodes: indices of the episodes to use (e.g. a train/validation split), numbered
            across the stores in order; all if None.
        success_only: drop episodes that did not end in success; a list: one flag per store
            (DAgger keeps its own episodes whatever their outcome).
        skip_fallbacks: drop steps at which the expert fell back (its plan is a brake).
    """

    def __init__(self, path: str | Path | list, history: int = 10, episodes=None,
                 success_only: bool | list[bool] = False, skip_fallbacks: bool = True) -> None:
        if not isinstance(history, int) or history < 1:
            raise ConfigError(f"history must be a positive integer, got {history!r}")
        paths = [path] if isinstance(path, (str, Path)) else list(path)
        if not paths:
            raise ConfigError("no dataset given")
        self.stores = stores = [DemoStore(p) for p in paths]
        for store in stores:
            store.verify()  # in full: the data must agree with their statistics
        self.history = history
        #: int[S + 1]: the episodes of store s are [store_episodes[s], store_episodes[s + 1])
        self.store_episodes = np.cumsum([0] + [s.committed.episodes for s in stores])
        offsets = np.cumsum([0] + [s.committed.steps for s in stores])
        self.ends = ends = np.concatenate([s.episode_ends() + o
                                           for s, o in zip(stores, offsets, strict=False)])
        self.starts = starts = np.concatenate([[0], ends[:-1]])
        chosen = np.arange(len(ends)) if episodes is None else np.asarray(episodes, dtype=int)
        if chosen.ndim != 1:
            raise ConfigError(f"episodes must be a list of episode indices, got {episodes!r}")
        if len(chosen) and (chosen.min() < 0 or chosen.max() >= len(ends)):
            bad = chosen.min() if chosen.min() < 0 else chosen.max()
            where = ", ".join(str(s.path) for s in stores)
            verb = "has" if len(stores) == 1 else "have"
            raise ConfigError(f"{where} {verb} {len(ends)} episodes; asked for {bad}")
        flags = success_only if isinstance(success_only, list) else [success_only] * len(stores)
        if len(flags) != len(stores):
            raise ConfigError(f"success_only has {len(flags)} flags for {len(stores)} stores")
        if any(flags):
            outcomes = self._read("episode_outcome")
            store_of = np.searchsorted(self.store_episodes, chosen, side="right") - 1
            keep = ~np.asarray(flags, dtype=bool)[store_of]
            chosen = chosen[keep | (outcomes[chosen] == OUTCOMES.index("success"))]
        self.episodes = chosen
        self.depth_mm = self._read("depth_mm")
        self.velocity_h = self._read("velocity_h")
        self.goal_h = self._read("goal_h")
        self.per_step = {name: self._read(name) for name in PER_STEP}
        self.fallback = fallback = self._read("fallback")
        self._episode_start = np.zeros(int(offsets[-1]), dtype=np.int64)
        steps = []
        for e in chosen:
            self._episode_start[starts[e]:ends[e]] = starts[e]
            steps.append(np.arange(starts[e], ends[e]))
        index = np.concatenate(steps) if steps else np.zeros(0, dtype=np.int64)
        self.index = index[~fallback[index]] if skip_fallbacks else index
        bounds = stores[0].bounds
        for store in stores[1:]:
            if not all(np.array_equal(store.bounds[k], bounds[k]) for k in bounds):
                raise ConfigError(f"{store.path} has other polytope bounds than "
                                  f"{stores[0].path}; they cannot be trained on together")
        #: velocity and acceleration facet bounds (float[F]) and the minimum speed (m/s)
        self.bounds = {"velocity": np.asarray(bounds["velocity"], dtype=np.float32),
                       "acceleration": np.asarray(bounds["acceleration"], dtype=np.float32),
                       "min_speed": float(bounds["min_speed"])}

    def _read(self, name: str) -> np.ndarray:
        """One array of every store, concatenated (rows of another shape: ConfigError)."""
        parts = [store.read(name) for store in self.stores]
        shapes = {part.shape[1:] for part in parts}
        if len(shapes) > 1:
            raise ConfigError(f"{name} has rows of shapes {sorted(shapes)} in "
                              f"{', '.join(str(s.path) for s in self.stores)}; they cannot "
                              f"be trained on together")
        return parts[0] if len(parts) == 1 else np.concatenate(parts)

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
    (episodes shorter than ``window`` are left out). With ``mirror`` the dataset is doubled:
    item ``len/2 + i`` is item ``i``'s mirror image (:func:`mirror`).
    """

    def __init__(self, path: str | Path | list, history: int = 10, window: int = 8,
                 episodes=None, success_only: bool | list[bool] = False,
                 mirror: bool = False) -> None:
        super().__init__(path, history, episodes, success_only, skip_fallbacks=False)
        if not isinstance(window, int) or window < 1:
            raise ConfigError(f"window must be a positive integer, got {window!r}")
        self.window, self.mirror = window, bool(mirror)
        firsts = []
        for e in self.episodes:
            s, t = int(self.starts[e]), int(self.ends[e])
            if t - s >= window:
                firsts += [min(a, t - window) for a in range(s, t, window)]
        self.firsts = np.asarray(sorted(set(firsts)), dtype=np.int64)

    def __len__(self) -> int:
        return len(self.firsts) * (2 if self.mirror else 1)

    def subset(self, episodes, mirror: bool = False) -> WindowDataset:
        """The windows of ``episodes`` only (e.g. a train/validation split), with their
        mirror images or not, sharing this dataset's arrays: the store is read once."""
        view = copy.copy(self)
        view.mirror = bool(mirror)
        view.episodes = np.intersect1d(self.episodes, np.asarray(episodes, dtype=int))
        episode_of = np.searchsorted(self.ends, self.firsts, side="right")
        view.firsts = self.firsts[np.isin(episode_of, view.episodes)]
        return view

    def __getitem__(self, i: int) -> dict[str, torch.Tensor]:
        if i >= len(self.firsts):
            return mirror(self[i - len(self.firsts)])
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
