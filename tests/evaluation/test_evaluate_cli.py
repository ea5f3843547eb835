"""herd.evaluate: one output folder per checkpoint, never overwritten silently, bad input in one line first."""

import json
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

import herd.evaluation.plan
from herd.envs import make_env
from herd.evaluate import evaluate, main
from herd.io.checkpoint import Checkpointer
from herd.models import make_qnet

CONF = str(Path(__file__).resolve().parents[2] / "conf")
PROG = "python -m herd.evaluate"


def _config(*overrides: str) -> dict:
    with initialize_config_dir(version_base="1.3", config_dir=CONF):
        cfg = compose(
            "config",
            overrides=["+experiment=sam", "env.inactivity_cutoff=2", "eval.episodes=1", "eval.videos=0", *overrides],
        )
    return OmegaConf.to_container(cfg, resolve=True)


@pytest.fixture
def run(tmp_path) -> Path:
    """A run folder with checkpoints at steps 10 and 20 and a best from step 10 (untrained lite nets)."""
    ckpt, config = Checkpointer(tmp_path / "checkpoints"), _config()
    for step in (10, 20):
        ckpt.save(step, {"qnet": make_qnet("lite").state_dict()}, config)
    score = {"step": 10, "boxes": 0.0, "distance": 1.0, "episodes": 1, "layouts": ["small_empty"], "eval_seed": 1000}
    ckpt.save_best({"qnet": make_qnet("lite").state_dict()}, config, score)
    return tmp_path


@pytest.fixture
def no_episodes(monkeypatch):
    """Any episode that starts fails the test: the checks must all come first."""

    def refuse(*args, **kwargs):
        raise AssertionError("an episode ran before the arguments were checked")

    monkeypatch.setattr(herd.evaluation.plan, "run_episodes", refuse)


def test_each_checkpoint_is_evaluated_into_a_folder_named_after_its_step(run, capsys):
    main([str(run / "checkpoints" / "step_00000010")])
    main([str(run)])  # the run folder: its newest step
    main([str(run / "checkpoints" / "best")])
    out = capsys.readouterr()
    for name in ("step_00000010", "step_00000020", "best_step_00000010"):
        folder = run / "eval" / name
        summary = json.loads((folder / "summary.json").read_text())
        assert summary["dqn"]["small_empty"]["episodes"] == 1
        assert f"results written to {folder}" in out.out
    assert sorted(p.name for p in (run / "eval").iterdir()) == ["best_step_00000010", "step_00000010", "step_00000020"]
    assert "episodes" in out.err and "1/1" in out.err  # the tqdm bar, on stderr


def test_results_are_never_overwritten_silently(run, capsys):
    main([str(run), "--episodes", "1"])
    summary = run / "eval" / "step_00000020" / "summary.json"
    before = summary.read_text()
    capsys.readouterr()
    main([str(run), "--episodes", "2"])  # the default folder holds results: they stay, a new folder is used
    out = capsys.readouterr().out
    fresh = run / "eval" / "step_00000020-2"
    assert summary.read_text() == before and json.loads((fresh / "summary.json").read_text())["dqn"]
    assert f"note: {summary.parent} already holds results (kept); writing to {fresh}" in out
    assert f"results written to {fresh}" in out
    main([str(run), "--episodes", "1"])
    assert (run / "eval" / "step_00000020-3" / "summary.json").is_file()  # never one that exists
    capsys.readouterr()
    with pytest.raises(SystemExit) as exit_info:  # a folder asked for with --out is refused instead
        main([str(run), "--episodes", "2", "--out", str(fresh)])
    err = capsys.readouterr().err
    assert exit_info.value.code == 1 and err.count("\n") == 1 and f"{fresh} already holds results" in err
    with pytest.raises(FileExistsError, match="already holds results"):  # the Python API refuses as before
        evaluate(run, episodes=1)
    main([str(run), "--episodes", "2", "--overwrite"])
    assert json.loads(summary.read_text())["dqn"]["small_empty"]["episodes"] == 2


def _corrupt(run: Path) -> Path:
    for folder in (run / "checkpoints").glob("step_*"):
        state = folder / "state.pt"
        state.write_bytes(state.read_bytes()[:100])
    return run


def _another_net(run: Path) -> Path:
    folder = Checkpointer(run / "checkpoints").save(30, {"qnet": make_qnet("lite").state_dict()}, _config("qnet=paper"))
    return folder


