"""The trainers from Python: the library's typed runs (:class:`snn4hrl.Run`), the ones the
``snn4hrl`` commands drive, in this process, writing the same run directories (``params.json``,
``progress.csv``, ``checkpoint.json``, ``tb/``, the visitation plot), bitwise the CLI's for the
same settings and any thread count.

    snn4hrl.pretrain("swimmer-snn-bilinear-mi", out="runs/snn", n_iterations=100)
    snn4hrl.hier("swimmer-maze0-hier", out="runs/maze", skills="runs/snn", seed=2)
    snn4hrl.pretrain(resume="runs/snn")              # continues an interrupted run, bitwise
    snn4hrl.pretrain("swimmer-trpo", out="runs/flat", callback=lambda row: row["AverageReturn"] < 50)

Keyword options are the run's configuration keys (``--set``). ``callback`` is called after every
iteration with its row (column → value); returning ``False`` stops the run there, resumable.
Ctrl-C stops a run after its current iteration and raises ``KeyboardInterrupt`` saying how to
continue (through Python's own SIGINT handler: a Python started with ``&`` from a script inherits
SIGINT ignored, and then so do its runs); bad input raises ``ValueError`` with the command line's
message. Each call prints a line per iteration on stderr (``verbose=False`` silences it) and
returns the run directory.
"""

from __future__ import annotations

import os
import pathlib
import sys
from typing import Any

from snn4hrl import _native
from snn4hrl.run import Callback, Run, overrides_of


def _train(
    kind: str,
    preset,
    out,
    resume,
    *,
    callback: Callback | None,
    verbose: bool,
    threads,
    visit_rollouts,
    **rest: Any,
) -> pathlib.Path:
    """Runs a ``kind`` run fresh (``preset``, ``out`` and the rest) or continues ``resume``, to
    its end (then its final plot) or until ``callback`` stops it."""
    if resume is not None:
        given = [k for k, v in {"preset": preset, "out": out, **rest}.items() if v not in (None, False, {})]
        if given:
            raise ValueError(f"resume= continues a run with its own settings; drop {', '.join(given)}")
        run = Run.resume(resume, kind=kind, threads=threads, visit_rollouts=visit_rollouts, verbose=verbose)
    else:
        if preset is None or out is None:
            raise ValueError("give preset= and out= (or resume= to continue a run)")
        overrides = rest.pop("overrides")
        run = Run.create(
            kind, preset, out, threads=threads, visit_rollouts=visit_rollouts, verbose=verbose, **rest, **overrides
        )
    with run:
        if run.run(callback):
            summary = run.finish()
            if verbose:
                print(summary, file=sys.stderr)
        return run.dir


def pretrain(
    preset=None,
    out=None,
    *,
    seed=None,
    threads=None,
    force=False,
    resume=None,
    visit_rollouts=None,
    callback: Callback | None = None,
    verbose: bool = True,
    **overrides,
):
    """``snn4hrl pretrain``: skills (or a flat policy) on the CoM-speed proxy reward."""
    rest = dict(seed=seed, force=force, overrides=overrides)
    return _train(
        "pretrain", preset, out, resume, callback=callback, verbose=verbose, threads=threads,
        visit_rollouts=visit_rollouts, **rest
    )


def train(
    preset=None,
    out=None,
    *,
    seed=None,
    threads=None,
    force=False,
    resume=None,
    visit_rollouts=None,
    callback: Callback | None = None,
    verbose: bool = True,
    **overrides,
):
    """``snn4hrl train``: flat TRPO on any task (the CoM baseline with ``coef_inner_rew``)."""
    rest = dict(seed=seed, force=force, overrides=overrides)
    return _train(
        "train", preset, out, resume, callback=callback, verbose=verbose, threads=threads,
        visit_rollouts=visit_rollouts, **rest
    )


def _over_skills(kind: str, preset, out, skills, resume, **rest: Any) -> pathlib.Path:
    """A ``kind`` run over the frozen ``skills`` (required unless it resumes)."""
    if resume is None and skills is None:
        raise ValueError("give skills= (an SNN run or a Multi-policy set)")
    return _train(kind, preset, out, resume, skills=skills, **rest)


def hier(
    preset=None,
    out=None,
    skills=None,
    *,
    seed=None,
    threads=None,
    force=False,
    resume=None,
    visit_rollouts=None,
    callback: Callback | None = None,
    verbose: bool = True,
    **overrides,
):
    """``snn4hrl hier``: a manager over frozen skills (``skills=``: an SNN run, a Multi-policy set,
    or a transition run: its skills with its transition after each switch)."""
    return _over_skills(
        "hier", preset, out, skills, resume, callback=callback, verbose=verbose, threads=threads,
        visit_rollouts=visit_rollouts, seed=seed, force=force, overrides=overrides
    )


def transition(
    preset=None,
    out=None,
    skills=None,
    *,
    seed=None,
    threads=None,
    force=False,
    resume=None,
    visit_rollouts=None,
    callback: Callback | None = None,
    verbose: bool = True,
    **overrides,
):
    """``snn4hrl transition``: a policy that carries the robot from one frozen skill to the next
    (``skills=``: an SNN run or a Multi-policy set); ``hier(skills=`` its directory ``)`` uses it
    after every switch."""
    return _over_skills(
        "transition", preset, out, skills, resume, callback=callback, verbose=verbose, threads=threads,
        visit_rollouts=visit_rollouts, seed=seed, force=force, overrides=overrides
    )


def multipolicy(
    preset: str = "swimmer-trpo",
    out=None,
    *,
    k: int = 6,
    seed: int = 10,
    threads=None,
    visit_rollouts=None,
    callback: Callback | None = None,
    verbose: bool = True,
    **overrides,
):
    """``snn4hrl multipolicy``: K flat policies trained independently, as one skill set, policy i
    seeded ``seed + 10 i``. The same call again continues a set that was stopped; ``callback``
    sees every member's rows (with the member's index as ``"Member"``)."""
    if out is None:
        raise ValueError("give out= (the skill set's directory)")
    skill_set = _native.SkillSet(preset, k, overrides_of(overrides), os.fspath(out), seed)
    again = f"snn4hrl.multipolicy({preset!r}, {os.fspath(out)!r}, k={k}, seed={seed}, ...) again with the same arguments"
    try:
        for index, (name, _, seed, state) in enumerate(skill_set.members()):
            if state == "finished":
                continue
            if verbose:
                print(f"multipolicy: {'resuming' if state == 'partial' else 'training'} {name} (seed {seed})", file=sys.stderr)
            native = skill_set.run(index, threads=threads, visit_rollouts=visit_rollouts, resume_hint=again)
            member = None if callback is None else (lambda row, i=index: callback({**row, "Member": i}))
            with Run(native, verbose=verbose) as run:
                if not run.run(member):
                    return pathlib.Path(out)
                summary = run.finish()
                if verbose:
                    print(summary, file=sys.stderr)
        skill_set.finish()
    finally:
        skill_set.close()
    return pathlib.Path(out)
