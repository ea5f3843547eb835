"""herd.io.allocator: with freed memory retained, a Double DQN update stops page-faulting its activations."""

import json
import mmap
import subprocess
import sys

import pytest

from herd.io.allocator import minor_faults, retain_freed_memory

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's malloc thresholds")


def _faults_per_update(*flags: str) -> float:
    """herd.bench.dqn in a fresh process (the setting is process-wide): its minor faults per update."""
    cmd = [sys.executable, "-m", "herd.bench.dqn", "--batch-size", "32", "--iters", "6", "--warmup", "3"]
    out = subprocess.run([*cmd, "--act-iters", "1", "--threads", "1", "--json", *flags], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])["minor_faults_per_update"]


def test_a_retained_update_maps_almost_no_new_pages():
    default, retained = _faults_per_update("--no-retain-freed-memory"), _faults_per_update()
    # glibc's own thresholds: thousands of faults per update here (a fresh mmap per large activation)
    assert default > 500, default
    assert retained < default / 10, (retained, default)


def test_disabled_changes_nothing_and_new_pages_are_counted():
    assert retain_freed_memory(False) is False
    block = mmap.mmap(-1, 8 << 20)  # fresh anonymous pages: the kernel maps each on its first write
    before = minor_faults()
    for offset in range(0, len(block), 4096):
        block[offset] = 1
    assert minor_faults() - before >= 1000
    block.close()
