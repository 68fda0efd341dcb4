"""The learner: soft actor-critic for S seeds at once, its networks, optimiser and replay buffer.

Imports only ``stlc.config`` and ``stlc.errors``; the run around it (``stlc.training``) imports it,
never the other way round.
"""
