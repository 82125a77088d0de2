"""A training run from Python, iteration by iteration: the typed run of the Rust library, the
one ``snn4hrl pretrain``, ``train`` and ``hier`` drive.

    run = snn4hrl.Run.create("pretrain", "swimmer-snn-bilinear-mi", "runs/snn", n_iterations=100)
    with run:
        while not run.done:
            row = run.iterate()                  # one TRPO iteration, saved: its progress.csv row
            print(row["Iteration"], row["AverageReturn"])
    run = snn4hrl.Run.resume("runs/snn")         # later: continues bitwise from the checkpoint

A run holds its directory (no other writer may use it) until ``close()`` or the end of its
``with`` block. Ctrl-C during ``iterate()`` lets the iteration finish and save, then raises
``KeyboardInterrupt`` saying how to continue; bad input raises ``ValueError``.
"""

from __future__ import annotations

import csv
import json
import os
import pathlib
import sys
from collections.abc import Callable
from typing import Any

from snn4hrl import _native
from snn4hrl.policy import Policy

#: A callback sees each iteration's row (column → value) and returns ``False`` to stop the run
#: there (its checkpoint is saved, so it resumes); any other return goes on.
Callback = Callable[[dict[str, float]], Any]


def overrides_of(options: dict[str, Any]) -> list[str]:
    """``key=value`` for every configuration key given (lists and numbers as JSON)."""
    return [f"{k}={v if isinstance(v, str) else json.dumps(v)}" for k, v in options.items()]


class Run:
    """One training run (see the module). Make it with :meth:`create` or :meth:`resume`."""

    def __init__(self, native: _native.Run, *, verbose: bool = False) -> None:
        self._native = native
        self.verbose = verbose
        self.last_line = ""

    @classmethod
    def create(
        cls,
        kind: str,
        preset: str,
        out: str | os.PathLike,
        *,
        skills: str | os.PathLike | None = None,
        seed: int | None = None,
        threads: int | None = None,
        force: bool = False,
        visit_rollouts: int | None = None,
        verbose: bool = False,
        **overrides: Any,
    ) -> Run:
        """A fresh run: ``kind`` is ``pretrain``, ``train`` or ``hier`` (with ``skills=``, an SNN run
        or a Multi-policy set); keyword options beyond these are configuration keys."""
        native = _native.Run.create(
            kind,
            preset,
            os.fspath(out),
            overrides_of(overrides),
            seed=seed,
            skills=None if skills is None else os.fspath(skills),
            force=force,
            threads=threads,
            visit_rollouts=visit_rollouts,
        )
        return cls(native, verbose=verbose)

    @classmethod
    def resume(
        cls,
        dir: str | os.PathLike,
        *,
        kind: str | None = None,
        threads: int | None = None,
        visit_rollouts: int | None = None,
        verbose: bool = False,
    ) -> Run:
        """The run in ``dir``, continued from its checkpoint with its own settings."""
        native = _native.Run.resume(os.fspath(dir), kind=kind, threads=threads, visit_rollouts=visit_rollouts)
        return cls(native, verbose=verbose)

    @property
    def dir(self) -> pathlib.Path:
        """The run directory."""
        return pathlib.Path(self._native.dir)

    @property
    def kind(self) -> str:
        """``pretrain``, ``train`` or ``hier``."""
        return self._native.kind

    @property
    def iteration(self) -> int:
        """Iterations done."""
        return self._native.iteration

    @property
    def n_iterations(self) -> int:
        """Iterations in all."""
        return self._native.n_iterations

    @property
    def done(self) -> bool:
        """Whether every iteration is done."""
        return self._native.done

    def iterate(self) -> dict[str, float]:
        """Runs one TRPO iteration and saves it (``progress.csv``, ``tb/``, the checkpoint); returns
        its row."""
        row, line, warning = self._native.iterate()
        self.last_line = line
        if self.verbose:
            if warning:
                print(warning, file=sys.stderr)
            print(f"itr {self.iteration - 1:>4}/{self.n_iterations} | {line}", file=sys.stderr)
        return dict(row)

    def run(self, callback: Callback | None = None) -> bool:
        """Runs the remaining iterations, calling ``callback`` with each row; returns ``True`` when
        every iteration is done, ``False`` when the callback stopped the run (it resumes)."""
        try:
            while not self.done:
                row = self.iterate()
                if callback is not None and callback(row) is False:
                    return False
        except KeyboardInterrupt as e:
            if str(e):
                raise  # from iterate(): it says where the run stopped and how to continue
            # Ctrl-C between iterations (in the callback, say): the last one is saved.
            raise KeyboardInterrupt(self._native.stopped_message()) from None
        return True

    def finish(self) -> str:
        """Draws the final plot (``visitation.png``) from the policy as it is now; returns what it
        showed, as the command line prints it."""
        return self._native.finish()

    @property
    def progress(self):
        """The rows of ``progress.csv`` so far: a pandas DataFrame when pandas is installed, else a
        dict of column → list of values."""
        with open(self.dir / "progress.csv", newline="") as f:
            rows = list(csv.reader(f))
        header, rows = rows[0], rows[1:]
        columns = {name: [float(r[i]) for r in rows] for i, name in enumerate(header)}
        try:
            import pandas
        except ImportError:
            return columns
        return pandas.DataFrame(columns)

    @property
    def policy(self) -> Policy:
        """The trained Gaussian policy as of the last checkpoint (not for a hierarchy: its skills
        are a policy of their own)."""
        return Policy(self.dir)

    def close(self) -> None:
        """Releases the run directory; the run can do nothing more."""
        self._native.close()

    def __enter__(self) -> Run:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"snn4hrl.Run({self.kind}, {str(self.dir)!r})"

