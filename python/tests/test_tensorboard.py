"""Every run writes TensorBoard event files into tb/: the scalars of progress.csv by iteration and
by robot step, read back here with TensorBoard's own reader; a resumed run adds a file that
starts after its checkpoint, so the curve has each iteration once."""

from __future__ import annotations

import csv
import json

import numpy as np
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

import snn4hrl

TINY = {"batch_size": 2000, "max_path_length": 100}


def scalars(path) -> dict[str, list[tuple[int, float]]]:
    """The scalars of an event file, or of a directory of them (TensorBoard's reading)."""
    acc = EventAccumulator(str(path), size_guidance={"scalars": 0})
    acc.Reload()
    return {tag: [(e.step, e.value) for e in acc.Scalars(tag)] for tag in acc.Tags()["scalars"]}


def progress(run) -> list[dict[str, str]]:
    with open(run / "progress.csv", newline="") as f:
        return list(csv.DictReader(f))


def test_the_event_files_hold_progress_csv_and_a_resume_continues_the_curve(tmp_path):
    run = tmp_path / "run"
    snn4hrl.pretrain("swimmer-snn-bilinear-mi", run, seed=2, threads=1, visit_rollouts=2, n_iterations=2, **TINY)
    params = json.loads((run / "params.json").read_text())
    params["config"]["n_iterations"] = 4
    (run / "params.json").write_text(json.dumps(params))
    snn4hrl.pretrain(resume=run, visit_rollouts=2)

    files = sorted((run / "tb").glob("events.out.tfevents.*"))
    assert len(files) == 2, "one file per session"
    # The resumed session's file starts after the checkpoint it continued.
    assert [s for s, _ in scalars(files[0])["iteration/AverageReturn"]] == [0, 1]
    assert [s for s, _ in scalars(files[1])["iteration/AverageReturn"]] == [2, 3]
    rows = progress(run)
    assert [r["Iteration"] for r in rows] == ["0", "1", "2", "3"]
    got = scalars(run / "tb")
    for column in ["AverageReturn", "MeanKL", "MutualInformation", "Time"]:
        want = [np.float32(float(r[column])) for r in rows]
        by_iteration = got[f"iteration/{column}"]
        assert [s for s, _ in by_iteration] == [0, 1, 2, 3], column
        assert [np.float32(v) for _, v in by_iteration] == want, column
        by_steps = got[f"env_steps/{column}"]
        assert [s for s, _ in by_steps] == [int(r["EnvSteps"]) for r in rows], column
        assert [np.float32(v) for _, v in by_steps] == want, column
    assert "iteration/Iteration" not in got and "iteration/EnvSteps" not in got
