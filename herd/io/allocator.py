"""Keep freed memory in the process (glibc's malloc), so a training step does not page-fault its tensors in.

Why: glibc serves an allocation above its mmap threshold (128 KiB at start, raised as such blocks are
freed) with a fresh mmap and returns it to the kernel on free, and trims the heap's top above 128 KiB. A
Double DQN update allocates and frees dozens of 0.3 to 4.7 MB activations, so every one came back as
new pages: on the 2-core AVX-512 VM of experiments/speed, about 3,400 to 3,900 minor page faults per lite
update at batch 32, and 1 to 53 with this setting (faults.sh); with it the bf16 + channels-last update
measured 0.65x commit c9ed12a's float32 one (against_retain.sh), 0.77x to 0.79x before it. The numbers
computed do not change, only where the bytes live. The cost: the process keeps its peak heap instead of
giving freed blocks back to the kernel.
`run.retain_freed_memory=false` (or `--no-retain-freed-memory` on the benchmarks) keeps glibc's behaviour.
"""

from __future__ import annotations

import argparse
import ctypes
import ctypes.util
import sys

# mallopt parameters (glibc's malloc.h)
M_TRIM_THRESHOLD = -1
M_MMAP_THRESHOLD = -3
MMAP_THRESHOLD = 32 << 20  # glibc's largest allowed on 64-bit: blocks up to 32 MiB come from the heap
TRIM_THRESHOLD = 1 << 30  # trim the heap's top only once 1 GiB of it is free


def retain_freed_memory(enabled: bool = True) -> bool:
    """Raise glibc's mmap and trim thresholds for this process; True if they were set.

    False (and nothing changed) where the C library is not glibc (macOS, Windows, musl) or `enabled` is
    False. Call it early in a process: it governs the blocks allocated after it.
    """
    if not enabled or not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):  # no C library to load, or one without mallopt (musl)
        return False
    mallopt.argtypes, mallopt.restype = (ctypes.c_int, ctypes.c_int), ctypes.c_int
    return bool(mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD)) and bool(mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD))


def minor_faults() -> int:
    """This process's minor page faults so far (pages the kernel mapped in); 0 where unknown (Windows)."""
    try:
        import resource
    except ImportError:
        return 0
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt


def add_retain_memory_option(parser: argparse.ArgumentParser) -> None:
    """`--no-retain-freed-memory`: a benchmark's process keeps glibc's own thresholds (the default retains)."""
    parser.add_argument(
        "--no-retain-freed-memory",
        dest="retain_freed_memory",
        action="store_false",
        help="keep glibc's malloc thresholds (default: freed blocks stay in the process, herd.io.allocator)",
    )
