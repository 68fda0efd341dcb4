"""``stlc eval DIR``: success rate, robustness distribution and paths of a checkpoint, and why the
failing episodes fail (which sub-formula broke first, by how much: :mod:`stlc.training.failures`).

Writes ``DIR/eval/<checkpoint>/``: ``summary.json``, ``robustness.png`` (histogram of
ρ over the episodes) and ``trajectories.png`` (paths in the plane of the first two
signals, coloured by time, over the regions the spec names).  ``--gif FILE`` also animates
one episode (path and flags, the controller's delayed sample against the true state).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from stlc.training.failures import FailureReport

QUANTILES = (0.0, 0.05, 0.25, 0.5, 0.75, 0.95, 1.0)


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser(
        "eval", help="evaluate a trained checkpoint: success rate, robustness, trajectories",
        description="Run the deterministic policy of a checkpoint from the run's fixed "
                    "evaluation initial states and report the paper's indices.")
    p.add_argument("run", metavar="DIR", help="a run folder written by stlc train")
    p.add_argument("--checkpoint", default="latest", metavar="latest|best|STEP")
    p.add_argument("--episodes", type=int, metavar="N", help="episodes per seed (default: the run's)")
    p.add_argument("--eval-seed", type=int, metavar="S", help="other initial states (default: the run's)")
    p.add_argument("--spec", metavar="FILE", help="the spec, if it moved since training")
    p.add_argument("--paths", type=int, default=20, metavar="N",
                   help="trajectories to draw (0: no trajectories.png)")
    p.add_argument("--seed", type=int, metavar="K", help="the seed to draw (default: the first)")
    p.add_argument("--out-dir", metavar="DIR", help="default: DIR/eval/<checkpoint>")
    p.add_argument("--gif", metavar="FILE.gif", help="animate one episode of the drawn seed")
    p.add_argument("--episode", type=int, default=0, metavar="J",
                   help="which evaluation episode --gif animates (default 0)")
    p.set_defaults(func=run)


def robustness_summary(rho: np.ndarray) -> dict[str, Any]:
    finite = rho[np.isfinite(rho)]
    if not len(finite):
        return {"mean": None, "quantiles": {}}
    return {"mean": float(finite.mean()), "std": float(finite.std()),
            "quantiles": {f"{q:g}": float(np.quantile(finite, q)) for q in QUANTILES}}


def run(args: argparse.Namespace) -> int:
    from stlc.errors import UsageError
    from stlc.training.divergence import eval_note
    from stlc.training.evaluate import evaluate_run
    from stlc.training.run_dir import read_run_json

    if args.episodes is not None and args.episodes <= 0:
        raise UsageError(f"--episodes must be > 0, got {args.episodes}")
    if args.gif is not None and not str(args.gif).lower().endswith(".gif"):
        raise UsageError(f"--gif {args.gif}: the file name must end in .gif")
    if args.paths < 0:
        raise UsageError(f"--paths must be ≥ 0 (0: no trajectory figure), got {args.paths}")
    _check_choices(args)
    ev = evaluate_run(args.run, args.checkpoint, episodes=args.episodes, spec_path=args.spec,
                      eval_seed=args.eval_seed)
    res = ev.result
    per_seed = {str(seed): {"success_rate": float(res.success[i].mean()),
                            "return_mean": float(res.returns[i].mean()),
                            "robustness": robustness_summary(res.robustness[i])}
                for i, seed in enumerate(ev.seeds)}
    summary = {"checkpoint": ev.checkpoint, "step": ev.step, "episodes": int(res.success.shape[1]),
               "success_rate": float(res.success.mean()), "per_seed": per_seed,
               "robustness": robustness_summary(res.robustness.ravel())}
    why = _failures(ev)
    if why is not None:
        summary["failures"] = why.to_dict()
    out = Path(args.out_dir) if args.out_dir else Path(args.run) / "eval" / ev.checkpoint
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    _figures(ev, args, out)
    _print(summary, ev.seeds, out)
    note = eval_note(read_run_json(Path(args.run)), ev.step)   # a run recorded diverging
    if note is not None:
        print(note, file=sys.stderr)
    if why is not None and why.lines():
        print("\n".join(why.lines()), file=sys.stdout)
    if args.gif:
        print(f"wrote {_gif(ev, args)}", file=sys.stdout)
    return 0


def _failures(ev: Any) -> FailureReport | None:
    """Which sub-formula each failing episode broke first, and by how much (fragment specs with
    recorded paths; None otherwise)."""
    from stlc.training.failures import explain_failures

    res = ev.result
    if res.trajectories is None or not ev.spec.checked.in_fragment:
        return None
    return explain_failures(ev.spec, res.trajectories, res.success.reshape(-1).tolist())


def _check_choices(args: argparse.Namespace) -> None:
    """--seed and --episode against the run folder, before an evaluation that may take minutes."""
    from stlc.errors import UsageError
    from stlc.training.run_dir import read_config, read_run_json

    seeds = list(read_run_json(Path(args.run)).get("seeds", []))
    if args.seed is not None and args.seed not in seeds:
        raise UsageError(f"--seed {args.seed}: the run's seeds are {seeds}")
    if args.gif is not None:
        episodes = args.episodes or read_config(Path(args.run)).eval_episodes
        if not 0 <= args.episode < episodes:
            raise UsageError(f"--episode {args.episode}: the evaluation runs episodes 0..{episodes - 1}")


def _gif(ev: Any, args: argparse.Namespace) -> Path:
    from stlc.errors import UsageError
    from stlc.training.animation import animate_episode, episode_of
    from stlc.training.plots import regions_of
    from stlc.training.run_dir import read_config

    res = ev.result
    episodes = res.success.shape[1]
    if res.trajectories is None:
        raise UsageError("--gif: this env does not record its plant trajectory")
    i = ev.seeds.index(args.seed) if args.seed is not None else 0
    cfg = read_config(Path(args.run))
    ep = episode_of(res.trajectories[i * episodes + args.episode],
                    cfg.agent_spec(ev.spec),   # the flags the agent read
                    cfg.d_sc, cfg.d_ca, bool(res.success[i, args.episode]))
    arena = _arena(ev) if len(ev.spec.signals) >= 2 else None   # a plane the plant declares
    return animate_episode(ep, Path(args.gif), regions=regions_of(ev.spec.checked.formula) if arena else (),
                           path_view=arena is not None, arena=arena,
                           title=f"{ev.checkpoint}, seed {ev.seeds[i]}, episode {args.episode}:")


def _arena(ev: Any) -> Any:
    """The plot arena the run's plant declares (``stlc_arena``), or None."""
    from stlc.env.plant_interface import declared_arena
    from stlc.training.plant_source import plant_class

    return declared_arena(plant_class(ev.env_id))   # None for a plant given from Python


