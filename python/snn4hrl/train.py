"""The trainers from Python: the same code as the ``snn4hrl`` commands, run in this process,
writing the same run directories (``params.json``, ``progress.csv``, ``checkpoint.json``, the
visitation plot), bitwise the CLI's for the same settings and any thread count.

    snn4hrl.pretrain("swimmer-snn-bilinear-mi", out="runs/snn", n_iterations=100)
    snn4hrl.hier("swimmer-maze0-hier", out="runs/maze", skills="runs/snn", seed=2)
    snn4hrl.pretrain(resume="runs/snn")              # continues an interrupted run, bitwise

Keyword options are the run's configuration keys (``--set``). Ctrl-C stops a run after its
current iteration and raises ``KeyboardInterrupt`` saying how to continue (through Python's own
SIGINT handler: a Python started with ``&`` from a script inherits SIGINT ignored, and then so do
its runs); bad input raises ``ValueError`` with the command line's message. Each call returns the
run directory.
"""

from __future__ import annotations

import json
import os
import pathlib
from typing import Any

from snn4hrl import _native


def _sets(overrides: dict[str, Any]) -> list[str]:
    return [f"--set={k}={v if isinstance(v, str) else json.dumps(v)}" for k, v in overrides.items()]


def _options(**options: Any) -> list[str]:
    """``--name value`` for every option given (``--force`` for ``force=True``)."""
    args: list[str] = []
    for name, value in options.items():
        flag = "--" + name.replace("_", "-")
        if value is True:
            args.append(flag)
        elif value is not None and value is not False:
            args += [flag, os.fspath(value) if isinstance(value, os.PathLike) else str(value)]
    return args


def _run(command: str, preset, out, resume, threads, **rest: Any) -> pathlib.Path:
    """Runs ``snn4hrl COMMAND`` fresh (``preset``, ``out`` and the rest) or with ``--resume``."""
    if resume is not None:
        visit_rollouts = rest.pop("visit_rollouts", None)
        given = [k for k, v in {"preset": preset, "out": out, **rest}.items() if v not in (None, False, {})]
        if given:
            raise ValueError(f"resume= continues a run with its own settings; drop {', '.join(given)}")
        _native.run_command([command, *_options(resume=resume, threads=threads, visit_rollouts=visit_rollouts)])
        return pathlib.Path(resume)
    if preset is None or out is None:
        raise ValueError("give preset= and out= (or resume= to continue a run)")
    overrides = rest.pop("overrides")
    _native.run_command([command, *_options(preset=preset, out=out, threads=threads, **rest), *_sets(overrides)])
    return pathlib.Path(out)


def pretrain(preset=None, out=None, *, seed=None, threads=None, force=False, resume=None, visit_rollouts=None, **overrides):
    """``snn4hrl pretrain``: skills (or a flat policy) on the CoM-speed proxy reward."""
    rest = dict(seed=seed, force=force, visit_rollouts=visit_rollouts, overrides=overrides)
    return _run("pretrain", preset, out, resume, threads, **rest)


def train(preset=None, out=None, *, seed=None, threads=None, force=False, resume=None, visit_rollouts=None, **overrides):
    """``snn4hrl train``: flat TRPO on any task (the CoM baseline with ``coef_inner_rew``)."""
    rest = dict(seed=seed, force=force, visit_rollouts=visit_rollouts, overrides=overrides)
    return _run("train", preset, out, resume, threads, **rest)


def hier(
    preset=None, out=None, skills=None, *, seed=None, threads=None, force=False, resume=None, visit_rollouts=None, **overrides
):
    """``snn4hrl hier``: a manager over frozen skills (``skills=``: an SNN run or a Multi-policy set)."""
    if resume is None and skills is None:
        raise ValueError("give skills= (an SNN run or a Multi-policy set)")
    rest = dict(skills=skills, seed=seed, force=force, visit_rollouts=visit_rollouts, overrides=overrides)
    return _run("hier", preset, out, resume, threads, **rest)


def multipolicy(preset: str = "swimmer-trpo", out=None, *, k: int = 6, threads=None, visit_rollouts=None, **overrides):
    """``snn4hrl multipolicy``: K flat policies trained independently, as one skill set."""
    if out is None:
        raise ValueError("give out= (the skill set's directory)")
    args = _options(preset=preset, k=k, out=out, threads=threads, visit_rollouts=visit_rollouts)
    _native.run_command(["multipolicy", *args, *_sets(overrides)])
    return pathlib.Path(out)
