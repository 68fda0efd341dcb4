"""A point rover on a 4 m × 4 m floor: each step moves it by 0.3 u (|u_i| <= 1)."""
import gymnasium as gym
import numpy as np


class Rover(gym.Env):
    def __init__(self, speed: float = 0.3):
        self.speed = speed
        self.observation_space = gym.spaces.Box(0.0, 4.0, shape=(2,), dtype=np.float64)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float64)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.x = self.np_random.uniform(0.2, 1.0, size=2)      # start near the lower-left corner
        return self.x.copy(), {}

    def step(self, u):
        self.x = np.clip(self.x + self.speed * np.clip(u, -1.0, 1.0), 0.0, 4.0)
        return self.x.copy(), 0.0, False, False, {}


gym.register("Rover-v0", entry_point=Rover)