def _figures(ev: Any, args: argparse.Namespace, out: Path) -> None:
    from stlc.training.plots import plot_robustness, plot_trajectories, regions_of

    res = ev.result
    i = ev.seeds.index(args.seed) if args.seed is not None else 0
    name = f"{ev.checkpoint} (step {ev.step}), seed {ev.seeds[i]}"
    plot_robustness(res.robustness[i], out / "robustness.png", f"robustness: {name}")
    if res.trajectories is None or args.paths == 0:
        return
    episodes = res.success.shape[1]
    paths = res.trajectories[i * episodes:(i + 1) * episodes][: args.paths]
    signals = ev.spec.signals
    if len(signals) < 2:  # one signal: plot it against time
        paths = [np.column_stack([np.arange(len(p)), p[:, 0]]) for p in paths]
        signals = ("time step", signals[0])
    plot_trajectories(paths, res.success[i][: args.paths].tolist(),
                      regions_of(ev.spec.checked.formula) if len(ev.spec.signals) >= 2 else [],
                      out / "trajectories.png", signals=signals,
                      arena=_arena(ev),
                      title=f"{len(paths)} paths: {name}")


def _print(summary: dict[str, Any], seeds: list[int], out: Path) -> None:
    rob = summary["robustness"]
    lines = [f"{summary['checkpoint']} (step {summary['step']}): success rate "
             f"{summary['success_rate']:.3f} over {summary['episodes']} episodes x {len(seeds)} seed(s)"]
    if rob["mean"] is not None:
        q = rob["quantiles"]
        lines.append(f"robustness: mean {rob['mean']:.4g}; min {q['0']:.4g}, 5% {q['0.05']:.4g}, "
                     f"median {q['0.5']:.4g}, 95% {q['0.95']:.4g}, max {q['1']:.4g}")
    if len(seeds) > 1:
        lines += [f"  seed {k}: success {v['success_rate']:.3f}, return {v['return_mean']:.2f}"
                  for k, v in summary["per_seed"].items()]
    lines.append(f"wrote {out}/summary.json, robustness.png, trajectories.png")
    print("\n".join(lines), file=sys.stdout)
