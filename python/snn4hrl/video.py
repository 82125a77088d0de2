"""Videos of what a run learned, as ``snn4hrl video`` makes them: an SNN's latents one after the
other, a Multi-policy set's members, or one rollout of a hierarchy's manager in its maze or
Gather, each clip with its caption, encoded as H.264 MP4 by ffmpeg.

    snn4hrl.video("pretrained/swimmer-snn-bilinear-a0-s10", "skills.mp4", steps=250, every=2)
    snn4hrl.video("runs/maze")                   # writes runs/maze/video.mp4

Frames show the task as its sensors see it (a maze from above with its goal, Gather's apples and
bombs around the robot), with the path so far as a trail. For Gymnasium's own recorder,
``gymnasium.wrappers.RecordVideo`` works on every ``snn4hrl/...`` environment made with
``render_mode="rgb_array"``.
"""

from __future__ import annotations

import os
import pathlib
import sys

from snn4hrl import _native


def video(
    run: str | os.PathLike,
    out: str | os.PathLike | None = None,
    *,
    latent: int | None = None,
    steps: int | None = None,
    every: int | None = None,
    width: int = 480,
    height: int = 480,
    seed: int = 0,
    verbose: bool = True,
) -> pathlib.Path:
    """Films the run (or Multi-policy skill set) in ``run`` into ``out`` (default
    ``RUN/video.mp4``): every latent unless ``latent=``, ``steps`` robot steps per clip (default:
    the run's path length), a frame every ``every`` robot steps. Returns the file."""
    path, _, _, summary = _native.video(
        os.fspath(run),
        None if out is None else os.fspath(out),
        latent=latent,
        steps=steps,
        every=every,
        width=width,
        height=height,
        seed=seed,
    )
    if verbose:
        print(summary, file=sys.stderr)
    return pathlib.Path(path)
