"""The student as a planner: ``pilot.planners.make("pilot", checkpoint=..., backend=...)``.

Streaming, as onboard: each ``plan`` encodes only the newest depth frame, keeps the last k
encoder features (with their velocities) in a ring buffer — filled with the first one at
the start of a trial, as the training data is padded — and runs the TCN + MLP head on it.
The network's heading-frame output becomes a world-frame plan: control points directly;
``pilot-a``'s accelerations are integrated from the current velocity (piecewise constant
over Δt = T_h / H) and fitted by a Bézier pinned at the vehicle.

Backends (the ``backend`` option):

- ``onnx`` (the default, and all the core install has): the ONNX graph on onnxruntime
  through :class:`pilot.deploy.Runtime`, i.e. what flies onboard. The checkpoint is an
  ``.onnx`` file (``pilot``: the shipped one when omitted); a ``.safetensors`` checkpoint is
  first exported to a temporary ONNX file, which needs torch.
- ``torch``: the eager model (``pilot-uav[train]``); the checkpoint is a ``.safetensors``
  file (``pilot``: the shipped one when omitted).

With ``limits`` (the default) the plan is projected into the vehicle's speed and
acceleration polytopes, starting in the state of the previous projected plan (on the first
step the observed velocity and zero acceleration; :mod:`pilot.planners.limits`); a step
the projection cannot solve flies the network's own plan and is counted as a fallback.
``limits=false`` flies the network's control points as they come. The projection knows no
minimum speed: for the fixed-wing it bounds the speed and acceleration only.

``geofence=true`` (off by default, needs ``limits``) also keeps the plan inside the
episode's region less the vehicle radius (``EpisodeContext.bounds``: the flight band and
the arena's sides): the student is then told the region it must stay in, as the expert's
flight-band constraint and EGO's map box are, and as a deployed vehicle's geofence would
be. The network itself never sees it. The box is soft (:mod:`pilot.planners.limits`): a
step on which no plan within the limits keeps it brakes as hard as they allow and is
counted (the event ``geofence_outside``).

The depth guard (``guard``; needs ``limits`` and a vehicle that can stop) checks each
projected plan against the depth points the camera has shown over the last second, carried
into the world frame by odometry, for a clearance of the vehicle radius + ``guard_margin_m``
over the horizon; a plan that lacks it is repaired by the projection QP with half-spaces
from the nearest observed points, or else replaced by a braking plan (the events
``guard_repair``, ``guard_brake``, ``guard_short``; :mod:`pilot.planners.guard`). By default
(``guard`` unset) it is on for ``pilot`` on the quadrotor with ``limits`` — the rule of
lab/depth-guard decided that at the validation seeds — and off for the other students
(``pilot-paper`` and the ablations fly as the paper's), on the fixed-wing and without
``limits``; ``guard=true`` / ``guard=false`` say so explicitly.

Shipped models, by platform and planner name (:data:`pilot.models.SHIPPED`): for the
quadrotor ``pilot`` is the generalist (varied scenes + DAgger), ``pilot-paper`` the
paper-protocol student (expert demonstrations in the cylinder training arenas, as the paper
trains PILOT) and ``pilot-s`` / ``-a`` / ``-h5`` / ``-h15`` its ablations; for the fixed-wing
``pilot`` and ``pilot-s``. Without a ``checkpoint`` the planner loads the quadrotor's model
and, when a trial resets it on another platform, that platform's.

Non-finite depth pixels (NaN, ±inf) are read as no return (the model's max range) and
counted: ``plan.info["nonfinite_pixels"]`` per step, summed per trial by the episode log.
"""

from __future__ import annotations

import json
import tempfile
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from pilot.deploy.runtime import Runtime, check_inputs, check_output
from pilot.domain import bounded, check_domains
from pilot.errors import CheckpointError, ConfigError, require_torch
from pilot.geometry.bezier import PiecewiseBezier, fit_positions
from pilot.models import shipped_files
from pilot.planners.base import EpisodeContext, Observation, Plan, Planner
from pilot.planners.guard import DepthGuard, guard_times
from pilot.planners.limits import DynamicProjection, region_box
from pilot.validation import check_choice

