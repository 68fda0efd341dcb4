"""``stlc export``: one trained controller as a standalone module that imports only numpy.

The module carries, as string constants run into private namespaces at import time, the very
code stlc runs: :mod:`stlc.policy.core` (actor, ẑ bookkeeping), :mod:`stlc.env.extended` (the
τd-MDP's state buffers and ``obs_scale``) and the ``stlc compile`` module of the run's spec (its
``flags`` give f̂).  The actor's weights are base64 float32 (little-endian) strings: no pickle.
Nothing a user wrote becomes code: the run name and the spec text appear only in the docstring
(escaped, and checked to read back unchanged) and in ``repr`` literals.
"""
from __future__ import annotations

import ast
import base64
from pathlib import Path
from typing import Any

import numpy as np

from stlc.compile.codegen import embed_source, emit_module, write_module_maker
from stlc.compile.writer import Writer

#: base64 characters per source line of an embedded weight array
B64_LINE = 4096

_BODY = '''

class Controller:
    """``reset(x0)``, then ``a_k = step(x_k)`` at every decision k (x_k: the k-th plant sample).

    Keeps ẑ itself (past actions, flags, the run's normalisation), as the τd-MDP did in training.
    """

    def __init__(self):
        shift, inv_scale = _ext.parse_obs_scale(OBS_SCALE, len(SIGNALS))
        state = _ext.ExtendedState(1, len(SIGNALS), ACT_DIM, TAU, D_SC_MAX + D_CA_MAX, M,
                                   preprocess=PREPROCESS, past_actions=PAST_ACTIONS,
                                   shift=shift, inv_scale=inv_scale, horizon=TIME_HORIZON)
        flags = _core.WindowFlags(_agent_spec.flags, TAU, len(SIGNALS)) if PREPROCESS else None
        self._core = _core.ControllerCore(_ACTOR, state, flags, SIGNALS,
                                          _np.asarray(IDLE_ACTION), _spec.TraceError)

    def reset(self, x0):
        """Start an episode at plant state x0; the first step() gets x0 again."""
        self._core.reset(x0)

    def step(self, x_observed):
        """The decision a_k (float32) for the k-th plant sample x_k."""
        return self._core.step(x_observed)

    def observation(self):
        """ẑ_k of the last decision (float32)."""
        return self._core.observation()

    def act(self, obs):
        """Deterministic action(s) for τd-MDP observation(s) ẑ (OBS_DIM,) or (N, OBS_DIM)."""
        return _ACTOR(obs)


def act(obs):
    """Deterministic action(s) for τd-MDP observation(s) ẑ (OBS_DIM,) or (N, OBS_DIM)."""
    return _ACTOR(obs)


def robustness(traces):
    """ρ(x, Φ) of plant paths (batch, time, signal) or (time, signal), as stlc computes it."""
    return _spec.robustness(traces)


def satisfied(traces):
    """x ⊨ Φ for plant paths (batch, time, signal) or (time, signal)."""
    return _spec.satisfied(traces)
'''


def docstring_literal(text: str) -> str:
    """``text`` as a triple-quoted literal that reads back unchanged (quotes, backslashes escaped)."""
    out = []
    for ch in text:
        if ch == "\\":
            out.append("\\\\")
        elif ch == '"':
            out.append('\\"')
        elif ch != "\n" and not ch.isprintable():
            out.append(f"\\U{ord(ch):08x}")
        else:
            out.append(ch)
    literal = '"""' + "".join(out) + '"""'
    if ast.literal_eval(literal) != text:
        raise ValueError("cannot write this text as a docstring")
    return literal


def _docstring(policy: Any) -> str:
    from stlc import __version__

    cfg = policy.config
    spec_lines = "\n".join("    " + line for line in policy.spec_text.rstrip("\n").splitlines())
    return (f"Controller exported by stlc {__version__}: imports only numpy.\n\n"
            f"run:         {policy.run_dir}\n"
            f"checkpoint:  {policy.checkpoint} (step {policy.step}), seed {policy.seed}\n"
            f"env:         {policy.env_id}\n"
            f"delays:      trained with d_sc = {cfg.d_sc}, d_ca = {cfg.d_ca}; bounds d_sc_max = "
            f"{cfg.d_sc_max}, d_ca_max = {cfg.d_ca_max} (d = {cfg.d_sc_max + cfg.d_ca_max})\n"
            f"state:       {'flags (preprocessed)' if cfg.preprocess else 'raw window'}, "
            f"{'with' if cfg.past_actions else 'without'} past actions; obs_scale = "
            f"{policy.obs_scale}\n"
            + (f"flags:       of the spec {'and of the spec ' if cfg.spec_margin_mode == 'bonus' else ''}"
               f"tightened by spec_margin = {cfg.spec_margin}, spec_time_margin = "
               f"{cfg.spec_time_margin} (room in space and\n             in time); robustness() and "
               "satisfied() judge the spec as written\n"
               if cfg.spec_margin or cfg.spec_time_margin else "") + "\n"
            "Use: ctrl = Controller(); ctrl.reset(x0); then a_k = ctrl.step(x_k) at every decision\n"
            "(x_k: the k-th plant sample, x_0 at k = 0); act(obs) maps a τd-MDP observation to\n"
            "its action.  Regenerate with `stlc export RUN -o MODULE.py`.\n\n"
            f"spec:\n{spec_lines}\n")


def _floats(values: Any) -> str:
    return repr(tuple(float(v) for v in np.asarray(values, dtype=np.float64).reshape(-1)))


