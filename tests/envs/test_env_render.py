"""env.render(), the optional `pixels` key and TorchRL's VideoRecorder on top of it."""

from __future__ import annotations

import pytest
import torch
from torchrl.envs import TransformedEnv
from torchrl.envs.utils import check_env_specs
from torchrl.record import CSVLogger, VideoRecorder

from herd.envs import make_env


def test_render_returns_an_rgb_frame_with_the_last_path(fixed_actions):
    env = make_env("small_columns", seed=0)
    with pytest.raises(RuntimeError, match="reset"):
        env.render()
    env.reset()
    before = env.render()
    assert before.dtype.name == "uint8" and before.ndim == 3 and before.shape[2] == 3
    env.rollout(1, policy=fixed_actions(0), auto_reset=False, tensordict=env.reset())
    after = env.render()
    assert after.shape == before.shape and (after != before).any()  # robot moved, path drawn
    large = make_env("large_columns", seed=0)
    large.reset()
    assert large.render().shape[1] == after.shape[1] and large.render().shape[0] > after.shape[0]  # 10x10 room


def test_pixels_key_only_on_request(fixed_actions):
    env = make_env("small_empty", seed=0)
    assert "pixels" not in env.reset()
    env = make_env("small_empty", seed=0, from_pixels=True)
    check_env_specs(env, seed=0)
    td = env.reset()
    frame = env.render()
    assert td["pixels"].dtype == torch.uint8 and tuple(td["pixels"].shape) == frame.shape
    assert torch.equal(td["pixels"], torch.from_numpy(frame))
    r = env.rollout(2, policy=fixed_actions(0))
    assert r["next", "pixels"].shape == (2, *frame.shape)


def test_video_recorder_transform_records_the_pixels(tmp_path, fixed_actions):
    logger = CSVLogger(exp_name="video", log_dir=str(tmp_path), video_format="pt")
    recorder = VideoRecorder(logger=logger, tag="episode", in_keys=["pixels"], skip=1)
    env = TransformedEnv(make_env("small_empty", seed=0, from_pixels=True), recorder)
    env.rollout(3, policy=fixed_actions(0))
    recorder.dump()
    videos = list(tmp_path.rglob("*.pt"))
    assert len(videos) == 1
    video = torch.load(videos[0], weights_only=True)
    assert video.shape[-3] == 3 and video.shape[-4] >= 3  # T frames of (3, H, W)
