"""The paper's robot spec shrunk to T = 12 steps: the loop, switch and env tests share it."""

SHORT_ROBOT_SPEC = """\
signal x, y, theta
region1 = 3.75 <= x <= 5 and 3.75 <= y <= 5
region2 = 3.75 <= x <= 5 and 1.25 <= y <= 2.5
spec G[0,10] (F[0,2] region1 and F[0,2] region2)
"""
