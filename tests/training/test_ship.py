"""herd.io.ship: a slimmed checkpoint evaluates as the full one did."""

import shutil
from pathlib import Path

import pytest
import torch

from herd.io.ship import SHIPPED_KEYS, main, slim
from herd.policies.registry import load_component

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ROOT / "experiments" / "tables_60k" / "runs" / "sam_small_columns_seed0" / "checkpoints" / "best"


def _full_checkpoint(tmp_path: Path) -> Path:
    """A copy of a shipped best folder, its state.pt given back everything a training checkpoint holds."""
    folder = tmp_path / "best"
    shutil.copytree(SHIPPED, folder)
    state = torch.load(folder / "state.pt", weights_only=True)
    state.update(optimizer={"state": {}, "param_groups": []}, rng={"torch": torch.get_rng_state()})
    torch.save(state, folder / "state.pt")
    return folder


def test_slim_keeps_what_evaluation_loads_and_drops_the_rest(tmp_path):
    folder = _full_checkpoint(tmp_path)
    want = load_component("qnet", folder).state_dict()
    before, after = slim(folder)
    assert after < before
    assert set(torch.load(folder / "state.pt", weights_only=True)) <= set(SHIPPED_KEYS)
    got = load_component("qnet", folder).state_dict()
    assert want.keys() == got.keys() and all(torch.equal(want[k], got[k]) for k in want)
    assert slim(folder)[1] == after  # slimming again changes nothing


def test_a_folder_without_a_checkpoint_is_one_clear_error(tmp_path, capsys):
    with pytest.raises(SystemExit):
        main([str(tmp_path)])
    assert "no state.pt" in capsys.readouterr().err
