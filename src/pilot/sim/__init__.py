"""The episode loop (``run_episode``), its log and the Gymnasium environment."""

from pilot.sim.episode import OUTCOMES, Episode, EpisodeConfig, run_episode
from pilot.sim.log import EpisodeLog

__all__ = ["OUTCOMES", "Episode", "EpisodeConfig", "EpisodeLog", "run_episode"]
