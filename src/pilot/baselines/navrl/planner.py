"""``navrl``: a NavRL-style planner (Xu et al., RA-L 2025), non-privileged: its 144 rays
march through a voxel map it builds from depth and odometry (docs/baselines.md).

Each ``plan`` call (10 Hz):

1. integrate the newest depth frame into the :class:`~pilot.mapping.VoxelMap` (NavRL preset:
   2-voxel inflation, which ``inflation_voxels`` changes; 5 m local box) over the arena's
   bounds: beyond its side walls is occupied (as upstream; the training rays see those
   walls too), while a ray leaving through the flight band's floor or ceiling reads free
   (the training rays meet neither);
2. march the 144 rays (:func:`~pilot.baselines.navrl.observation.march_rays`) from the
   odometry position, in the goal frame fixed at the trial's first call;
3. gating (``gating``): when no front ray reads a hit within 3.8 m, fly straight at the goal
   at ``action_limit``, as upstream; otherwise the policy's Beta mean → velocity;
4. the safety shield (``shield``; :mod:`pilot.baselines.navrl.shield`) on the rays' hits,
   its per-axis speed box the vehicle's max speed (upstream: a ball of √3 × the action
   limit; the norm is clipped next anyway);
5. upstream's slow-down to 0.5 m/s within 3 m of the goal only with ``slow_down`` (off by
   default: the harness declares success at 0.5 m, and 2.5 m at 0.5 m/s costs 5 s);
6. the velocity, its norm clipped to the vehicle's max speed, as ``Plan(velocity_command_w)``
   (the harness flies it as a constant-velocity trajectory).

Flies in 3D (upstream's ``height_control=True``): the Narrow Gap's openings need v_z.

Weights (``checkpoint``): None flies the shipped ONNX export on onnxruntime (the core
install); an ``.onnx`` file likewise; a ``.safetensors`` file of ours or a released NavRL
``.pt`` checkpoint (``navrl_checkpoint.pt``, mapped key by key,
:func:`~pilot.baselines.navrl.network.load_network`) runs on torch (``pilot-uav[train]``).

``Plan.info``: ``map_s``, ``rays_s``, ``policy_s``, ``shield_s`` (s) and ``events``, counted by
the episode log: ``direct`` (gated off: straight at the goal), ``shield`` (the shield's QP
ran), ``shield_failed`` (it did not solve: the unshielded velocity flew);
``nonfinite_pixels`` counts NaN/inf depth pixels (read as no return by the map).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pilot.baselines.camera import camera_model
from pilot.baselines.navrl import observation as nav
from pilot.baselines.navrl.shield import ShieldConfig, shield
from pilot.domain import bounded, check_domains
from pilot.errors import CheckpointError, ConfigError, require_torch
from pilot.mapping.voxel import NAVRL_MAP, VoxelMap
from pilot.models import shipped_files
from pilot.planners.base import EpisodeContext, Observation, Plan, Planner

SLOW_DOWN = (0.3, 3.0, 0.5)  # within (lo, hi) m of the goal, fly at 0.5 m/s


@dataclass(frozen=True)
class NavRLOptions:
    """Attributes:
        checkpoint: ``.onnx``, ``.safetensors`` or a NavRL ``.pt`` file; None: the shipped one.
        shield: apply the safety shield.
        gating: fly straight at the goal when nothing is in front (upstream's rule).
        slow_down: upstream's 0.5 m/s within 3 m of the goal.
        action_limit: the action's per-axis speed scale (m/s; NavRL trains with 2).
        inflation_voxels: the map's inflation (NavRL's preset: 2 voxels, its 0.3 m robot; 0
            shows the rays the occupied voxels as they are, nearest to the exact rays the
            policy trained on).
        threads: intra-op threads of the network.
    """

    checkpoint: str | None = None
    shield: bool = True
    gating: bool = True
    slow_down: bool = False
    action_limit: float = bounded(
        nav.ACTION_LIMIT_MPS, gt=0, le=20, unit="m/s",
        note="no quadrotor here flies faster (the command is clipped to the vehicle's max "
             "speed, 3 m/s by default)")
    inflation_voxels: int = bounded(
        NAVRL_MAP.inflation_voxels[0], ge=0, le=5, unit="voxels",
        note="0.5 m a side at the map's 0.1 m voxels, over 3× the vehicle's 0.15 m radius: "
             "the arenas' 1.3 m openings close")
    threads: int = bounded(1, ge=1, le=256, kind="computational",
                           note="onnxruntime's intra-op threads: more than any machine here "
                                "has cores")

    def __post_init__(self) -> None:
        check_domains(self)


class OnnxPolicy:
    """The exported actor on onnxruntime: float32[152] → action float[3] in [0, 1]."""

    def __init__(self, path: Path, threads: int) -> None:
        import onnxruntime as ort

        options = ort.SessionOptions()
        options.intra_op_num_threads, options.inter_op_num_threads = threads, 1
        try:
            self.session = ort.InferenceSession(str(path), options,
                                                providers=["CPUExecutionProvider"])
        except Exception as err:  # onnxruntime raises its own kinds on a bad file
            raise CheckpointError(f"cannot load NavRL ONNX {str(path)!r}: "
                                  f"{str(err).splitlines()[0]}") from None
        inputs = self.session.get_inputs()
        if len(inputs) != 1 or inputs[0].shape[-1] != nav.OBSERVATION_SIZE:
            raise CheckpointError(f"{path.name}: not a NavRL actor (needs one input of "
                                  f"{nav.OBSERVATION_SIZE} numbers)")
        self.input = inputs[0].name

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        return self.session.run(None, {self.input: observation[None]})[0][0]


class TorchPolicy:
    """A :class:`~pilot.baselines.navrl.network.NavRLNetwork` on torch."""

    def __init__(self, path: Path, threads: int) -> None:
        self.torch = require_torch(f"the NavRL checkpoint {path.name}")
        from pilot.baselines.navrl.network import load_network

        self.network = load_network(path)
        self.threads = threads

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        self.torch.set_num_threads(self.threads)
        with self.torch.no_grad():
            return self.network(self.torch.from_numpy(observation)[None]).numpy()[0]


def load_policy(checkpoint: str | None, threads: int) -> OnnxPolicy | TorchPolicy:
    if checkpoint is None:
        files = shipped_files("navrl")
        return OnnxPolicy(files["onnx"], threads)
    path = Path(checkpoint)
    if not path.is_file():
        raise CheckpointError(f"NavRL checkpoint {checkpoint!r} does not exist")
    return OnnxPolicy(path, threads) if path.suffix == ".onnx" else TorchPolicy(path, threads)


class NavRLPlanner(Planner):
    name = "navrl"
    options_type = NavRLOptions

    def __init__(self, **options) -> None:
        self.options = NavRLOptions(**options)
        self.policy = load_policy(self.options.checkpoint, self.options.threads)
        self.shield_config = ShieldConfig()
        self._dirs_g = nav.ray_directions_g()

    def reset(self, context: EpisodeContext) -> None:
        if context.platform != "quadrotor":
            raise ConfigError(f"navrl flies the quadrotor only, not the {context.platform}")
        super().reset(context)
        self.map: VoxelMap | None = None
        self.rotation_wg: np.ndarray | None = None

    def _build_map(self, depth_shape: tuple[int, int]) -> None:
        bounds = self.context.bounds
        config = NAVRL_MAP.replace(inflation_voxels=(self.options.inflation_voxels,) * 3)
        self.map = VoxelMap(bounds.lo, bounds.hi, camera_model(self.context.platform,
                                                               depth_shape), config)

    def plan(self, observation: Observation, privileged=None) -> Plan:
        ctx, opt = self.context, self.options
        started = time.perf_counter()
        depth = observation.depth_m[-1]
        if self.map is None:
            self._build_map(depth.shape)
        self.map.integrate(depth, observation.position_w, observation.rotation_wb)
        mapped = time.perf_counter()
        position, velocity = observation.position_w, observation.velocity_w
        if self.rotation_wg is None:  # the goal frame of the trial: start → goal
            self.rotation_wg = nav.goal_frame(position, ctx.goal_w)
            self._dirs_w = self._dirs_g @ self.rotation_wg.T
        distances = nav.march_rays(self.map.inflated, self.map.lo, self.map.resolution,
                                   np.asarray(position, float), self._dirs_w)
        x = nav.observation_vector(nav.state_vector(position, velocity, ctx.goal_w,
                                                    self.rotation_wg), distances)
        rays = time.perf_counter()
        events = []
        if not opt.gating or nav.front_gate(x[nav.STATE_SIZE:]):
            v = nav.velocity_command(self.policy(x), self.rotation_wg, np.inf, opt.action_limit)
        else:
            events.append("direct")
            to_goal = ctx.goal_w - position
            v = to_goal / max(float(np.linalg.norm(to_goal)), 1e-9) * opt.action_limit
        policy = time.perf_counter()
        if opt.shield:
            hit = distances < nav.RAY_RANGE_M
            result = shield(v, position, position + self._dirs_w[hit] * distances[hit, None],
                            ctx.max_speed, self.shield_config)
            v = result.velocity_w
            events += ["shield"] * result.active + ["shield_failed"] * result.failed
        distance = float(np.linalg.norm(ctx.goal_w - position))
        lo, hi, slow = SLOW_DOWN
        if opt.slow_down and lo < distance < hi and np.linalg.norm(v) > slow:
            v = v / np.linalg.norm(v) * slow
        speed = float(np.linalg.norm(v))
        if speed > ctx.max_speed:
            v = v * (ctx.max_speed / speed)
        done = time.perf_counter()
        return Plan(velocity_command_w=np.asarray(v, float), info={
            "map_s": mapped - started, "rays_s": rays - mapped, "policy_s": policy - rays,
            "shield_s": done - policy, "events": events,
            "nonfinite_pixels": int(np.count_nonzero(~np.isfinite(depth)))})
