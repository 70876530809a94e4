"""The PILOT student: network, loss, training, checkpoints (docs/design.md §10). Needs torch."""

from pilot.policy.checkpoint import SHIPPED, CheckpointError, load_checkpoint, save_checkpoint
from pilot.policy.config import PRESETS, VARIANTS, LossWeights, PolicyConfig, TrainConfig
from pilot.policy.model import PilotPolicy

__all__ = ["PRESETS", "SHIPPED", "VARIANTS", "CheckpointError", "LossWeights", "PilotPolicy",
           "PolicyConfig", "TrainConfig", "load_checkpoint", "save_checkpoint"]