@pytest.mark.parametrize(
    ("argv", "code", "says"),
    [
        (["{run}", "--baseline", "greedyy"], 2, "invalid choice: 'greedyy'"),
        (["{run}", "--layout", "small_empty", "--layout", "nowhere"], 2, "invalid choice: 'nowhere'"),
        (["{run}", "--episodes", "0"], 2, "--episodes must be positive"),
        (["{run}", "--threads", "-1"], 2, "--threads must be >= 0"),
        (["{run}/no_such_folder"], 1, "no checkpoint found"),
        (["corrupt"], 1, "no intact checkpoint"),
        (["corrupt/checkpoints/step_00000010"], 1, "state.pt is corrupt"),
        (["another net"], 1, "its qnet weights do not fit its config"),
    ],
)
def test_bad_input_is_one_line_before_any_episode(argv, code, says, run, no_episodes, capsys):
    if argv == ["corrupt"]:
        argv = [str(_corrupt(run))]
    elif argv == ["corrupt/checkpoints/step_00000010"]:
        argv = [str(_corrupt(run) / "checkpoints" / "step_00000010")]
    elif argv == ["another net"]:
        argv = [str(_another_net(run))]
    else:
        argv = [a.format(run=run) for a in argv]
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    err = capsys.readouterr().err
    assert exit_info.value.code == code and "Traceback" not in err
    last = err.strip().splitlines()[-1]
    assert last.startswith(f"{PROG}: error:") and says in last, err
    if code == 1:
        assert err.count("\n") == 1, err
    assert not (run / "eval").exists()


def test_evaluate_from_python_refuses_zero_episodes_and_unknown_layouts(run, no_episodes):
    with pytest.raises(ValueError, match="episodes must be positive, got 0"):
        evaluate(run, episodes=0)
    with pytest.raises(ValueError, match="unknown layout 'nowhere'"):
        evaluate(run, layouts=["small_empty", "nowhere"], episodes=1)
    with pytest.raises(ValueError, match="unknown baseline 'greedyy'"):
        evaluate(run, episodes=1, baselines=("greedyy",))


def test_set_replaces_a_stored_key_and_names_the_output_folder(run):
    from herd.evaluate import prepare

    plan = prepare(run / "checkpoints" / "step_00000020", episodes=1, overrides={"env.controller.stop_rule": "main"})
    assert plan.config["env"]["controller"]["stop_rule"] == "main"  # the sam experiment stored "paper"
    assert plan.out_dir == run / "eval" / "step_00000020+env.controller.stop_rule=main"
    plain = prepare(run / "checkpoints" / "step_00000020", episodes=1)
    assert plain.config["env"]["controller"]["stop_rule"] == "paper"


@pytest.mark.parametrize(
    "item, message",
    [
        ("env.controller.stop_rul=main", "no such key"),
        ("env.controller.stop_rule=strict", "stop_rule must be one of"),
        ("stop_rule", "KEY=VALUE"),
    ],
)
def test_a_bad_set_is_one_line_before_any_episode(run, no_episodes, capsys, item, message):
    with pytest.raises(SystemExit) as exit_info:
        main([str(run), "--episodes", "1", "--set", item])
    assert exit_info.value.code == 1
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


def test_a_policy_that_does_not_act_alone_is_refused_before_any_episode(run, no_episodes, capsys, monkeypatch):
    from herd.policies import registry

    spec = registry.PolicyType("part", ("qnet",), registry.POLICY_TYPES["spatial_q"].build, "test", acts_in_env=False)
    monkeypatch.setitem(registry.POLICY_TYPES, "part", spec)
    with pytest.raises(SystemExit) as exit_info:
        main([str(run), "--policy-type", "part"])
    err = capsys.readouterr().err
    assert exit_info.value.code == 1 and len(err.strip().splitlines()) == 1
    assert "holds a part policy, which does not act in the env on its own" in err


def test_another_policy_type_is_evaluated_into_its_own_folder(run, capsys):
    main([str(run), "--policy-type", "spatial_q"])  # the stored type: the usual folder
    main([str(run), "--policy-type", "random"])
    names = sorted(p.name for p in (run / "eval").iterdir())
    assert names == ["step_00000020", "step_00000020+policy.type=random"]
    summary = json.loads((run / "eval" / names[1] / "summary.json").read_text())
    assert list(summary) == ["random"]


def test_an_evaluation_killed_before_its_results_is_run_again(run, capsys):
    partial = run / "eval" / "step_00000020" / "videos"
    partial.mkdir(parents=True)
    (partial / "dqn_small_empty_ep00.gif").write_bytes(b"half a gif")  # what a kill mid-episode leaves
    main([str(run), "--videos", "0"])
    assert (run / "eval" / "step_00000020" / "summary.json").is_file() and not partial.exists()
    before = (run / "eval" / "step_00000020" / "summary.json").read_text()
    main([str(run)])  # a complete result is still never replaced silently: the next goes beside it
    assert "already holds results (kept)" in capsys.readouterr().out
    assert (run / "eval" / "step_00000020" / "summary.json").read_text() == before