if TYPE_CHECKING:
    from pilot.world import Arena

BACKENDS = ("onnx", "torch")
#: the left–right mirror in the heading frame (y, the vehicle's left, negated)
FLIP_Y = np.array([1.0, -1.0, 1.0])


@dataclass(frozen=True)
class StudentOptions:
    """Options of every student planner.

    Attributes:
        checkpoint: an ``.onnx`` export or a ``.safetensors`` checkpoint; None: the planner's
            shipped model.
        threads: intra-op threads of the network (1: one per trial worker).
        backend: ``onnx`` (onnxruntime, the default) or ``torch`` (needs ``[train]``).
        limits: project each plan into the dynamic limits (:mod:`pilot.planners.limits`).
        geofence: the projection also keeps the plan inside the episode's region (needs
            ``limits``).
        guard: check each plan against the observed depth points, repair or brake
            (:mod:`pilot.planners.guard`; needs ``limits``); None: the planner's default
            (:attr:`StudentPlanner.guard_default`, on the quadrotor with ``limits``).
        guard_margin_m: the guard's clearance beyond the vehicle radius (m).
    """

    checkpoint: str | None = None
    threads: int = bounded(1, ge=1, le=1024, kind="computational",
                           note="intra-op threads: past the machine's cores there is no "
                                "speed-up, and no machine here has 1024")
    backend: str = "onnx"
    limits: bool = True
    geofence: bool = False
    guard: bool | None = None
    guard_margin_m: float = bounded(0.1, ge=0.0, le=2.0, unit="m", kind="physical",
                                    note="beyond 2 m no doorway of the arenas passes")

    def __post_init__(self) -> None:
        check_choice(self.backend, BACKENDS, "backend")
        check_domains(self)
        for name in ("geofence", "guard"):
            if getattr(self, name) and not self.limits:
                raise ConfigError(f"{name}=true needs limits=true (its rows are the limits "
                                  f"projection's)")


class TorchStep:
    """The eager model behind :class:`Runtime`'s ``reset`` / ``step`` interface."""

    def __init__(self, checkpoint: str | Path, variant: str, threads: int) -> None:
        self.torch = require_torch("backend=torch")
        from pilot.policy.checkpoint import load_checkpoint

        if Path(checkpoint).suffix == ".onnx":
            raise CheckpointError(f"{checkpoint}: backend=torch needs a .safetensors "
                                  f"checkpoint, not an ONNX file (use backend=onnx)")
        self.model, _ = load_checkpoint(checkpoint, {"variant": variant})
        self.config: dict[str, Any] = self.model.config.to_dict()
        self.threads = threads
        self.last_nonfinite_pixels = 0
        self.reset()

    def reset(self) -> None:
        self.torch.set_num_threads(self.threads)
        self._buffer: deque = deque(maxlen=self.config["history"])

    def step(self, depth_m: np.ndarray, velocity_h: np.ndarray, goal_h: np.ndarray
             ) -> np.ndarray:
        """One streaming step under the runtime's input rule (:func:`check_inputs`)."""
        torch, c = self.torch, self.config
        depth, velocity, goal, self.last_nonfinite_pixels = check_inputs(
            depth_m, velocity_h, goal_h, (c["depth_height"], c["depth_width"]),
            c["max_depth_m"])
        with torch.no_grad():
            feature = self.model.encode(torch.from_numpy(depth)[None],
                                        torch.from_numpy(velocity))
            if not self._buffer:
                self._buffer.extend([feature] * self._buffer.maxlen)
            else:
                self._buffer.append(feature)
            window = torch.stack(list(self._buffer), dim=1)  # [1, k, D]
            return check_output(self.model.head(window, torch.from_numpy(goal))[0].numpy())


def _check_variant(checkpoint: str | Path, found: Any, variant: str) -> None:
    if found != variant:
        raise CheckpointError(f"{checkpoint}: a {found!r} model, not {variant!r}")


