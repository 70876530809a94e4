"""The student's configuration: variant, encoder, input resolution, loss weights.

Variants (paper §IV, ablations), all one class (:class:`~pilot.policy.model.PilotPolicy`):

=============  =====  ========  ===========================================================
variant        k      temporal  predicts
=============  =====  ========  ===========================================================
``pilot``      10     TCN       Bézier control points (heading frame, relative)
``pilot-s``    1      none      control points from the current frame only
``pilot-a``    10     TCN       the expert's acceleration commands (integrated to a plan)
``pilot-h5``   5      TCN       control points
``pilot-h15``  15     TCN       control points
=============  =====  ========  ===========================================================

Presets: ``paper`` is the full ResNet-18 (base width 64) at the camera's 64 × 112, with a
128-channel TCN. ``cpu`` is the ResNet-18 layout at base width 16 (1/15 of the
multiply-adds), trainable on two CPU cores in well under an hour, sized for a CPU's cache:
its last stage keeps 4 × 16 = 64 channels and its input's 4 × 7 resolution (stride 1,
output stride 16) instead of doubling the channels on a 2 × 4 map, and its TCN has 64
channels. That keeps the multiply-adds (34 MFLOP per frame) but halves the weights to
1.8 MB, which fit a core's 2 MB L2 cache, so the streaming step no longer fetches them
from L3 (README, "Latency"). Checkpoints written before these fields existed load as the
standard layout (the dataclass defaults); those whose config carries a removed experiment's
field at its neutral value load without it (:data:`pilot.validation.RETIRED`).

:class:`TrainConfig` is one training run; its ``policy`` (:class:`PolicyOverrides`) and
``loss`` (:class:`LossWeights`) are typed parts, written as mappings in a file. Any field can
be set from the command line: ``pilot train --config FILE --set policy.encoder_width=32``
(:func:`pilot.validation.apply_sets`).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, fields, make_dataclass
from pathlib import Path
from typing import Any

from pilot.domain import MAX_SEED, bounded, check_domains
from pilot.errors import ConfigError
from pilot.geometry.plan import DEFAULT_PLAN, PLAN_DOMAINS, PlanSpec
from pilot.validation import (  # noqa: F401 (RETIRED, drop_retired: read from here too)
    RETIRED,
    apply_sets,
    check_choice,
    check_counts,
    coerce_options,
    drop_retired,
    field_number,
    read_config,
)

#: the most worker processes or threads any machine here has
MAX_WORKERS = 1024
#: the most epochs of one run: a run must end (the paper trains 200)
MAX_EPOCHS = 100_000
#: the longest input window: the TCN (dilations 1, 2, 4) sees 1 + 7·(kernel − 1) frames,
#: 15 at its smallest kernel (3), the window of the longest variant (pilot-h15)
MAX_HISTORY = 15

#: where ``pilot train`` runs (``TrainConfig.device``)
DEVICES = ("auto", "cpu", "cuda")

#: what a platform sets in the policy (from the dataset's platform; ``policy`` entries
#: override): the plan's dimension, the camera's range (pilot.sensors.depth
#: PLATFORM_RANGE_M) and the vehicle's top speed (its config), which scale the inputs
PLATFORM_POLICY: dict[str, dict[str, Any]] = {
    "quadrotor": {"plan_dim": 3, "max_depth_m": 7.0, "max_speed_mps": 3.0},
    "fixedwing": {"plan_dim": 2, "max_depth_m": 30.0, "max_speed_mps": 12.0},
}

VARIANTS: dict[str, dict[str, Any]] = {
    "pilot": {"history": 10, "temporal": "tcn", "target": "control_points"},
    "pilot-s": {"history": 1, "temporal": "none", "target": "control_points"},
    "pilot-a": {"history": 10, "temporal": "tcn", "target": "acceleration"},
    "pilot-h5": {"history": 5, "temporal": "tcn", "target": "control_points"},
    "pilot-h15": {"history": 15, "temporal": "tcn", "target": "control_points"},
}
PRESETS: dict[str, dict[str, Any]] = {
    "paper": {"encoder_width": 64, "tcn_channels": 128},
    "cpu": {"encoder_width": 16, "encoder_last_multiplier": 4, "encoder_output_stride": 16,
            "tcn_channels": 64},
}
TARGETS = ("control_points", "acceleration")
TEMPORAL = ("tcn", "none")
@dataclass(frozen=True)
class PolicyConfig:
    """The network and what it consumes and produces.

    Attributes:
        variant: a key of :data:`VARIANTS` (sets the defaults of history/temporal/target).
        platform: the vehicle it was trained for.
        history: k, depth frames in the input window.
        temporal: ``tcn`` (3 dilated causal layers, dilations 1, 2, 4) or ``none``.
        target: ``control_points`` ([M, m+1, n]) or ``acceleration`` ([H, n]).
        depth_height, depth_width: input resolution (px); must equal the camera's.
        max_depth_m: depth scaling (the camera's range).
        max_speed_mps: velocity scaling.
        goal_saturation_m: the goal feature is Δ / max(‖Δ‖, this) (paper eq. 14: 1 m).
        encoder_width: base channels of the ResNet-18 (64: the standard network).
        encoder_last_multiplier: channels of the last stage, × ``encoder_width`` (8: the
            standard network; its features F_t have this many channels).
        encoder_output_stride: 32 (the standard network) or 16 (the last stage at stride 1,
            keeping its input's resolution).
        tcn_channels, tcn_kernel: TCN width and kernel size.
        mlp_hidden: units of each of the 2 hidden MLP layers.
        segments, degree, segment_duration_s: the plan's Bézier shape (M, m, T_s).
        plan_dim: n.
        horizon_samples: H (the acceleration target's length; Δt = T_h / H).
            M, m, T_s and H are the plan's :class:`~pilot.geometry.plan.PlanSpec`
            (``plan``), whose defaults, domains and checks they take.
    """

    variant: str = "pilot"
    platform: str = "quadrotor"
    history: int = bounded(10, ge=1, le=MAX_HISTORY, unit="frames", kind="computational",
                           note="the TCN sees 1 + 7·(kernel − 1) frames: 15 at its "
                                "smallest kernel, pilot-h15's window")
    temporal: str = "tcn"
    target: str = "control_points"
    depth_height: int = bounded(64, ge=1, le=2048, unit="px", kind="computational",
                                note="a batch of frames' activations must fit in memory; "
                                     "depth cameras give at most 1280 × 720")
    depth_width: int = bounded(112, ge=1, le=2048, unit="px", kind="computational",
                               note="a batch of frames' activations must fit in memory; "
                                    "depth cameras give at most 1280 × 720")
    max_depth_m: float = bounded(7.0, gt=0, le=500, unit="m",
                                 note="the depth scale, the camera's range: the fixed "
                                      "wing's is 30 m, no depth camera sees 500")
    max_speed_mps: float = bounded(3.0, gt=0, le=50, unit="m/s",
                                   note="the velocity scale, the vehicle's top speed: the "
                                        "fixed wing's is 12 m/s, none here flies 50")
    goal_saturation_m: float = bounded(1.0, gt=0, le=1000, unit="m",
                                       note="a distance to the goal: the farthest goal "
                                            "here is 100 m away")
    encoder_width: int = bounded(16, ge=1, le=256, unit="channels", kind="computational",
                                 note="the ResNet's weights grow as its square: at 256, "
                                      "4 × the standard width, ~180 M, it still trains")
    encoder_last_multiplier: int = bounded(8, ge=1, le=16, kind="computational",
                                           note="the last stage's channels, × width: "
                                                "16 × 256 = 4096 still trains")
    encoder_output_stride: int = bounded(32, ge=16, le=32, unit="px", kind="computational",
                                         note="the encoder's two layouts: 16, its last "
                                              "stage at stride 1; 32, at stride 2")
    tcn_channels: int = bounded(128, ge=1, le=4096, unit="channels", kind="computational",
                                note="the TCN's weights grow as its square")
    tcn_kernel: int = bounded(3, ge=3, le=MAX_HISTORY, unit="frames", kind="computational",
                              note="from 3 on the TCN sees the longest window, 15 frames; "
                                   "a kernel longer than the window sees only padding")
    mlp_hidden: int = bounded(256, ge=1, le=8192, unit="units", kind="computational",
                              note="two hidden layers: 8192² = 67 M weights still train")
    segments: int = bounded(DEFAULT_PLAN.segments, **PLAN_DOMAINS["segments"])
    degree: int = bounded(DEFAULT_PLAN.degree, **PLAN_DOMAINS["degree"])
    segment_duration_s: float = bounded(DEFAULT_PLAN.segment_duration_s,
                                        **PLAN_DOMAINS["segment_duration_s"])
    plan_dim: int = bounded(3, ge=2, le=3, unit="axes",
                            note="2: a plan in the horizontal plane, the fixed wing's; 3: in "
                                 "space, the quadrotor's")
    horizon_samples: int = bounded(DEFAULT_PLAN.horizon_samples,
                                   **PLAN_DOMAINS["horizon_samples"])

    def __post_init__(self) -> None:
        check_choice(self.variant, VARIANTS, "variant")
        check_choice(self.temporal, TEMPORAL, "temporal")
        check_choice(self.target, TARGETS, "target")
        check_domains(self)
        for f in fields(self):  # the types (check_domains checked the ranges)
            value = getattr(self, f.name)
            if f.type == "int" and (isinstance(value, bool) or not isinstance(value, int)):
                raise ConfigError(f"PolicyConfig.{f.name} must be a positive integer, "
                                  f"got {value!r}")
            if f.type == "float" and (isinstance(value, bool)
                                      or not isinstance(value, (int, float))):
                raise ConfigError(f"PolicyConfig.{f.name} must be a number, got {value!r}")
        try:
            self.plan  # noqa: B018 (checks M, m, T_s and H)
        except ValueError as err:
            raise ConfigError(f"PolicyConfig.{err}") from None
        if self.encoder_output_stride not in (16, 32):
            raise ConfigError(f"PolicyConfig.encoder_output_stride must be 16 or 32, got "
                              f"{self.encoder_output_stride!r}")
        if self.temporal == "none" and self.history != 1:
            raise ConfigError("a policy without a TCN sees one frame: history must be 1")
        field_ = 1 + (self.tcn_kernel - 1) * 7  # dilations 1 + 2 + 4
        if self.temporal == "tcn" and field_ < self.history:
            raise ConfigError(f"the TCN's receptive field ({field_}) is shorter than the "
                              f"history ({self.history})")

    @classmethod
    def from_variant(cls, variant: str, preset: str = "cpu", **overrides) -> PolicyConfig:
        check_choice(variant, VARIANTS, "variant")
        check_choice(preset, PRESETS, "preset")
        return cls(**{"variant": variant, **VARIANTS[variant], **PRESETS[preset],
                      **overrides})

    @property
    def plan(self) -> PlanSpec:
        """The plan's shape (M, m, T_s, H)."""
        return PlanSpec.of(self)

    @property
    def output_shape(self) -> tuple[int, ...]:
        if self.target == "acceleration":
            return (self.horizon_samples, self.plan_dim)
        return (self.segments, self.degree + 1, self.plan_dim)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any], where: str = "policy config") -> PolicyConfig:
        d = drop_retired("policy", d, where)
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - known)
        if unknown:
            raise ConfigError(f"unknown policy config field(s) {unknown}")
        return cls(**d)


