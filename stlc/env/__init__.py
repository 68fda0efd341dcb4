"""Environments: the τd-MDP wrapper, its vector form, and the paper's two-wheeled robot.

Importing this package registers ``stlc/TwoWheeledRobot-v0`` with gymnasium:

    >>> import gymnasium, stlc.env
    >>> gymnasium.make("stlc/TwoWheeledRobot-v0").observation_space.shape
    (3,)
"""
from __future__ import annotations

from gymnasium.envs.registration import register, registry

from stlc.env.delays import DelayModel, UniformStepDelays
from stlc.env.robot import TwoWheeledRobot, TwoWheeledRobotBatch
from stlc.env.taud_mdp import TauDMDP
from stlc.env.vector import BatchedPlant, TauDMDPVectorEnv

ROBOT_ID = "stlc/TwoWheeledRobot-v0"

if ROBOT_ID not in registry:
    register(id=ROBOT_ID, entry_point="stlc.env.robot:TwoWheeledRobot")

__all__ = ["ROBOT_ID", "BatchedPlant", "DelayModel", "TauDMDP", "TauDMDPVectorEnv",
           "TwoWheeledRobot", "TwoWheeledRobotBatch", "UniformStepDelays"]
