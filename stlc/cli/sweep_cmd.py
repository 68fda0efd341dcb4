"""``stlc sweep SWEEP.toml --out DIR``: a grid of variants × seeds, each trial a run folder.

With Ray installed (``pip install 'stlc[ray]'``) the trials run in parallel, one per core on
this machine or across a cluster (``--address``); without it they run one after another.
``--report DIR`` turns a sweep folder into tables and figures (see ``stlc.sweep.report``).
"""
from __future__ import annotations

import argparse
import shlex
import shutil
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from stlc.errors import UsageError

if TYPE_CHECKING:
    from stlc.sweep.sweep_file import Sweep, Trial


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser(
        "sweep", help="train a grid of variants × seeds (parallel on Ray), or report on one",
        description="Run every (variant, seed) trial of SWEEP.toml as its own run folder "
                    "DIR/<variant>/seed<k>; or, with --report DIR, tabulate and plot a sweep.")
    p.add_argument("sweep_file", nargs="?", metavar="SWEEP.toml")
    p.add_argument("--out", metavar="DIR", help="the sweep folder (shared by all nodes on a cluster)")
    p.add_argument("--resume", action="store_true",
                   help="carry on in DIR: finished trials are skipped, the others resume")
    p.add_argument("--address", metavar="ADDR",
                   help="an existing Ray cluster: auto (this node's) or ray://host:port; "
                        "default: a local Ray sized to this machine")
    p.add_argument("--max-concurrent", type=int, metavar="N", help="at most N trials at once")
    p.add_argument("--serial", action="store_true",
                   help="run the trials one after another in this process, even with Ray installed")
    p.add_argument("--only", action="append", default=[], metavar="PATTERN",
                   help="run only the trials whose name (variant/seed<k>) matches, e.g. "
                        "'paper/*' or '*/seed0' (repeatable)")
    p.add_argument("--dry-run", action="store_true", help="check the file and list the trials")
    p.add_argument("--report", metavar="DIR", help="write DIR/report.md, report.csv and figures")
    p.add_argument("--collect", nargs=2, metavar=("DIR", "DEST"),
                   help="copy the finished trials' small files (progress.csv, config.toml, "
                        "run.json, spec.stl) of sweep DIR to DEST, for committing")
    p.add_argument("--partial", action="store_true", help="with --collect: unfinished trials too")
    p.add_argument("--reference", action="append", default=[], metavar="NAME=FOLDER",
                   help="with --report: per-seed CSVs (success<k>.csv, returns<k>.csv) to set "
                        "beside the variant NAME, e.g. proposed=../shared/paper-results/tau_delta_preprocess")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.collect:
        from stlc.sweep.collect import collect

        src, dest = (Path(p).expanduser() for p in args.collect)
        names = collect(src, dest, partial=args.partial)
        print(f"copied {len(names)} trial(s) to {dest}" + "".join(f"\n  {n}" for n in names))
        return 0
    if args.report:
        if args.sweep_file or args.out:
            raise UsageError("stlc sweep --report DIR takes no SWEEP.toml or --out")
        from stlc.sweep.report import write_report

        print(write_report(Path(args.report), [_reference(r) for r in args.reference]))
        return 0
    if args.reference:
        raise UsageError("--reference goes with --report DIR")
    if not args.sweep_file:
        raise UsageError("stlc sweep: give a SWEEP.toml (or --report DIR)")
    if not args.out:
        raise UsageError("stlc sweep: --out DIR is required (the sweep folder)")
    if args.max_concurrent is not None and args.max_concurrent < 1:
        raise UsageError(f"--max-concurrent must be >= 1, got {args.max_concurrent}")
    from stlc.sweep import sweep_file

    sweep = sweep_file.load(args.sweep_file)
    out = Path(args.out).expanduser()
    return launch(sweep, out, args)


def _reference(text: str) -> tuple[str, Path]:
    name, sep, folder = text.partition("=")
    if not sep or not name or not folder:
        raise UsageError(f"--reference expects NAME=FOLDER, got {text!r}")
    path = Path(folder).expanduser()
    if not path.is_dir():
        raise UsageError(f"--reference {name}: {path} is not a folder")
    return name, path


