"""Fixtures shared by every test folder."""

import pytest


@pytest.fixture(scope="module")
def one_torch_thread():
    """Torch on one thread for a module, then as before: these small convolutions run fastest so,
    and two threads per process on shared cores slow them by an order of magnitude."""
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)
