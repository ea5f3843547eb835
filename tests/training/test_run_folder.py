"""Run folder names: one canonical spelling of the overrides, whichever way Hydra handed them over."""

from herd.training.run_folder import run_name


def test_typed_and_canonical_spellings_name_the_same_folder():
    typed = ["trainer.lr=1e-4", "+experiment=herd", "run.progress_bar=true", "env.physics.dt=0.0020"]
    canonical = ["+experiment=herd", "env.physics.dt=0.002", "run.progress_bar=True", "trainer.lr=0.0001"]
    assert run_name(typed) == run_name(canonical)
    assert run_name(typed) == "+experiment=herd,env.physics.dt=0.002,run.progress_bar=True,trainer.lr=0.0001"


def test_excluded_keys_are_left_out_and_paths_stay_one_folder_level():
    name = run_name(["seed=1", "run.threads=1", "policy.checkpoints.diffusion=runs/diffusion/x"], ["run.threads"])
    assert name == "policy.checkpoints.diffusion=runs%2Fdiffusion%2Fx,seed=1"
    assert "/" not in name


def test_a_long_name_is_cut_with_a_hash_of_the_whole():
    base = [f"trainer.option_{i}=experiments/some/long/path/{i}" for i in range(8)]
    long, other = run_name(base), run_name([*base[:-1], "trainer.option_7=experiments/some/long/path/8"])
    assert len(long.encode()) <= 200 and len(other.encode()) <= 200
    assert long != other and long[:150] == other[:150]  # same start, told apart by the hash
    assert run_name(base) == long  # deterministic
