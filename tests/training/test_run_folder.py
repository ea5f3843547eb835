"""Run folder names: one canonical spelling of the overrides, safe to pass back to Hydra, old names still read."""

import json
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir
from hydra.core.override_parser.overrides_parser import OverridesParser

from herd.io.checkpoint import resolve_checkpoint
from herd.io.run_names import SHORT_NAME, legacy_run_name, renamed_run, run_hash, run_key, run_name
from herd.training.run_folder import (
    check_run_record,
    diffusion_checkpoint,
    experiment_default,
    name_free_keys,
    run_folder,
)

CONF = str(Path(__file__).resolve().parents[2] / "conf")
EXCLUDED = name_free_keys()  # conf/config.yaml's exclude_keys
DERIVED = "${herd_diffusion_checkpoint:${diffusion.name}}"  # what +experiment=diffusion diffusion=<the network> writes
AWKWARD = [  # every kind of value an override may hold
    "+experiment=herd",
    "qnet.kwargs.widths=[8,8,8]",
    "policy.checkpoints.diffusion=runs/diffusion/experiment-diffusion",
    "trainer.init_qnet='runs/sam/+experiment=sam,env=small_empty'",
    "seed=-1",
    "trainer.lr=1e-4",
    "run.progress_bar=true",
    "name='two words'",
    "x.a__b=_c_",
    "~trainer.warmup",
    "eval.layouts={a:1}",
]


def test_typed_and_canonical_spellings_name_the_same_folder():
    typed = ["trainer.lr=1e-4", "+experiment=herd", "run.progress_bar=true", "env.physics.dt=0.0020"]
    canonical = ["+experiment=herd", "env.physics.dt=0.002", "run.progress_bar=True", "trainer.lr=0.0001"]
    assert run_name(typed) == run_name(canonical)
    assert run_key(typed) == "env.physics.dt-0.002__experiment-herd__run.progress_bar-True__trainer.lr-0.0001"


def test_a_name_passes_back_unquoted_as_one_string_value_and_stays_one_folder_level():
    name = run_name(AWKWARD)
    assert not set(name) & set("=,+'\"[]{}: /$~")
    (override,) = OverridesParser.create().parse_overrides([f"trainer.init_qnet=runs/herd/{name}"])
    assert override.value() == f"runs/herd/{name}"  # one plain string: no sweep, list, dict or interpolation
    (nested,) = OverridesParser.create().parse_overrides(
        [f"x=runs/a/{run_name([f'trainer.init_qnet=runs/herd/{name}'])}"]
    )
    assert isinstance(nested.value(), str)


def test_different_overrides_never_share_a_name():
    pairs = [
        (["a=b__c-d"], ["a=b", "c=d"]),  # a value with the separators in it
        (["a=x_"], ["a=x", "_b=y"]),
        (["a=1"], ["a='1'"]),
        (["a.b=c"], ["a=b.c"]),
        (["a=b-c"], ["a-b=c"]),
    ]
    for one, other in pairs:
        assert run_name(one) != run_name(other), (one, other)
    names = {run_name([item]) for item in AWKWARD}
    assert len(names) == len(AWKWARD)


def test_excluded_keys_are_left_out_and_the_prefix_does_not_change_the_name():
    name = run_name(["seed=1", "run.threads=1", "policy.checkpoints.diffusion=runs/diffusion/x"], ["run.threads"])
    assert name == "policy.checkpoints.diffusion-runs%2Fdiffusion%2Fx__seed-1"
    assert run_name(["+trainer.lr=1"]) == run_name(["++trainer.lr=1"]) == run_name(["trainer.lr=1"])  # one config


def test_a_long_name_is_abbreviated_readably_with_a_hash_of_the_whole():
    base = [f"trainer.option_{i}=experiments/some/long/path/{i}" for i in range(8)]
    long, other = run_name(base), run_name([*base[:-1], "trainer.option_7=experiments/some/long/path/8"])
    assert len(long.encode()) <= SHORT_NAME and len(other.encode()) <= SHORT_NAME
    assert long != other and long.rsplit("-", 1)[0] == other.rsplit("-", 1)[0]  # told apart by the hash
    assert run_name(base) == long  # deterministic


