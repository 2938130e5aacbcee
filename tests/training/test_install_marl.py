"""Install check of the TorchRL / BenchMARL route (issue 11): torch stays 2.13.x, nothing CUDA."""

from __future__ import annotations

from importlib import metadata

import pytest


def test_torch_is_2_13_cpu():
    torch = pytest.importorskip("torch")
    assert torch.__version__.startswith("2.13."), (
        f"torch {torch.__version__} is installed; the project pins torch==2.13.0 (CPU). "
        "Install torch==2.13.0 first and BenchMARL with --no-deps (see the Makefile)."
    )
    assert torch.version.cuda is None, f"a CUDA build of torch is installed ({torch.version.cuda})"


def test_no_nvidia_or_torchvision_packages():
    names = {(d.metadata["Name"] or "").lower() for d in metadata.distributions()}
    nvidia = sorted(n for n in names if n.startswith(("nvidia-", "cuda-")) or n == "triton")
    assert not nvidia, f"CUDA packages were pulled in: {nvidia}"
    assert "torchvision" not in names, "torchvision was pulled in (BenchMARL needs --no-deps)"


def test_marl_stack_versions():
    for name, prefix in (("torchrl", "0.11."), ("tensordict", "0.11."), ("benchmarl", "1.5.")):
        version = metadata.version(name)
        assert version.startswith(prefix), f"{name} {version}; the benchmarl extra pins {prefix}x"
