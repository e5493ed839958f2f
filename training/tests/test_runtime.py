import subprocess
import sys
import textwrap

# A child process, since the settings are the process's: the ``cpu`` model with RGB (random weights),
# ten forward passes after five, and the page faults per pass.
_CHILD = textwrap.dedent(
    """
    import resource, sys
    import torch
    from taxpolicy.config import get_config
    from taxpolicy.model import build_model
    from taxpolicy.runtime import retain_freed_memory
    if sys.argv[1] == "retain":
        assert retain_freed_memory()
    elif sys.argv[1] == "default":
        # glibc's own starting thresholds (128 KiB), pinned: left alone, glibc raises them after
        # the first large free, and whether a heap then keeps the blocks varies from run to run.
        assert retain_freed_memory(128 << 10, 128 << 10)
    torch.set_num_threads(1)
    torch.manual_seed(0)
    cfg = get_config("cpu").model
    cfg.use_rgb, cfg.n_phases = True, 2
    model = build_model(cfg).eval()
    clouds = [torch.rand(1, 256, 3) for _ in range(2)] + [torch.tensor([[1.0, 0.0]])]
    clouds += [torch.rand(1, 256, 7) for _ in range(2)]
    with torch.inference_mode():
        for i in range(15):
            if i == 5:
                start = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
            model(*clouds)
    print((resource.getrusage(resource.RUSAGE_SELF).ru_minflt - start) / 10)
    """
)


def _faults_per_pass(mode: str) -> float:
    out = subprocess.run([sys.executable, "-c", _CHILD, mode], capture_output=True, text=True, check=True)
    return float(out.stdout.strip())


def test_retained_memory_is_not_faulted_back_in():
    """glibc's thresholds hand a forward pass's freed intermediates back to the kernel and fault them
    in again on the next pass; with the thresholds raised they stay mapped. Left at glibc's
    adaptive defaults this child faulted 588-1036 times per pass on an Intel Xeon, but on an AMD
    EPYC 995 in most runs and 0.0-0.1 in others, so the default case pins glibc's starting 128 KiB
    thresholds: 5962-6094 faults per pass in six runs under pytest on the AMD, retained 3.1-16 in
    every run. The bounds leave 20x below the fewest pinned faults (300) and 3x above the most
    retained ones (50)."""
    assert _faults_per_pass("retain") < 50 < 300 < _faults_per_pass("default")
