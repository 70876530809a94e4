"""The onboard piece: ``Runtime(model.onnx).step(depth_m, velocity_h, goal_h)``.

The ONNX graph (written by :func:`pilot.deploy.export.export_onnx`) is one streaming step
with its state made explicit: it encodes the newest frame and runs the TCN + MLP head on
the last k features, returning the output and the updated feature buffer, which this class
keeps between calls (``reset()`` between flights: the first step of a flight fills the
buffer with its own feature, as training pads the history). Depends on numpy and
onnxruntime only.

Units and frames: ``depth_m`` float[H, W] z-depth in metres (0: invalid pixel; NaN/inf are
read as no return, i.e. the model's max range, and counted in ``nonfinite_pixels``);
``velocity_h`` float[3] m/s and ``goal_h`` float[3] m (goal relative to the vehicle) in the
heading frame: gravity-aligned, x along the vehicle's heading (yaw only; the body frame
with roll and pitch removed — see :mod:`pilot.data.schema`). The output is float[M, m+1, n]
control points in metres, heading frame relative to the vehicle (``pilot-a``: float[H, n]
accelerations, m/s²).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from pilot.errors import NonFiniteError, RuntimeInputError
from pilot.geometry.bezier import PiecewiseBezier
from pilot.validation import check_format, drop_retired

ONNX_FORMAT = "pilot-onnx"
ONNX_SCHEMA_VERSION = 2
#: finite depth beyond this many times the max range is taken for a unit mistake (mm)
UNIT_FACTOR = 10.0
#: bounds on the vector inputs beyond which a value is taken for a unit or frame mistake
MAX_SPEED_MPS = 100.0
MAX_GOAL_M = 1.0e5


def _vector(name: str, x, limit: float) -> np.ndarray:
    """3 finite numbers of magnitude ≤ ``limit`` (any layout: [3], [1, 3], a list) →
    float32[1, 3]."""
    v = np.asarray(x, dtype=np.float64)
    if v.size != 3 or not np.isfinite(v).all():
        raise RuntimeInputError(f"{name} must be 3 finite numbers (heading frame), got "
                                f"{v.reshape(-1).tolist()}")
    if float(np.abs(v).max()) > limit:
        raise RuntimeInputError(f"{name} must have components within ±{limit:g}, got "
                                f"{v.reshape(-1).tolist()} (units?)")
    return v.astype(np.float32).reshape(1, 3)


def check_inputs(depth_m, velocity_h, goal_h, depth_shape: tuple[int, int],
                 max_depth_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """The one input rule of the student, on every backend: (depth float32[H, W] with
    NaN/±inf read as ``max_depth_m``, velocity float32[1, 3], goal float32[1, 3], how many
    depth pixels were non-finite), or RuntimeInputError naming what is wrong.

    Refused: a depth of another shape, of integer dtype (millimetres), or with finite
    values outside [0, UNIT_FACTOR × max range] (checked before any cast, so 1e300 in float64
    is refused rather than read as no return); a velocity or goal that is not 3 finite
    numbers, or beyond ±MAX_SPEED_MPS / ±MAX_GOAL_M. Few numpy calls: this runs every step.
    """
    depth = np.asarray(depth_m)
    if depth.shape != depth_shape:
        raise RuntimeInputError(f"depth must be float[{depth_shape[0]}, {depth_shape[1]}] "
                                f"(m), got shape {depth.shape}")
    if depth.dtype.kind != "f":
        raise RuntimeInputError(f"depth must be floating-point metres, got {depth.dtype} "
                                f"(millimetres? divide by 1000)")
    lo, hi, count = float(depth.min()), float(depth.max()), 0
    if not (math.isfinite(lo) and math.isfinite(hi)):  # NaN and ±inf reach min or max
        finite = np.isfinite(depth)
        count = int(depth.size - np.count_nonzero(finite))
        lo, hi = ((float(depth[finite].min()), float(depth[finite].max())) if count < depth.size
                  else (max_depth_m, max_depth_m))
        depth = np.where(finite, depth, max_depth_m)
    limit = UNIT_FACTOR * max_depth_m
    if lo < 0.0 or hi > limit:
        raise RuntimeInputError(f"depth must be metres in [0, {max_depth_m}]; got values in "
                                f"[{lo:g}, {hi:g}] (millimetres? divide by 1000)")
    depth = depth.astype(np.float32, copy=False)
    return (depth, _vector("velocity_h", velocity_h, MAX_SPEED_MPS),
            _vector("goal_h", goal_h, MAX_GOAL_M), count)


def check_output(output: np.ndarray) -> np.ndarray:
    """The network's output as float64, or NonFiniteError (never handed to a controller)."""
    if not np.isfinite(output).all():
        raise NonFiniteError("the network's output is not finite (non-finite weights or an "
                             "input far outside the training data)")
    return output.astype(np.float64)


