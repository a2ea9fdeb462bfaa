"""Pong: the rules (:mod:`.rules`), the single-player env against the computer (:mod:`.single`)."""

from ggp_envs.pong.rules import ComputerPaddle, PongRules
from ggp_envs.pong.single import PongEnv, heuristic

__all__ = ["PongRules", "ComputerPaddle", "PongEnv", "heuristic"]
