"""Environments: the τd-MDP wrapper, its vector form, and the paper's two-wheeled robot.

``import stlc`` registers ``stlc/TwoWheeledRobot-v0`` with gymnasium (:data:`stlc.ENVS`):

    >>> import gymnasium, stlc
    >>> gymnasium.make("stlc/TwoWheeledRobot-v0").observation_space.shape
    (3,)
"""
from __future__ import annotations

from stlc import register_envs
from stlc.env.delays import DelayModel, UniformStepDelays
from stlc.env.robot import TwoWheeledRobot, TwoWheeledRobotBatch
from stlc.env.taud_mdp import TauDMDP
from stlc.env.vector import BatchedPlant, TauDMDPVectorEnv

ROBOT_ID = "stlc/TwoWheeledRobot-v0"

register_envs()   # already done once gymnasium was imported; kept for explicitness

__all__ = ["ROBOT_ID", "BatchedPlant", "DelayModel", "TauDMDP", "TauDMDPVectorEnv",
           "TwoWheeledRobot", "TwoWheeledRobotBatch", "UniformStepDelays"]
