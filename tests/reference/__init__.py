"""An independent reference for stlc's semantics and the hypothesis strategies that feed it.

``semantics`` transcribes the paper's definitions one time step at a time; ``strategies``
generates resolved formulas and traces.  Nothing here imports ``stlc.compile``.
"""
