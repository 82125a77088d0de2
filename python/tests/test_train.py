"""The trainers from Python against the command line: the same run directories, bitwise, and a
Ctrl-C that stops a run after its iteration so that resume= continues it to the same end."""

from __future__ import annotations

import _thread
import json
import re
import signal
import subprocess
import threading
import time

import pytest
from test_envs import BIN, ROOT

import snn4hrl

TINY = {"n_iterations": 3, "batch_size": 3000, "max_path_length": 100}


def cli(*args: str) -> None:
    subprocess.run([BIN, *args], check=True, capture_output=True)


def run_files(d) -> dict:
    """Every file of a run but its wall times (progress.csv's time columns, TensorBoard's tb/)
    and its lock."""
    out = {}
    for p in sorted(d.rglob("*")):
        if p.is_file() and p.name != ".lock" and "tb" not in p.relative_to(d).parts:
            text = p.read_bytes()
            if p.name == "progress.csv":
                rows = [r.split(",") for r in text.decode().splitlines()]
                keep = [i for i, k in enumerate(rows[0]) if not k.endswith("Time")]
                text = "\n".join(",".join(r[i] for i in keep) for r in rows).encode()
            out[str(p.relative_to(d))] = text
    return out


def sets(options: dict) -> list[str]:
    return [f"--set={k}={v}" for k, v in options.items()]


def test_pretrain_from_python_writes_the_clis_run(tmp_path):
    cli("pretrain", "--preset", "swimmer-snn-bilinear-mi", "--seed", "3", "--threads", "1", "--visit-rollouts", "6",
        "--out", str(tmp_path / "cli"), *sets(TINY))
    d = snn4hrl.pretrain("swimmer-snn-bilinear-mi", tmp_path / "py", seed=3, threads=2, visit_rollouts=6, **TINY)
    assert d == tmp_path / "py"
    assert run_files(d) == run_files(tmp_path / "cli")


def test_hier_and_multipolicy_from_python_write_the_clis_runs(tmp_path):
    skills = ROOT / "pretrained" / "swimmer-snn-bilinear-a0-s10"
    opts = {"n_iterations": 2, "batch_size": 4000, "max_path_length": 1000}
    cli("hier", "--preset", "swimmer-gather-hier", "--skills", str(skills), "--visit-rollouts", "1",
        "--out", str(tmp_path / "cli"), *sets(opts))
    snn4hrl.hier("swimmer-gather-hier", tmp_path / "py", skills=skills, visit_rollouts=1, **opts)
    assert run_files(tmp_path / "py") == run_files(tmp_path / "cli")
    small = {"n_iterations": 1, "batch_size": 1000, "max_path_length": 100}
    cli("multipolicy", "--k", "2", "--seed", "70", "--visit-rollouts", "2", "--out", str(tmp_path / "cli-set"),
        *sets(small))
    snn4hrl.multipolicy(out=tmp_path / "py-set", k=2, seed=70, visit_rollouts=2, **small)
    assert run_files(tmp_path / "py-set") == run_files(tmp_path / "cli-set")
    seeds = [json.loads((tmp_path / "py-set" / f"policy{i}" / "params.json").read_text())["config"]["seed"]
             for i in range(2)]
    assert seeds == [70, 80]
    with pytest.raises(ValueError, match="was trained with seed 70, not 10"):
        snn4hrl.multipolicy(out=tmp_path / "py-set", k=2, visit_rollouts=2, **small)


class InterruptAfter(threading.Thread):
    """Presses Ctrl-C once `run_dir` has saved `iterations`: `_thread.interrupt_main` trips
    Python's SIGINT flag for the main thread, as a delivered SIGINT does, which is what the
    trainer's wait loop checks (`sent_at`: the iterations saved when it fired).

    `_thread.interrupt_main` does nothing while SIGINT is ignored, and a Python started in the
    background of a non-interactive shell (`cmd &` in a script, as CI may run the suite) starts
    with SIGINT ignored; use it under `ctrl_c_handled`."""

    def __init__(self, run_dir, iterations: int):
        super().__init__(daemon=True)
        self.checkpoint, self.iterations, self.sent_at = run_dir / "checkpoint.json", iterations, None
        self.start()

    def run(self) -> None:
        while True:
            try:
                done = json.loads(self.checkpoint.read_text())["iterations_done"]
                if done >= self.iterations:
                    break
            except (OSError, ValueError, KeyError):
                pass
            time.sleep(0.002)
        _thread.interrupt_main(signal.SIGINT)
        self.sent_at = done