def test_a_failing_policy_keeps_the_episodes_played_before_it(run, capsys, monkeypatch):
    """One policy's error once lost every episode the policies before it had played (the quickstart's
    `--baseline random` on a HeRD run failed after HeRD's episodes); a rerun then replaces the partial file.
    In this process (--workers 1), where the patched run_episodes is; test_parallel_eval has the workers' case."""
    played = herd.evaluation.plan.run_episodes

    def random_fails(policy, *args, **kwargs):
        if args[-1] == "random":  # the policy's name
            raise ValueError("a path was needed")
        return played(policy, *args, **kwargs)

    monkeypatch.setattr(herd.evaluation.plan, "run_episodes", random_fails)
    out = run / "eval" / "step_00000020"
    with pytest.raises(ValueError, match="a path was needed"):
        main([str(run), "--baseline", "random", "--videos", "0", "--workers", "1"])
    assert "the 1 episodes played are in" in capsys.readouterr().err
    rows = (out / "episodes.partial.csv").read_text().splitlines()
    assert len(rows) == 2 and rows[1].startswith("dqn,small_empty,0,")
    assert not (out / "summary.json").exists()
    monkeypatch.setattr(herd.evaluation.plan, "run_episodes", played)
    main([str(run), "--baseline", "random", "--videos", "0"])  # interrupted: run again into the same folder
    assert (out / "summary.json").is_file() and not (out / "episodes.partial.csv").exists()


def test_another_evaluation_seed_gets_its_own_folder(tmp_path):
    from herd.evaluate import default_out_dir

    step = tmp_path / "checkpoints" / "step_00000010"
    assert default_out_dir(step) == default_out_dir(step, 1) == tmp_path / "eval" / "step_00000010"
    assert default_out_dir(step, 2) == tmp_path / "eval" / "step_00000010+eval.seed=2"


def test_the_greedy_heuristic_baseline_plays_on_the_same_rooms_with_its_own_low_level(tmp_path):
    """`greedy` gives paths, so its episodes run with low_level=diffusion although the SAM config says spfa."""
    from herd.evaluate import BASELINES, evaluate
    from herd.policies.scripted_pusher import ScriptedPusherPolicy

    shipped = Path(__file__).resolve().parents[2] / "experiments" / "sam_small_empty" / "seed0" / "checkpoint_best"
    assert "greedy" in BASELINES
    summary = evaluate(shipped, episodes=1, videos=0, out_dir=tmp_path, progress=False, baselines=("greedy",))
    assert summary["greedy"]["small_empty"]["boxes_mean"] >= 1  # the pusher delivers
    rows = (tmp_path / "episodes.csv").read_text().splitlines()
    ids = {line.split(",")[0]: line.split(",")[3] for line in rows[1:]}
    assert ids["greedy"] == ids["dqn"]  # the same room
    with pytest.raises(RuntimeError, match="bind_env"):
        ScriptedPusherPolicy()(make_env("small_empty", seed=0, low_level="diffusion").reset())


def test_threads_pins_torch_for_the_evaluation(run, no_episodes, capsys):
    """Two evaluations side by side at torch's one thread per core oversubscribe the cores (HeRD ran ~10x slower)."""
    before = torch.get_num_threads()
    try:
        torch.set_num_threads(2)
        with pytest.raises(SystemExit):
            main([str(run / "no_such_folder"), "--threads", "1"])
        assert torch.get_num_threads() == 1
    finally:
        torch.set_num_threads(before)


def test_set_of_a_policy_option_reaches_the_policy_not_only_the_env():
    """--set diffusion.sampler=ddpm once left the shipped HeRD policy sampling with its stored DDIM, silently."""
    from herd.evaluate import prepare
    from herd.policies.diffusion_path import DiffusionPathPolicy

    shipped = Path(__file__).resolve().parents[2] / "experiments/tables_60k/runs/herd_seed0/checkpoints/best"

    def samplers(plan) -> list[str]:
        modules = next(iter(plan.policies.values())).modules()
        return [m.sampler.sampler for m in modules if isinstance(m, DiffusionPathPolicy)]

    assert samplers(prepare(shipped, episodes=1, out_dir=Path("unused"))) == ["ddim"]
    plan = prepare(shipped, episodes=1, out_dir=Path("unused"), overrides={"diffusion.sampler": "ddpm"})
    assert plan.config["diffusion"]["sampler"] == "ddpm"
    assert samplers(plan) == ["ddpm"]


def test_policies_that_write_no_path_drive_by_shortest_path_in_a_herd_run(tmp_path):
    """The quickstart's `--baseline random` on a HeRD checkpoint (env.low_level=herd) once failed at the first
    step that pushed no box, after HeRD's episodes had run: random goals and a Q-network alone write no path."""
    from herd.evaluate import prepare
    from herd.evaluation.episodes import run_episodes
    from herd.policies.binding import required_low_level

    shipped = Path(__file__).resolve().parents[2] / "experiments/tables_60k/runs/herd_seed0/checkpoints/best"
    plan = prepare(shipped, episodes=1, out_dir=tmp_path, baselines=("random",), policy_type="spatial_q")
    assert plan.config["env"]["low_level"] == "herd"
    assert {name: required_low_level(p) for name, p in plan.policies.items()} == {"dqn": "spfa", "random": "spfa"}
    config = {**plan.config, "env": {**plan.config["env"], "inactivity_cutoff": 2}}
    rows = run_episodes(plan.policies["random"], OmegaConf.create(config), "small_empty", 1, 1, tmp_path, 0, "random")
    assert rows[0]["steps"] >= 2