def _selected(trials: list[Trial], patterns: list[str]) -> list[Trial]:
    """The trials named by ``--only`` patterns (all when none); a pattern that matches nothing
    is a mistake worth saying."""
    import fnmatch

    if not patterns:
        return trials
    for pattern in patterns:
        if not any(fnmatch.fnmatchcase(t.name, pattern) or fnmatch.fnmatchcase(t.variant, pattern)
                   for t in trials):
            names = ", ".join(dict.fromkeys(t.variant for t in trials))
            raise UsageError(f"--only {pattern}: matches no trial; variants: {names}")
    return [t for t in trials if any(fnmatch.fnmatchcase(t.name, p) or fnmatch.fnmatchcase(t.variant, p)
                                     for p in patterns)]


def say(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def _prepare(out: Path, sweep_path: Path, resume: bool) -> None:
    copy = out / "sweep.toml"
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {out} is a file, not a folder; choose another --out")
    if out.exists() and any(out.iterdir()) and not resume:
        what = "a sweep" if copy.exists() else "files"
        raise UsageError(f"{out} already holds {what}; pass --resume to carry on there, "
                         "or choose another --out")
    try:
        out.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(sweep_path, copy)
        (out / ".stop").unlink(missing_ok=True)  # a stop request of an earlier session
    except OSError as exc:
        raise UsageError(f"cannot use the sweep folder {out}: {exc.strerror or exc}") from None


def launch(sweep: Sweep, out: Path, args: argparse.Namespace) -> int:
    from stlc.sweep.engines import iter_unfinished, ray_available, run_ray, run_serial
    from stlc.sweep.monitor import Monitor

    trials = _selected(list(sweep.trials), args.only)
    todo = list(iter_unfinished(trials, out))
    if args.dry_run:
        for t in trials:
            state = "to run" if t in todo else "finished"
            print(f"{t.name:<28} {t.config.steps:>9,} steps  preset={t.config.preset or '-'}  {state}")
        return 0
    from stlc.sweep.trial import config_mismatches

    changed = config_mismatches(trials, out) if out.is_dir() else []
    if changed:
        raise UsageError(f"{out}: these trials were trained with other settings than "
                         f"{sweep.path.name} now asks for:\n" + "\n".join(changed) +
                         "\nhint: give the changed variant a new name (a new folder), or delete its "
                         "folders to train them again")
    use_ray = not args.serial and ray_available()
    if args.address and not use_ray:
        raise UsageError("--address needs Ray: pip install 'stlc[ray]'"
                         if not args.serial else "--address and --serial contradict each other")
    _prepare(out, sweep.path, args.resume)
    if not todo:
        say(f"{out}: all {len(trials)} trials are finished; nothing to do")
        return 0
    engine = ("ray" if args.address is None else f"ray at {args.address}") if use_ray else "serial"
    say(f"sweep {sweep.path.name}: {len(trials)} trials, {len(trials) - len(todo)} finished, "
        f"{len(todo)} to run ({engine}) → {out}")
    if not use_ray and not args.serial:
        say("Ray is not installed: the trials run one after another in this process; "
            "for one trial per core (or a cluster): pip install 'stlc[ray]'")
    command = shlex.join(["stlc", "sweep", sweep.path.name, "--out", out.name])
    retries = sweep.max_retries
    with Monitor(todo, out, stream=sys.stderr) as monitor:
        if use_ray:
            results = run_ray(todo, out, command=command, say=monitor.note, address=args.address,
                              max_concurrent=args.max_concurrent, max_retries=retries)
        else:
            results = run_serial(todo, out, command=command, say=monitor.note, max_retries=retries)
    failed = [r for r in results if r.status == "failed"]
    stopped = [r for r in results if r.status == "interrupted"] or len(results) < len(todo)
    resume = shlex.join(["stlc", "sweep", str(args.sweep_file), "--out", str(args.out), "--resume"])
    if failed:
        say(f"{len(failed)} trial(s) failed: " + ", ".join(r.name for r in failed))
    if stopped:
        say(f"stopped; carry on with: {resume}")
        return 130
    if failed:
        return 1
    say(f"sweep finished: {len(trials)} trials in {out}; report with: "
        f"stlc sweep --report {shlex.quote(str(args.out))}")
    return 0
