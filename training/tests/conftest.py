import pytest
import torch


@pytest.fixture(autouse=True)
def _deterministic_torch():
    """Every test runs torch deterministically: one intra-op thread (the CI machine's two cores are
    shared, and a fixed count keeps reductions in one order), deterministic kernels and seed 0.
    Results can still differ between CPUs (torch picks AVX2/AVX-512 kernels at run time), so tests
    on trained numbers assert properties with room, not a number measured once."""
    n = torch.get_num_threads()
    was_deterministic = torch.are_deterministic_algorithms_enabled()
    torch.set_num_threads(1)
    torch.use_deterministic_algorithms(True)
    torch.manual_seed(0)
    yield
    torch.set_num_threads(n)
    torch.use_deterministic_algorithms(was_deterministic)