FINE_TUNE = [  # the kind of command whose folder name was 200 escaped characters
    "+experiment=herd",
    "env=small_empty",
    "trainer.init_qnet=runs/sam/experiment-sam__env-small_empty__seed-0/checkpoints/best",
    "policy.checkpoints.diffusion=runs/diffusion/experiment-diffusion/checkpoints/best",
    "trainer.eps_init=0.1",
    "seed=0",
]


def test_a_fine_tunes_name_is_short_and_starts_with_the_experiment_env_and_seed():
    name = run_name(FINE_TUNE, EXCLUDED)
    assert len(name) <= SHORT_NAME and name.startswith("experiment-herd__env-small_empty__seed-0")
    assert name.endswith("-" + run_hash(FINE_TUNE, EXCLUDED))
    assert run_key(FINE_TUNE, EXCLUDED) != name  # the full key is kept in the folder (run.json)


def test_the_name_holds_what_changes_the_result_and_nothing_else():
    base = ["+experiment=sam", "env=small_empty"]
    assert run_name([*base, "trainer.total_steps=5000"], EXCLUDED) == run_name(base, EXCLUDED)  # extendable
    for free in ("run.progress_bar=false", "run.log_every=7", "run.max_wall_minutes=3", "logger=none"):
        assert run_name([*base, free], EXCLUDED) == run_name(base, EXCLUDED), free
    # 1 and 2 torch threads train bit-wise different networks (experiments/determinism)
    assert run_name([*base, "run.threads=2"], EXCLUDED) != run_name([*base, "run.threads=1"], EXCLUDED)
    assert run_name([*base, "run.threads=2"], EXCLUDED) != run_name(base, EXCLUDED)


def test_run_name_names_the_folder_and_stays_out_of_the_key():
    assert run_name(["+experiment=sam", "run.name=first_try"], EXCLUDED) == "first_try"
    assert run_key(["+experiment=sam", "run.name=first_try"], EXCLUDED) == run_key(["+experiment=sam"], EXCLUDED)


def test_the_old_spelling_is_what_runs_were_named_before():
    typed = ["trainer.lr=1e-4", "+experiment=herd", "run.progress_bar=true", "env.physics.dt=0.0020"]
    assert legacy_run_name(typed) == "+experiment=herd,env.physics.dt=0.002,run.progress_bar=True,trainer.lr=0.0001"
    assert legacy_run_name(["seed=1", "p=runs/x"]) == "p=runs%2Fx,seed=1"


def test_an_existing_old_style_folder_is_kept_so_its_run_resumes(tmp_path):
    overrides, excluded = ["+experiment=sam", "seed=0", "run.threads=1"], ["run.threads"]
    new, old = "experiment-sam__seed-0", "+experiment=sam,seed=0"
    assert run_folder(tmp_path, overrides, excluded) == new  # nothing there: the current name
    _run(tmp_path / old, overrides)
    assert run_folder(tmp_path, overrides, excluded) == old  # only the old folder: resumed there
    (tmp_path / new).mkdir()
    assert run_folder(tmp_path, overrides, excluded) == new  # both: the current one wins


def test_a_folder_named_with_its_total_steps_is_found_and_trained_on(tmp_path):
    """Folders named before total_steps left the name: the one that got furthest takes the longer run."""
    base = ["+experiment=sam", "env=small_empty"]
    _run(
        tmp_path / "env-small_empty__experiment-sam__trainer.total_steps-1000",
        [*base, "trainer.total_steps=1000"],
        1000,
    )
    _run(
        tmp_path / "env-small_empty__experiment-sam__trainer.total_steps-3000",
        [*base, "trainer.total_steps=3000"],
        3000,
    )
    _run(tmp_path / "env-small_empty__experiment-sam__seed-1", [*base, "seed=1"], 4000)  # another run
    _run(tmp_path / "mine", [*base, "run.name=mine"], 5000)  # a named run is found by its name only
    longer = [*base, "trainer.total_steps=6000"]
    assert run_folder(tmp_path, longer, EXCLUDED) == "env-small_empty__experiment-sam__trainer.total_steps-3000"
    assert run_folder(tmp_path, [*base, "run.threads=1"], EXCLUDED) == "env-small_empty__experiment-sam__run.threads-1"


