"""The privileged MPC expert: Bézier QP on OSQP with linearised obstacle constraints."""

from pilot.expert.config import MPCExpertConfig
from pilot.expert.mpc import ExpertConstraints, MPCExpert

__all__ = ["ExpertConstraints", "MPCExpert", "MPCExpertConfig"]
