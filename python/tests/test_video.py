"""Videos: snn4hrl.video's MP4s (frames, size, not blank, decoded by ffprobe and ffmpeg), Gather's
frames showing its apples and bombs, and Gymnasium's RecordVideo over every environment."""

from __future__ import annotations

import json
import subprocess

import gymnasium
import numpy as np
import pytest
from gymnasium.wrappers import RecordVideo
from test_envs import ROOT
from test_render import looks_like_a_scene
from test_skills import SNN

import snn4hrl

MAZE0_HIER = ROOT / "results" / "maze0" / "runs" / "swimmer-maze0" / "snn50-a0-seed1"


def probe(path) -> dict:
    """ffprobe's count of the frames it decoded, and the stream's codec and size."""
    o = subprocess.run(
        ["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
         "stream=codec_name,width,height,nb_read_frames", "-of", "json", str(path)],
        check=True, capture_output=True, text=True,
    )
    return json.loads(o.stdout)["streams"][0]


def frames(path, width: int, height: int) -> np.ndarray:
    """Every frame of the video, decoded by ffmpeg, as (n, height, width, 3) uint8."""
    raw = subprocess.run(
        ["ffmpeg", "-v", "error", "-i", str(path), "-f", "rawvideo", "-pix_fmt", "rgb24", "-"],
        check=True, capture_output=True,
    ).stdout
    return np.frombuffer(raw, np.uint8).reshape(-1, height, width, 3)


def red_and_green(frame: np.ndarray) -> tuple[int, int]:
    """Pixels where red, and where green, stands out from the other two channels."""
    r, g, b = (frame[..., i].astype(int) for i in range(3))
    return int(((r > g + 60) & (r > b + 60)).sum()), int(((g > r + 50) & (g > b + 50)).sum())


def test_an_snn_video_is_a_captioned_clip_per_latent(tmp_path):
    out = snn4hrl.video(SNN, tmp_path / "skills.mp4", steps=20, every=2, width=160, height=120)
    assert out == tmp_path / "skills.mp4"
    s = probe(out)
    assert (s["codec_name"], s["width"], s["height"], int(s["nb_read_frames"])) == ("h264", 160, 120, 6 * 10)
    video = frames(out, 160, 120)
    assert len(video) == 60 and all(looks_like_a_scene(f) for f in video)
    # The caption is a dark band over the top of every frame; the latents' clips differ.
    assert all(f[:10].mean() < f[40:].mean() - 30 for f in video)
    assert not np.array_equal(video[5], video[55])
    assert not list(tmp_path.glob("*.part")), "no temporary file left"


def test_a_manager_video_replays_its_rollout_in_the_maze(tmp_path):
    out = snn4hrl.video(MAZE0_HIER, tmp_path / "maze.mp4", steps=600, every=50, width=160, height=160)
    assert int(probe(out)["nb_read_frames"]) == 12
    first = frames(out, 160, 160)[0]
    assert looks_like_a_scene(first)
    red, green = red_and_green(first)
    assert green > 100 and red == 0, "the maze's goal, seen from above"


def test_gather_frames_show_the_apples_and_the_bombs():
    env = gymnasium.make("snn4hrl/SwimmerGather-v0", render_mode="rgb_array")
    env.reset(seed=0)
    red, green = red_and_green(env.render())
    assert red > 200 and green > 200, (red, green)
    env = gymnasium.make("snn4hrl/SwimmerPretrain-v0", render_mode="rgb_array")
    env.reset(seed=0)
    assert red_and_green(env.render()) == (0, 0), "no objects in pre-training"


@pytest.mark.parametrize("env_id", sorted(snn4hrl.env_ids()))
def test_gymnasiums_record_video_works_on_every_environment(tmp_path, env_id):
    env = gymnasium.make(env_id, render_mode="rgb_array", width=96, height=96)
    env = RecordVideo(env, str(tmp_path), episode_trigger=lambda episode: True, disable_logger=True)
    env.reset(seed=0)
    for _ in range(12):
        env.step(env.action_space.sample())
    assert len(env.recorded_frames) == 13  # the reset's frame and one per step
    assert all(f.shape == (96, 96, 3) for f in env.recorded_frames)
    env.close()
    (mp4,) = tmp_path.glob("*.mp4")
    # MoviePy cuts the clip at ⌊frames / fps × fps⌋, which loses the last frame at some rates.
    assert int(probe(mp4)["nb_read_frames"]) in (12, 13)


def test_bad_video_input_is_a_value_error_and_writes_nothing(tmp_path):
    with pytest.raises(ValueError, match="even width and height"):
        snn4hrl.video(SNN, tmp_path / "x.mp4", width=161)
    with pytest.raises(ValueError, match="latent 9 does not exist"):
        snn4hrl.video(SNN, tmp_path / "x.mp4", latent=9)
    with pytest.raises(ValueError, match=r"\.mp4"):
        snn4hrl.video(SNN, tmp_path / "x.avi")
    assert not list(tmp_path.iterdir())


def test_a_multi_policy_video_films_each_member(tmp_path):
    out = snn4hrl.video(ROOT / "pretrained" / "swimmer-multipolicy", tmp_path / "set.mp4", steps=4, every=2, width=64, height=64)
    assert int(probe(out)["nb_read_frames"]) == 6 * 2
    with pytest.raises(ValueError, match="member 6 does not exist"):
        snn4hrl.video(ROOT / "pretrained" / "swimmer-multipolicy", tmp_path / "x.mp4", latent=6)
    # One member alone is a flat policy: latent 0 is its only one.
    one = ROOT / "pretrained" / "swimmer-multipolicy" / "policy0"
    out = snn4hrl.video(one, tmp_path / "member.mp4", latent=0, steps=3, width=64, height=64)
    assert int(probe(out)["nb_read_frames"]) == 3
    with pytest.raises(ValueError, match="flat policy: it has no latents"):
        snn4hrl.video(one, tmp_path / "y.mp4", latent=1)
