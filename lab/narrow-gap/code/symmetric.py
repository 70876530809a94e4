"""Symmetric inference, removed from the package's student planner (README here).

``SymmetricStudent(checkpoint=..., backend=...)`` flies the mean of the network and its
mirror image: a second stream of the same network is given each step's depth image flipped
left–right and the heading-frame velocity and goal negated in y; its output (control points
float[M, m+1, n] or accelerations float[H, n], heading frame) is negated in y again and
averaged with the first stream's. The policy is then exactly left–right symmetric. Measured
on the shipped models it did not help (the Narrow Gap at the validation seeds: 70 against
79 %), which is why the package dropped it. Fly it with ``pilot.sim.run_episode``.
"""

from __future__ import annotations

import numpy as np

from pilot.deploy.runtime import Runtime
from pilot.planners.student import FLIP_Y, StudentPlanner, TorchStep


class SymmetricNetwork:
    """Two streams of one network behind the ``reset`` / ``step`` interface."""

    def __init__(self, network, mirror) -> None:
        self.network, self.mirror = network, mirror
        self.config, self.path = network.config, getattr(network, "path", None)

    @property
    def last_nonfinite_pixels(self) -> int:
        return self.network.last_nonfinite_pixels

    def reset(self) -> None:
        self.network.reset()
        self.mirror.reset()

    def step(self, depth_m: np.ndarray, velocity_h: np.ndarray, goal_h: np.ndarray
             ) -> np.ndarray:
        output = self.network.step(depth_m, velocity_h, goal_h)
        mirrored = self.mirror.step(depth_m[:, ::-1].copy(), velocity_h * FLIP_Y,
                                    goal_h * FLIP_Y)
        return 0.5 * (output + mirrored * FLIP_Y[:output.shape[-1]])


class SymmetricStudent(StudentPlanner):
    """The ``pilot`` student with symmetric inference (module docstring)."""

    def _load(self, checkpoint) -> None:
        super()._load(checkpoint)
        second = (TorchStep(checkpoint, self.variant, self.threads) if self.backend == "torch"
                  else Runtime(self.network.path, threads=self.threads))
        self.network = SymmetricNetwork(self.network, second)