def _obs_scale(obs_scale: Any) -> str:
    if obs_scale is None:
        return "None"
    def part(value: Any) -> str:
        arr = np.asarray(value, dtype=np.float64)
        return repr(float(arr)) if arr.ndim == 0 else _floats(arr)

    shift, scale = obs_scale
    return f"({part(shift)}, {part(scale)})"


def _constants(w: Writer, policy: Any) -> None:
    cfg, spec, frag = policy.config, policy.spec, policy.spec.fragment
    for name, value in (("RUN", str(policy.run_dir)), ("CHECKPOINT", policy.checkpoint),
                        ("ENV_ID", policy.env_id), ("SPEC_TEXT", policy.spec_text)):
        w.writeline(f"{name} = {value!r}")
    for name, value in (("STEP", policy.step), ("SEED", policy.seed), ("D_SC", cfg.d_sc),
                        ("D_CA", cfg.d_ca), ("D_SC_MAX", cfg.d_sc_max), ("D_CA_MAX", cfg.d_ca_max),
                        ("TAU", frag.tau), ("M", len(policy.agent_spec.fragment.kinds)),  # the agent's flags
                        ("HORIZON", spec.horizon),
                        ("OBS_DIM", policy.obs_dim), ("ACT_DIM", policy.act_dim)):
        w.writeline(f"{name} = {int(value)}")
    w.writeline(f"PREPROCESS = {bool(cfg.preprocess)}")
    w.writeline(f"PAST_ACTIONS = {bool(cfg.past_actions)}")
    w.writeline(f"TIME_HORIZON = {int(policy.spec.horizon) if cfg.time_left_for(policy.spec) else 0}"
                "   # > 0: ẑ ends with (T − k)/T, the fraction of the episode left")
    w.writeline(f"SPEC_MARGIN = {float(cfg.spec_margin)!r}")
    w.writeline(f"SPEC_TIME_MARGIN = {int(cfg.spec_time_margin)}")
    w.writeline(f"SPEC_MARGIN_MODE = {str(cfg.spec_margin_mode)!r}")
    w.writeline(f"OBS_SCALE = {_obs_scale(policy.obs_scale)}")
    w.writeline(f"ACTION_LOW = {_floats(policy.actor.low)}")
    w.writeline(f"ACTION_HIGH = {_floats(policy.actor.high)}")
    w.writeline(f"IDLE_ACTION = {_floats(np.zeros(policy.act_dim))}")


def _weights(w: Writer, policy: Any) -> None:
    actor = policy.actor
    w.writeline("# actor layers as (shape, base64 of little-endian float32), weight then bias")
    w.writeline("_WEIGHTS = (")
    with w.indent():
        for wt, b in zip(actor.weights, actor.biases):
            for arr in (np.ascontiguousarray(wt.T), b):   # nn.Linear's (out, in) layout
                data = base64.b64encode(arr.astype("<f4").tobytes()).decode("ascii")
                w.writeline(f"({tuple(int(n) for n in arr.shape)!r}, (")
                with w.indent():
                    for i in range(0, len(data), B64_LINE):
                        w.writeline(f"{data[i:i + B64_LINE]!r}")
                w.writeline(")),")
    w.writeline(")")


def _loader(w: Writer) -> None:
    write_module_maker(w)
    w.writeline("def _array(shape, parts):")
    with w.indent():
        w.writeline("return _np.frombuffer(_b64.b64decode(''.join(parts)), dtype='<f4').reshape(shape)")
    w.writeline()
    w.writeline()
    w.writeline("_spec = _module('stlc_exported_spec', _SPEC_SOURCE)")
    w.writeline("_agent_spec = _module('stlc_exported_agent_spec', _AGENT_SPEC_SOURCE) "
                "if SPEC_MARGIN or SPEC_TIME_MARGIN else _spec     # the flags the agent learned on")
    w.writeline("_agent_spec.TraceError = _spec.TraceError   # one error class for the whole module")
    w.writeline("_ext = _module('stlc_exported_extended', _EXTENDED_SOURCE)")
    w.writeline("_core = _module('stlc_exported_core', _CORE_SOURCE)")
    w.writeline("SIGNALS = _spec.SIGNALS")
    w.writeline("TraceError = _spec.TraceError")
    w.writeline("_arrays = [_array(shape, parts) for shape, parts in _WEIGHTS]")
    w.writeline("_ACTOR = _core.Actor(list(zip(_arrays[0::2], _arrays[1::2])), ACTION_LOW, ACTION_HIGH,")
    w.writeline("                     TraceError)")


def export_source(policy: Any) -> str:
    """The standalone module's source for a :class:`~stlc.policy.policy.Policy`."""
    root = Path(__file__).resolve().parents[1]
    w = Writer()
    w.writeline(docstring_literal(_docstring(policy)))
    for line in ("from __future__ import annotations", "", "import base64 as _b64",
                 "import types as _types", "", "import numpy as _np", ""):
        w.writeline(line)
    _constants(w, policy)
    w.writeline()
    _weights(w, policy)
    w.writeline()
    embed_source(w, "_SPEC_SOURCE", emit_module(policy.spec))
    if policy.agent_spec is not policy.spec:
        embed_source(w, "_AGENT_SPEC_SOURCE", emit_module(policy.agent_spec))
    embed_source(w, "_EXTENDED_SOURCE", (root / "env" / "extended.py").read_text(encoding="utf-8"))
    embed_source(w, "_CORE_SOURCE", (root / "policy" / "core.py").read_text(encoding="utf-8"))
    _loader(w)
    return w.source() + _BODY
