"""The student as a planner: ``pilot.planners.make("pilot", checkpoint=...)``.

Streaming, as onboard: each ``plan`` encodes only the newest depth frame, keeps the last k
encoder features (with their velocities) in a ring buffer — filled with the first one at
the start of a trial, as the training data is padded — and runs the TCN + MLP head on it.
The network's heading-frame output becomes a world-frame plan: control points directly;
``pilot-a``'s accelerations are integrated from the current velocity (piecewise constant
over Δt = T_h / H) and fitted by a Bézier pinned at the vehicle.

Non-finite depth pixels (NaN, ±inf) are read as no return (the model's max range) and
counted: ``plan.info["nonfinite_pixels"]`` per step, summed per trial by the episode log.
"""

from __future__ import annotations

from collections import deque
from pathlib import Path
from typing import ClassVar

import numpy as np
import torch

from pilot.deploy.runtime import fill_nonfinite
from pilot.geometry.bezier import PiecewiseBezier, fit_positions
from pilot.planners.base import EpisodeContext, Observation, Plan, Planner
from pilot.policy.checkpoint import SHIPPED, CheckpointError, load_checkpoint
from pilot.validation import check_choice
from pilot.world import Arena

BACKENDS = ("torch", "onnx")


class StudentPlanner(Planner):
    """Options: ``checkpoint`` (a ``.safetensors`` file; the shipped model when omitted,
    for ``pilot`` only), ``threads`` (default 1, one per trial worker) and ``backend``:
    ``torch`` (eager) or ``onnx`` (the checkpoint exported to a temporary ONNX file and run
    by :class:`pilot.deploy.Runtime`, i.e. what would fly onboard)."""

    name: ClassVar[str] = "pilot"
    variant: ClassVar[str] = "pilot"

    def __init__(self, checkpoint: str | None = None, threads: int = 1,
                 backend: str = "torch") -> None:
        check_choice(backend, BACKENDS, "backend")
        if checkpoint is None:
            if self.variant != "pilot":
                raise CheckpointError(f"planner {self.name!r} needs --checkpoint (only the "
                                      f"'pilot' variant is shipped)")
            checkpoint = SHIPPED
        self.checkpoint = str(checkpoint)
        self.model, self.training = load_checkpoint(checkpoint, {"variant": self.variant})
        self.threads = int(threads)
        self.backend = backend
        self.runtime = None
        if backend == "onnx":
            import tempfile

            from pilot.deploy import Runtime
            from pilot.deploy.export import export_onnx

            self._tmp = tempfile.TemporaryDirectory(prefix="pilot-onnx-")
            path = export_onnx(checkpoint, Path(self._tmp.name) / "model.onnx")
            self.runtime = Runtime(path, threads=self.threads)

    def reset(self, context: EpisodeContext) -> None:
        super().reset(context)
        c, b = self.model.config, context.basis
        mine = (c.segments, c.degree, c.segment_duration_s, c.plan_dim)
        theirs = (b.num_segments, b.degree, b.segment_duration, b.dim)
        if mine != theirs:
            raise CheckpointError(f"{self.checkpoint}: trained for plans (M, m, T_s, n) = "
                                  f"{mine}, the episode flies {theirs}")
        if context.platform != c.platform:
            raise CheckpointError(f"{self.checkpoint}: trained for the {c.platform}, not the "
                                  f"{context.platform}")
        torch.set_num_threads(self.threads)
        if self.runtime is not None:
            self.runtime.reset()
        self._buffer: deque[torch.Tensor] = deque(maxlen=c.history)
        horizon = c.segments * c.segment_duration_s
        self._dt = horizon / c.horizon_samples
        self._fit_times = np.linspace(0.0, horizon, 4 * b.num_points)

    @torch.no_grad()
    def step(self, depth_m: np.ndarray, velocity_h: np.ndarray, goal_h: np.ndarray
             ) -> tuple[np.ndarray, int]:
        """One streaming step: the network output (heading frame) and the count of non-finite
        pixels replaced."""
        if self.runtime is not None:
            output = self.runtime.step(depth_m, velocity_h, goal_h)
            return output, self.runtime.last_nonfinite_pixels
        c = self.model.config
        depth, count = fill_nonfinite(depth_m, c.max_depth_m)
        feature = self.model.encode(torch.from_numpy(depth)[None],
                                    torch.as_tensor(velocity_h, dtype=torch.float32)[None])
        if not self._buffer:
            self._buffer.extend([feature] * c.history)
        else:
            self._buffer.append(feature)
        window = torch.stack(list(self._buffer), dim=1)  # [1, k, D]
        goal = torch.as_tensor(goal_h, dtype=torch.float32)[None]
        return self.model.head(window, goal)[0].numpy().astype(float), count

    def plan(self, observation: Observation, privileged: Arena | None = None) -> Plan:
        n = self.context.basis.dim
        output, count = self.step(observation.depth_m[-1], observation.velocity_h,
                                  observation.goal_h)
        r_wh = observation.rotation_wh[:n, :n]
        p0 = observation.position_w[:n]
        basis = self.context.basis
        if self.model.config.target == "acceleration":
            accelerations_w = output @ r_wh.T  # [H, n]
            samples = self._integrate(p0, observation.velocity_w[:n], accelerations_w)
            points = fit_positions(basis, self._fit_times, samples, p0)
        else:
            points = output @ r_wh.T + p0
        return Plan(trajectory=PiecewiseBezier(points, basis.segment_duration),
                    info={"nonfinite_pixels": count})

    def _integrate(self, p0: np.ndarray, v0: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Positions at ``_fit_times`` under piecewise-constant accelerations a[i] on
        [iΔt, (i+1)Δt)."""
        dt, t = self._dt, self._fit_times
        index = np.minimum((t / dt).astype(int), len(a) - 1)
        # state at the start of each interval
        v_start = v0 + np.concatenate([np.zeros((1, len(v0))), np.cumsum(a * dt, 0)[:-1]])
        p_start = p0 + np.concatenate([np.zeros((1, len(p0))),
                                       np.cumsum(v_start[:-1] * dt + 0.5 * a[:-1] * dt**2, 0)])
        tau = (t - index * dt)[:, None]
        return p_start[index] + v_start[index] * tau + 0.5 * a[index] * tau**2


class PilotS(StudentPlanner):
    name = variant = "pilot-s"


class PilotA(StudentPlanner):
    name = variant = "pilot-a"


class PilotH5(StudentPlanner):
    name = variant = "pilot-h5"


class PilotH15(StudentPlanner):
    name = variant = "pilot-h15"
