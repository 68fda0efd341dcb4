"""A shrunken robot spec (T = 12) and tiny trials, so that sweeps run in seconds."""
from __future__ import annotations

from pathlib import Path

import pytest

from tests.short_spec import SHORT_ROBOT_SPEC

SMALL = SHORT_ROBOT_SPEC

BASE = """\
[base]
d_sc = 1
d_ca = 1
d_sc_max = 1
d_ca_max = 1
hidden = 16
batch_size = 8
buffer_size = 400
learning_starts = 0       # the trials must learn (and take time): the default's 10k warm-up outlasts them
eval_every = 48
eval_episodes = 3
checkpoint_every = 24
threads = 1
"""


def write_sweep(folder: Path, body: str, *, steps: int = 96, seeds: str = "[0, 1]",
                base: str = BASE) -> Path:
    """A sweep file next to a copy of the small spec."""
    (folder / "small.stl").write_text(SMALL)
    path = folder / "sweep.toml"
    path.write_text(f'spec = "small.stl"\nseeds = {seeds}\nsteps = {steps}\n{base}\n{body}')
    return path


TWO_VARIANTS = """\
[variants.proposed]
[variants.tau_mdp]
past_actions = false
"""


@pytest.fixture
def two_by_two(tmp_path: Path) -> Path:
    return write_sweep(tmp_path, TWO_VARIANTS)