def _policy_overrides_post_init(self) -> None:
    """Each entry given coerced to its field's type, inside its field's domain (one
    ConfigError naming it)."""
    check_domains(self, "policy")  # numbers as given (coerce_options: those given as text)
    given = {f.name: getattr(self, f.name) for f in fields(self)
             if getattr(self, f.name) is not None}
    for name, value in coerce_options(PolicyConfig, given, "policy").items():
        object.__setattr__(self, name, value)


def _policy_overrides_to_dict(self) -> dict[str, Any]:
    """The entries given (None ones left out): the ``policy`` mapping of a config file."""
    return {f.name: getattr(self, f.name) for f in fields(self)
            if getattr(self, f.name) is not None}


#: ``TrainConfig.policy``: every :class:`PolicyConfig` field, optional, with its domain;
#: None (the default) means "what the variant, the preset and the data's platform set"
#: (``policy_config``)
PolicyOverrides = make_dataclass(
    "PolicyOverrides",
    [(f.name, f"{f.type} | None", field(default=None, metadata=f.metadata))
     for f in fields(PolicyConfig)],
    frozen=True,
    namespace={"__module__": __name__, "__post_init__": _policy_overrides_post_init,
               "to_dict": _policy_overrides_to_dict,
               "__doc__": "The policy entries of a training config: every PolicyConfig "
                          "field, optional (None: the variant, preset or platform default)."})