class Runtime:
    """Streaming inference of an exported student.

    Args:
        path: the ``.onnx`` file.
        threads: onnxruntime intra-op threads.
        expect: config fields the caller needs (e.g. ``{"variant": "pilot"}``); a
            difference raises :class:`RuntimeInputError` naming it.
    """

    def __init__(self, path: str | Path, threads: int = 1,
                 expect: dict[str, Any] | None = None) -> None:
        import onnxruntime as ort

        self.path = Path(path)
        if not self.path.is_file():
            raise RuntimeInputError(f"{self.path}: no such ONNX file")
        options = ort.SessionOptions()
        options.intra_op_num_threads = threads
        options.inter_op_num_threads = 1
        try:
            self.session = ort.InferenceSession(str(self.path), options,
                                                providers=["CPUExecutionProvider"])
        except Exception as err:  # onnxruntime raises its own exception types
            hint = ("; its weights are in the file it names, which must sit beside it "
                    "(pilot.deploy.share)") if "External data" in str(err) else ""
            raise RuntimeInputError(f"{self.path}: not a loadable ONNX model ({err}){hint}"
                                    ) from None
        meta = self.session.get_modelmeta().custom_metadata_map
        check_format(self.path, meta, ONNX_FORMAT, ONNX_SCHEMA_VERSION, "pilot ONNX export",
                     RuntimeInputError)
        try:
            self.config: dict[str, Any] = json.loads(meta["policy_config"])
            self._depth_shape = (int(self.config["depth_height"]),
                                 int(self.config["depth_width"]))
            float(self.config["max_depth_m"])
        except (KeyError, TypeError, ValueError) as err:  # JSONDecodeError is a ValueError
            raise RuntimeInputError(f"{self.path}: broken policy_config metadata ({err!r})"
                                    ) from None
        # an export written before the removed experiments records their neutral values
        self.config = drop_retired("policy", self.config, str(self.path))
        self.weights_sha256 = meta.get("weights_sha256", "")
        for key, value in (expect or {}).items():
            if self.config.get(key) != value:
                raise RuntimeInputError(f"{self.path}: exported with {key}="
                                        f"{self.config.get(key)!r}, expected {value!r}")
        inputs = {i.name: i for i in self.session.get_inputs()}
        self._stateful = "features_in" in inputs  # pilot-s (k = 1) keeps no state
        self._state_shape = tuple(inputs["features_in"].shape) if self._stateful else (1, 1)
        self._not_first = np.zeros((1, 1), dtype=bool)
        #: non-finite depth pixels read as max range: in all, and in the latest step
        self.nonfinite_pixels = self.last_nonfinite_pixels = 0
        self.reset()

    @property
    def depth_shape(self) -> tuple[int, int]:
        """(H, W) of the depth frames the model takes (px)."""
        return self._depth_shape

    @property
    def output_shape(self) -> tuple[int, ...]:
        c = self.config
        if c["target"] == "acceleration":
            return (c["horizon_samples"], c["plan_dim"])
        return (c["segments"], c["degree"] + 1, c["plan_dim"])

    def reset(self) -> None:
        """Start a new flight: the feature buffer is refilled by the next step."""
        self._state = np.zeros(self._state_shape, dtype=np.float32)
        self._first = np.ones((1, 1), dtype=bool)

    def step(self, depth_m: np.ndarray, velocity_h: np.ndarray,
             goal_h: np.ndarray) -> np.ndarray:
        """One planning step (see the module docstring for units): the output, float64."""
        depth, velocity, goal, count = check_inputs(depth_m, velocity_h, goal_h,
                                                    self._depth_shape,
                                                    self.config["max_depth_m"])
        self.nonfinite_pixels += count  # counted once the step is sure to run
        self.last_nonfinite_pixels = count
        feed = {"depth_m": depth[None, None], "velocity_h": velocity, "goal_h": goal}
        if self._stateful:
            feed["features_in"], feed["first"] = self._state, self._first
        output, state = self.session.run(None, feed)
        if self._stateful:
            self._state = state
        self._first = self._not_first
        return check_output(output[0])

    def trajectory(self, control_points: np.ndarray) -> PiecewiseBezier:
        """The output of ``step`` as a curve (heading frame at the planning time, relative):
        ``.position(t)``, ``.velocity(t)``, ``.acceleration(t)`` for a tracking controller."""
        if self.config["target"] != "control_points":
            raise RuntimeInputError("this model predicts accelerations, not control points")
        return PiecewiseBezier(np.asarray(control_points, dtype=float),
                               self.config["segment_duration_s"])