def onnx_runtime(checkpoint: str | Path, variant: str, threads: int,
                 keep: list) -> Runtime:
    """A :class:`Runtime` of ``checkpoint``: an ``.onnx`` file as it is; a ``.safetensors``
    checkpoint exported first into a temporary directory (appended to ``keep``, which must
    outlive the runtime), its variant checked before the export (which takes seconds)."""
    path = Path(checkpoint)
    if path.suffix != ".onnx":
        require_torch(f"backend=onnx with the .safetensors checkpoint {path} (an ONNX export)")
        from pilot.deploy.export import export_onnx
        from pilot.policy.checkpoint import read_metadata

        config = json.loads(read_metadata(path).get("policy_config", "{}"))
        _check_variant(checkpoint, config.get("variant"), variant)
        tmp = tempfile.TemporaryDirectory(prefix="pilot-onnx-")
        keep.append(tmp)
        path = export_onnx(path, Path(tmp.name) / "model.onnx")
    runtime = Runtime(path, threads=threads)
    _check_variant(checkpoint, runtime.config.get("variant"), variant)
    return runtime


class StudentPlanner(Planner):
    """The PILOT student (see the module docstring; options: :class:`StudentOptions`)."""

    name: ClassVar[str] = "pilot"
    variant: ClassVar[str] = "pilot"
    options_type: ClassVar[type] = StudentOptions
    #: whether the depth guard is on when ``guard`` is unset (quadrotor, with limits)
    guard_default: ClassVar[bool] = True

    def __init__(self, checkpoint: str | None = None, threads: int = 1,
                 backend: str = "onnx", limits: bool = True, geofence: bool = False,
                 guard: bool | None = None, guard_margin_m: float = 0.1) -> None:
        StudentOptions(checkpoint, threads, backend, limits, geofence, guard,
                       guard_margin_m)  # checks
        self.threads, self.backend, self.limits = threads, backend, bool(limits)
        self.geofence = bool(geofence)
        self.guard_on = None if guard is None else bool(guard)
        self.guard_margin_m = float(guard_margin_m)
        self.shipped = checkpoint is None  # follow the platform of each trial
        self._projection: DynamicProjection | None = None
        self.guard: DepthGuard | None = None
        self._keep: list = []  # temporary export directories
        self._load(self._shipped_checkpoint("quadrotor") if checkpoint is None else checkpoint)

    def _shipped_checkpoint(self, platform: str) -> str:
        files = shipped_files(self.name, platform)
        if files is None:
            raise CheckpointError(f"planner {self.name!r} has no shipped model for the "
                                  f"{platform}: give one with --planner-option checkpoint=FILE")
        return str(files["onnx" if self.backend == "onnx" else "safetensors"])

    def _load(self, checkpoint: str | Path) -> None:
        self.checkpoint = str(checkpoint)
        if self.backend == "torch":
            self.network: Runtime | TorchStep = TorchStep(checkpoint, self.variant,
                                                          self.threads)
        else:
            self.network = onnx_runtime(checkpoint, self.variant, self.threads, self._keep)
        self.config: dict[str, Any] = self.network.config

    def reset(self, context: EpisodeContext) -> None:
        super().reset(context)
        if self.shipped and context.platform != self.config["platform"]:
            self._load(self._shipped_checkpoint(context.platform))
        c, b = self.config, context.basis
        mine = (c["segments"], c["degree"], c["segment_duration_s"], c["plan_dim"])
        theirs = (b.num_segments, b.degree, b.segment_duration, b.dim)
        if mine != theirs:
            raise CheckpointError(f"{self.checkpoint}: trained for plans (M, m, T_s, n) = "
                                  f"{mine}, the episode flies {theirs}")
        if context.platform != c["platform"]:
            raise CheckpointError(f"{self.checkpoint}: trained for the {c['platform']}, not "
                                  f"the {context.platform}")
        self.network.reset()
        self._previous = None
        guard = self.guard_on
        if guard is None:
            guard = self.guard_default and self.limits and context.platform == "quadrotor"
        if self.limits:
            box = region_box(context) if self.geofence else None
            times = guard_times(b.horizon) if guard else None
            self._projection = DynamicProjection(b, context.max_speed, context.max_acceleration,
                                                 box, times)
        self.guard = None
        if guard:
            self.guard = DepthGuard(context, self._projection,
                                    (c["depth_height"], c["depth_width"]), self.guard_margin_m)
        horizon = c["segments"] * c["segment_duration_s"]
        self._dt = horizon / c["horizon_samples"]
        self._fit_times = np.linspace(0.0, horizon, 4 * b.num_points)

    def plan(self, observation: Observation, privileged: Arena | None = None) -> Plan:
        depth = observation.depth_m[-1]
        output = self.network.step(depth, observation.velocity_h, observation.goal_h)
        n = self.context.basis.dim
        r_wh = observation.rotation_wh[:n, :n]
        p0 = observation.position_w[:n]
        basis = self.context.basis
        if self.config["target"] == "acceleration":
            accelerations_w = output @ r_wh.T  # [H, n]
            samples = integrate_accelerations(p0, observation.velocity_w[:n], accelerations_w,
                                              self._dt, self._fit_times)
            points = fit_positions(basis, self._fit_times, samples, p0)
        else:
            points = output @ r_wh.T + p0
        info: dict[str, Any] = {"nonfinite_pixels": self.network.last_nonfinite_pixels}
        if self.limits:
            points = self._project(points, observation, info)
        return Plan(trajectory=PiecewiseBezier(points, basis.segment_duration), info=info)

    def _project(self, points: np.ndarray, observation: Observation,
                 info: dict[str, Any]) -> np.ndarray:
        """``points`` projected into the limits from the previous projected plan's state
        (:mod:`pilot.planners.limits`), then guarded (with ``guard``); the network's own on
        a failed solve (flagged)."""
        n = self.context.basis.dim
        if self._previous is None:
            v0, a0 = observation.velocity_w[:n], np.zeros(n)
        else:
            previous, made_at = self._previous
            v0, a0 = self._projection.state_at(previous, observation.time_s - made_at)
        outside = self._projection.outside
        projected = self._projection.project(points, observation.position_w[:n], v0, a0)
        if self._projection.outside > outside:
            info.setdefault("events", []).append("geofence_outside")  # counted by the log
        if projected is None:
            info["fallback"] = True  # counted by the episode log
            if self.guard is None:
                self._previous = None
                return points
            projected = points  # the guard checks the network's own plan
        if self.guard is not None:
            projected, events = self.guard.apply(points, projected, observation, v0, a0)
            if events:
                info.setdefault("events", []).extend(events)
        self._previous = (projected, observation.time_s)
        return projected