#: the domain of a constraint term's weight λ
_WEIGHT: dict[str, Any] = dict(
    ge=0, le=1e6, kind="computational",
    note="a penalty's weight: a negative one rewards the violation; beyond 10⁶ it drowns "
         "the imitation loss")


@dataclass(frozen=True)
class LossWeights:
    """λ of the constraint terms (paper eq. 21): lower and upper dynamic bounds, C²
    continuity, obstacle clearance; each a finite number in [0, 10⁶]. The paper gives no
    values; ours come from a short sweep (README): 1.0 on the bound and continuity terms
    cost imitation accuracy, 0.1 did not."""

    lower: float = bounded(0.1, **_WEIGHT)
    upper: float = bounded(0.1, **_WEIGHT)
    continuity: float = bounded(0.1, **_WEIGHT)
    obstacle: float = bounded(1.0, **_WEIGHT)

    def __post_init__(self) -> None:
        check_domains(self, "loss")
        for name, value in asdict(self).items():
            field_number(value, f"loss.{name}")  # the type (check_domains: the range)


def _typed(value: Any, kind: type, what: str) -> Any:
    """A nested config given as a mapping (a config file, an old run) → ``kind``; unknown
    names are one ConfigError listing the known ones."""
    if isinstance(value, kind):
        return value
    if not isinstance(value, dict):
        raise ConfigError(f"{what} must be a mapping of fields, got {value!r}")
    known = [f.name for f in fields(kind)]
    unknown = sorted(set(value) - set(known))
    if unknown:
        raise ConfigError(f"{what} has no option {unknown[0]!r}; it takes: {', '.join(known)}")
    return kind(**value)  # each checks its values


