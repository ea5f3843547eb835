"""Evaluation videos reach the run's TorchRL logger through VideoRecorder, beside the GIF files."""

import torch
from torchrl.record.loggers import CSVLogger

from herd.evaluation.episodes import run_episodes
from herd.policies import RandomGoalPolicy


def test_video_episodes_go_to_the_logger_and_to_gifs(tmp_path):
    logger = CSVLogger("videos_test", log_dir=str(tmp_path / "logs"))
    cfg = {"env": {"inactivity_cutoff": 2}}
    rows = run_episodes(
        RandomGoalPolicy(0), cfg, "small_empty", 2, 1, tmp_path / "gifs", 1, "random", video_logger=logger, video_step=7
    )
    logged = sorted((tmp_path / "logs").rglob("*.pt"))
    assert [p.name for p in logged] == ["random_small_empty_ep00_7.pt"]
    video = torch.load(logged[0], weights_only=True)
    assert video.dtype == torch.uint8 and video.shape[:3] == (1, rows[0]["steps"] + 1, 3)  # reset frame + steps
    assert sorted(p.name for p in (tmp_path / "gifs").iterdir()) == ["random_small_empty_ep00.gif"]


def test_without_a_logger_only_gifs_are_written(tmp_path):
    run_episodes(RandomGoalPolicy(0), {"env": {"inactivity_cutoff": 2}}, "small_empty", 1, 1, tmp_path / "gifs", 1)
    assert [p.suffix for p in (tmp_path / "gifs").iterdir()] == [".gif"]
    assert not list(tmp_path.rglob("*.pt"))


def test_the_runs_csv_logger_takes_the_videos_without_extra_packages(tmp_path):
    """The logger herd.train builds (not a hand-made one): TorchRL's get_logger would demand mp4 here."""
    from omegaconf import OmegaConf

    from herd.train import video_logger_works
    from herd.training.builders import build_logger, close_logger

    logger = build_logger(OmegaConf.create({"name": "t", "logger": {"backend": "csv"}}), tmp_path)
    assert video_logger_works(logger)
    run_episodes(RandomGoalPolicy(0), {"env": {"inactivity_cutoff": 2}}, "small_empty", 1, 1, None, 1, "random",
                 video_logger=logger, video_step=3)  # fmt: skip
    close_logger(logger)
    assert [p.name for p in tmp_path.rglob("*ep00_3.*")] == ["random_small_empty_ep00_3.pt"]