def integrate_accelerations(p0: np.ndarray, v0: np.ndarray, a: np.ndarray, dt: float,
                            times: np.ndarray) -> np.ndarray:
    """Positions float[T, n] at ``times`` (s) from p0 (m) and v0 (m/s) under the
    piecewise-constant accelerations a[i] (float[H, n], m/s²) on [iΔt, (i+1)Δt); the last one
    holds past HΔt."""
    index = np.minimum((times / dt).astype(int), len(a) - 1)
    # state at the start of each interval
    v_start = v0 + np.concatenate([np.zeros((1, len(v0))), np.cumsum(a * dt, 0)[:-1]])
    p_start = p0 + np.concatenate([np.zeros((1, len(p0))),
                                   np.cumsum(v_start[:-1] * dt + 0.5 * a[:-1] * dt**2, 0)])
    tau = (times - index * dt)[:, None]
    return p_start[index] + v_start[index] * tau + 0.5 * a[index] * tau**2


class PilotPaper(StudentPlanner):
    """The paper-protocol student (its own shipped model)."""

    name, variant = "pilot-paper", "pilot"
    guard_default = False


class PilotS(StudentPlanner):
    name = variant = "pilot-s"
    guard_default = False


class PilotA(StudentPlanner):
    name = variant = "pilot-a"
    guard_default = False


class PilotH5(StudentPlanner):
    name = variant = "pilot-h5"
    guard_default = False


class PilotH15(StudentPlanner):
    name = variant = "pilot-h15"
    guard_default = False
