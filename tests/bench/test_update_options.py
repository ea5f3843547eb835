"""herd.bench.update_options: every option timed in turns, each against float32; bad options refused."""

import json

import pytest
import torch

from herd.bench.update_options import OPTIONS, bench, build, main


def test_every_option_is_timed_and_float32_is_the_reference():
    rec = bench(batch_size=4, rounds=2, block=1)
    assert set(rec["update_ms"]) == set(OPTIONS) and rec["updates_each"] == 1
    assert rec["over_float32"]["float32"] == 1.0
    assert all(ms > 0 for ms in rec["update_ms"].values())


def test_each_option_builds_what_it_names_from_the_same_weights():
    nets = {name: build(name, "lite", 0, False) for name in OPTIONS}
    for name, (bf16, channels_last) in OPTIONS.items():
        dqn = nets[name]
        net = dqn.actor.module[0].module
        assert (dqn.amp_dtype == torch.bfloat16) == bf16 and net.channels_last == channels_last
        torch.testing.assert_close(net.stem_conv.weight, nets["float32"].actor.module[0].module.stem_conv.weight)


def test_unknown_option_and_too_few_rounds_are_refused():
    with pytest.raises(ValueError, match="unknown update options"):
        bench(["fp8"])
    with pytest.raises(ValueError, match="rounds >= 2"):
        bench(rounds=1)


def test_cli_prints_one_json_line(capsys):
    assert main(["--options", "bf16", "--batch-size", "2", "--rounds", "2", "--block", "1", "--json"]) == 0
    rec = json.loads(capsys.readouterr().out.strip())
    assert set(rec["update_ms"]) == {"float32", "bf16"} and "cpu" in rec
