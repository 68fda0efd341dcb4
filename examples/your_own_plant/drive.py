"""Drive the exported controller on the rover with 3 steps of sensor and 4 of actuator delay."""
import numpy as np
import stlc
from plants import Rover
from rover_controller import Controller

D_SC, D_CA = 3, 4
spec = stlc.load("rover.stl")
ok = 0
for seed in range(20):
    plant, ctrl = Rover(), Controller()
    path, sent = [plant.reset(seed=seed)[0]], []
    for t in range(spec.horizon):
        k = t - D_SC                       # the sample x_k arrives now (none before t = 3)
        if k >= 0:
            if k == 0:
                ctrl.reset(path[0])
            sent.append(ctrl.step(path[k]))   # a_k, which reaches the actuator at t + 4
        j = t - D_SC - D_CA                # u_t = a_{t-7}; idle (zero) before
        u = sent[j] if j >= 0 else np.zeros(2)
        path.append(plant.step(u)[0])
    ok += bool(spec.satisfied(np.array(path)))
print(f"{ok} of 20 episodes satisfy the spec")