def test_a_folder_holding_another_run_is_refused(tmp_path):
    folder = tmp_path / "first_try"
    assert check_run_record(folder, ["+experiment=sam", "run.name=first_try"], EXCLUDED) is None  # claimed
    record = json.loads((folder / "run.json").read_text())
    assert record["hash"] == run_hash(["+experiment=sam"], EXCLUDED) and record["overrides"][1] == "run.name=first_try"
    again = ["+experiment=sam", "run.name=first_try", "trainer.total_steps=9", "run.threads=3"]
    assert check_run_record(folder, again[:3], EXCLUDED) is None  # the same run, given more steps
    refused = check_run_record(folder, again, EXCLUDED)  # another thread count: another run
    assert refused and "holds another run (+experiment=sam run.name=first_try)" in refused
    assert "another run.name" in refused and "this one has run.threads=3;" in refused  # not total_steps


def _run(folder, overrides, step=5):
    """A run folder as herd.train leaves it: .hydra/overrides.yaml and one checkpoint."""
    (folder / ".hydra").mkdir(parents=True)
    (folder / ".hydra" / "overrides.yaml").write_text("".join(f"- {o}\n" for o in overrides))
    ckpt = folder / "checkpoints" / f"step_{step:08d}"
    ckpt.mkdir(parents=True)
    torch.save({"counters": {"frames": step}}, ckpt / "state.pt")
    (ckpt / "config.json").write_text(json.dumps({}))
    return ckpt


def test_an_old_style_path_finds_the_run_under_its_current_name(tmp_path):
    overrides = ["+experiment=diffusion", "diffusion=paper", "run.threads=1"]
    runs = tmp_path / "runs" / "diffusion"
    ckpt = _run(runs / "diffusion-paper__experiment-diffusion", overrides)
    _run(runs / "experiment-diffusion", ["+experiment=diffusion"])  # another run beside it
    old = runs / "+experiment=diffusion,diffusion=paper"
    assert renamed_run(old / "checkpoints", ["run.threads"]) == ckpt.parent
    assert resolve_checkpoint(old) == ckpt  # what a config written before the rename names still loads
    assert renamed_run(runs / "+experiment=sam", ["run.threads"]) is None


def test_the_default_diffusion_checkpoint_follows_the_network(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert experiment_default("diffusion", "diffusion") == "lite"
    assert diffusion_checkpoint("lite") == "runs/diffusion/experiment-diffusion/checkpoints/best"
    assert diffusion_checkpoint("paper") == "runs/diffusion/diffusion-paper__experiment-diffusion/checkpoints/best"
    _run(
        tmp_path / "runs" / "diffusion" / "+experiment=diffusion,diffusion=paper",
        ["+experiment=diffusion", "diffusion=paper"],
    )
    assert diffusion_checkpoint("paper") == "runs/diffusion/+experiment=diffusion,diffusion=paper/checkpoints/best"


def _compose(*overrides: str):
    import herd.training  # noqa: F401 - registers the resolvers, as importing any trainer does

    with initialize_config_dir(version_base="1.3", config_dir=CONF):
        return compose("config", overrides=list(overrides))


@pytest.mark.parametrize("network", ["lite", "paper"])
def test_herds_diffusion_checkpoint_can_follow_the_chosen_network(network, tmp_path, monkeypatch):
    """The interpolation conf/experiment/herd.yaml's default is to hold (DERIVED), composed with `diffusion=`."""
    monkeypatch.chdir(tmp_path)
    cfg = _compose("+experiment=herd", f"diffusion={network}", f"policy.checkpoints.diffusion='{DERIVED}'")
    assert cfg.policy.checkpoints.diffusion == diffusion_checkpoint(network)


def test_herds_default_diffusion_checkpoint_is_the_paper_run_with_the_paper_network(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    cfg = _compose("+experiment=herd", "diffusion=paper")
    assert cfg.policy.checkpoints.diffusion == diffusion_checkpoint("paper")
