"""CPU kernels pinned so that training and inference give the same bits on x86 CPUs.

PyTorch picks vectorised kernels for the CPU it runs on (``ATEN_CPU_CAPABILITY``:
default, AVX2, AVX-512), and MKL picks its own code path per instruction set; float
sums then round differently, and a policy trained on one machine differs in its last
bits from one trained on another (docs/reproducibility.md has the measurements).
Pinning both to their AVX2 paths makes the results depend only on the inputs on any
x86-64 CPU with AVX2 (Intel since 2013, AMD since 2015). The fully portable paths
(``default`` / ``COMPATIBLE``) also work on older CPUs but made training about twice
as slow here.
Both settings are read when torch and MKL first compute, so :func:`pin_cpu_kernels`
works after ``import torch`` as long as nothing has been computed yet; an explicit
setting in the environment wins.
"""

from __future__ import annotations

import os

PINNED = {"ATEN_CPU_CAPABILITY": "avx2", "MKL_CBWR": "AVX2"}


def pin_cpu_kernels() -> dict[str, str]:
    """Set the portable-kernel variables unless already set; return the settings in force."""
    for key, value in PINNED.items():
        os.environ.setdefault(key, value)
    return {key: os.environ[key] for key in PINNED}


def kernel_report() -> dict[str, str]:
    """The settings in force and the kernel level torch actually uses."""
    import torch

    return {**{key: os.environ.get(key, "") for key in PINNED},
            "torch_cpu_capability": torch.backends.cpu.get_cpu_capability(),
            "torch": torch.__version__}