@dataclass(frozen=True)
class TrainConfig:
    """One training run (``pilot train --config FILE.yaml``).

    Attributes:
        dataset: the demonstration store, or a list of stores trained on together (their
            episodes concatenated; each holds out its own last ``validation_fraction``).
        init: a checkpoint (``.safetensors``) to start from — weights and target
            statistics — instead of a fresh initialisation (a warm start, as DAgger's
            rounds do); None: from scratch.
        out: the run directory (checkpoints, TensorBoard events, config).
        preset: ``cpu`` or ``paper`` (the encoder); ``policy`` entries override it.
        policy: :class:`PolicyOverrides` (a mapping in a file: ``{variant: pilot-s}``).
        epochs, batch_size (samples), window (consecutive steps per sequence: frames they
        share are encoded once), learning_rate: Adam (paper Table II: 1e-4, 64).
        validation_fraction: share of each store's episodes held out (its last ones).
        success_only: train on successful episodes only; a list: one flag per store.
        seed: initialisation, shuffling.
        loss: :class:`LossWeights` (a mapping in a file; missing weights: the defaults).
        threads: torch intra-op threads (0: torch's default).
        bf16: bfloat16 autocast for the encoder (on CUDA; on CPUs with AMX/AVX-512 BF16).
        device: ``auto`` (CUDA when torch sees it, else the CPU), ``cpu`` or ``cuda``.
        workers: DataLoader worker processes assembling batches (0: in the training
            process). Neither changes the batches; a resumed run may change both.
        mirror: also train on every window's left–right mirror image
            (:func:`pilot.data.dataset.mirror`; an epoch then holds twice the windows),
            so that no preference for one side is in the data (lab/mirror).

    Relative paths (``dataset``, ``out``, ``init``) are relative to the working directory
    (``pilot make`` runs its stages in its output root). ``policy`` and ``loss`` may be
    given as mappings; they are built (and checked) on creation. Under ``torchrun
    --nproc_per_node N`` the run is data-parallel (:mod:`pilot.policy.distributed`):
    ``batch_size`` stays the global batch.
    """

    dataset: str | list[str] = "data/quadrotor.zarr"
    out: str = "runs/pilot"
    init: str | None = None
    preset: str = "cpu"
    policy: PolicyOverrides = field(default_factory=lambda: PolicyOverrides(variant="pilot"))
    epochs: int = bounded(10, ge=1, le=MAX_EPOCHS, kind="computational",
                          note="a run must end; the paper trains 200 epochs")
    batch_size: int = bounded(64, ge=8, le=8192, unit="samples", kind="computational",
                              note="below 8 the encoder's batch-norm statistics are noise; "
                                   "8192 samples' activations still fit a GPU")
    window: int = bounded(8, ge=1, le=64, unit="steps", kind="computational",
                          note="consecutive steps of one episode, 6.4 s at 10 Hz; a batch "
                               "holds whole windows, the default one a window of 64")
    learning_rate: float = bounded(1e-4, gt=0, le=1, kind="computational",
                                   note="Adam's step: beyond 1 training diverges")
    lr_schedule: str = "constant"
    validation_fraction: float = bounded(0.1, ge=0, lt=1, kind="definition")
    success_only: bool | list[bool] = True
    seed: int = bounded(0, ge=0, le=MAX_SEED, kind="definition")
    loss: LossWeights = field(default_factory=LossWeights)
    threads: int = bounded(0, ge=0, le=MAX_WORKERS, kind="computational",
                           note="0: torch's default; no machine here has more cores")
    bf16: bool = False
    device: str = "auto"
    workers: int = bounded(0, ge=0, le=MAX_WORKERS, unit="processes", kind="computational",
                           note="0: in the training process; no machine here has more "
                                "cores")
    mirror: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "policy", _typed(self.policy, PolicyOverrides, "policy"))
        object.__setattr__(self, "loss", _typed(self.loss, LossWeights, "loss"))
        check_domains(self)
        datasets = [self.dataset] if isinstance(self.dataset, str) else self.dataset
        if not (isinstance(datasets, list) and datasets
                and all(isinstance(d, str) and d for d in datasets)):
            raise ConfigError(f"dataset must be a store path or a list of them, got "
                              f"{self.dataset!r}")
        flags = self.success_only if isinstance(self.success_only, list) else [self.success_only]
        if not all(isinstance(f, bool) for f in flags) or (
                isinstance(self.success_only, list) and len(flags) != len(datasets)):
            raise ConfigError(f"success_only must be true/false or one flag per dataset, got "
                              f"{self.success_only!r}")
        if self.init is not None and not (isinstance(self.init, str) and self.init):
            raise ConfigError(f"init must be a checkpoint path, got {self.init!r}")
        check_choice(self.preset, PRESETS, "preset")
        check_choice(self.lr_schedule, ("constant", "cosine"), "lr_schedule")
        check_choice(self.device, DEVICES, "device")
        for name in ("mirror", "bf16"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"{name} must be true or false, got {getattr(self, name)!r}")
        # the types (check_domains checked the ranges)
        check_counts(self, ("workers", "threads", "seed"), minimum=0)
        check_counts(self, ("epochs", "batch_size", "window"))
        field_number(self.validation_fraction, "validation_fraction")
        field_number(self.learning_rate, "learning_rate")
        if self.batch_size % self.window:
            raise ConfigError(f"batch_size ({self.batch_size}) must be a multiple of window "
                              f"({self.window})")
        self.policy_config(self.policy.platform or "quadrotor")  # the policy's own checks

    def policy_config(self, platform: str = "quadrotor") -> PolicyConfig:
        """The policy for data of ``platform`` (its :data:`PLATFORM_POLICY`, then
        ``policy``'s entries)."""
        check_choice(platform, PLATFORM_POLICY, "platform")
        options = {"platform": platform, **PLATFORM_POLICY[platform], **self.policy.to_dict()}
        variant = options.pop("variant", "pilot")
        return PolicyConfig.from_variant(variant, self.preset, **options)

    def loss_weights(self) -> LossWeights:
        return self.loss

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON data in a config file's shape (``policy``: the entries given)."""
        d = {f.name: getattr(self, f.name) for f in fields(self)}
        d["policy"], d["loss"] = self.policy.to_dict(), asdict(self.loss)
        return json.loads(json.dumps(d))

    @classmethod
    def from_dict(cls, d: dict[str, Any], where: str = "training config") -> TrainConfig:
        """A config from its fields as a file or an earlier run's ``config.json`` holds
        them (a removed experiment's field at its neutral value is dropped, :data:`RETIRED`;
        the loss weight ``opening`` of the removed opening head too)."""
        d = drop_retired("train", d, where)
        if isinstance(d.get("policy"), dict):
            d["policy"] = drop_retired("policy", d["policy"], where)
        if isinstance(d.get("loss"), dict):
            d["loss"] = {k: v for k, v in d["loss"].items() if k != "opening"}
        unknown = sorted(set(d) - {f.name for f in fields(cls)})
        if unknown:
            raise ConfigError(f"{where}: unknown field(s) {unknown}")
        try:
            return cls(**d)
        except ConfigError as err:
            raise ConfigError(f"{where}: {err}") from None

    @classmethod
    def load(cls, path: str | Path, sets: Sequence[str] = (), **overrides) -> TrainConfig:
        """Read a YAML (or JSON) training config; ``overrides`` (not None) replace its
        fields, then ``sets`` (``NAME=VALUE``, dotted: ``policy.encoder_width=32``) set
        fields by type (:func:`pilot.validation.apply_sets`)."""
        data = read_config(path, "training config", {f.name for f in fields(cls)}, overrides)
        data = apply_sets(cls, data, sets, "training config")
        return cls.from_dict(data, str(path))