@pytest.fixture
def ctrl_c_handled():
    """Python's own Ctrl-C handler for the test, as an interactive Python has it (the process may
    have inherited SIGINT ignored)."""
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, before)


@pytest.mark.usefixtures("ctrl_c_handled")
def test_ctrl_c_stops_after_the_iteration_and_resume_continues_bitwise(tmp_path):
    # 300 short iterations: the signal, sent once two are saved, lands long before the end.
    long = {"n_iterations": 300, "batch_size": 1000, "max_path_length": 100}
    snn4hrl.pretrain("swimmer-trpo", tmp_path / "whole", visit_rollouts=2, **long)
    ctrl_c = InterruptAfter(tmp_path / "cut", 2)
    try:
        snn4hrl.pretrain("swimmer-trpo", tmp_path / "cut", visit_rollouts=2, **long)
    except KeyboardInterrupt as stopped:
        assert re.search(r"stopped after iteration \d+; continue with: snn4hrl.pretrain\(resume=", str(stopped)), stopped
    else:
        pytest.fail(f"the run went to its end; Ctrl-C was pressed after iteration {ctrl_c.sent_at}")
    done = json.loads((tmp_path / "cut" / "checkpoint.json").read_text())["iterations_done"]
    assert 2 <= done < 300, done
    snn4hrl.pretrain(resume=tmp_path / "cut", visit_rollouts=2)
    assert run_files(tmp_path / "cut") == run_files(tmp_path / "whole")


def test_bad_trainer_input_is_a_value_error(tmp_path):
    with pytest.raises(ValueError, match="unknown preset `swimmer-nope`"):
        snn4hrl.pretrain("swimmer-nope", tmp_path / "x")
    with pytest.raises(ValueError, match="max_kl must be in"):
        snn4hrl.pretrain("swimmer-trpo", tmp_path / "x", max_kl=5)
    with pytest.raises(ValueError, match="drop preset"):
        snn4hrl.pretrain("swimmer-trpo", resume=tmp_path / "x")
    with pytest.raises(ValueError, match="skills="):
        snn4hrl.hier("swimmer-gather-hier", tmp_path / "x")
    assert not (tmp_path / "x").exists(), "nothing written"


def test_a_callback_sees_every_row_as_progress_csv_has_it(tmp_path):
    seen = []
    d = snn4hrl.pretrain("swimmer-snn-bilinear-mi", tmp_path / "run", visit_rollouts=2, callback=seen.append, **TINY)
    assert [row["Iteration"] for row in seen] == [0, 1, 2]
    with open(d / "progress.csv") as f:
        header, *rows = [line.split(",") for line in f.read().splitlines()]
    for row, line in zip(seen, rows, strict=True):
        assert list(row) == header
        assert all(row[k] == float(v) for k, v in zip(header, line, strict=True) if not k.endswith("Time"))
    assert (d / "visitation.png").is_file()


def test_a_callback_that_returns_false_stops_the_run_and_resume_continues_bitwise(tmp_path):
    long = {"n_iterations": 5, "batch_size": 1000, "max_path_length": 100}
    snn4hrl.pretrain("swimmer-trpo", tmp_path / "whole", visit_rollouts=2, verbose=False, **long)
    stop_after_two = lambda row: row["Iteration"] < 1  # noqa: E731 - False once iteration 1 is saved
    d = snn4hrl.pretrain("swimmer-trpo", tmp_path / "cut", visit_rollouts=2, callback=stop_after_two, **long)
    assert json.loads((d / "checkpoint.json").read_text())["iterations_done"] == 2
    assert not (d / "visitation.png").exists(), "a stopped run draws no final plot"
    snn4hrl.pretrain(resume=d, visit_rollouts=2)
    assert run_files(d) == run_files(tmp_path / "whole")


def test_a_run_steps_by_iteration_and_holds_its_directory(tmp_path):
    with snn4hrl.Run.create("pretrain", "swimmer-trpo", tmp_path / "run", seed=4, **TINY) as run:
        assert (run.kind, run.iteration, run.n_iterations, run.done) == ("pretrain", 0, 3, False)
        first = run.iterate()
        assert first["Iteration"] == 0 and run.iteration == 1
        with pytest.raises(ValueError, match="in use"):
            snn4hrl.Run.resume(tmp_path / "run")
        progress = run.progress
        rows = len(progress["Iteration"])
        assert rows == 1
        assert run.policy.action_dim == 2
    with snn4hrl.Run.resume(tmp_path / "run") as run:
        assert run.iteration == 1
        assert run.run() is True
        assert run.done
        assert "visitation plot:" in run.finish()
    with pytest.raises(ValueError, match="closed"):
        run.iterate()
