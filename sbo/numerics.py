"""Portable numerical kernels: the same torch and MKL code paths on every x86-64 machine.

A surrogate fit repeats bit for bit on one machine (seeded, float64, fixed thread counts), but two
CPUs can pick different kernels for the same operation, and the last-bit differences grow over the
iterations of a run into a different run (docs/determinism.md). Two choices vary by CPU:

* **ATen's vector ISA** (``ATEN_CPU_CAPABILITY``): AVX-512 and AVX2 builds of SiLU, sigmoid and
  softplus round some elements differently (measured: SiLU of a (5, 1000) tensor). Pinned to
  ``avx2``, which every x86-64 CPU of the last decade has.
* **MKL's code branch** (``MKL_CBWR``): matrix products (``torch.nn.Linear``, ``baddbmm``) follow
  MKL's choice of branch for the CPU vendor and ISA. Pinned to ``COMPATIBLE``, the one branch MKL
  documents as giving the same results on Intel and non-Intel processors.

Both variables are read by the libraries at their first use (the first dispatched torch kernel,
the first MKL call), not at import, so :func:`pin_kernels` works after ``import torch`` but
must come before the first torch computation of the process. ``SBO_KERNELS=native`` skips it.
"""

from __future__ import annotations

import os
import platform
import sys
from collections.abc import MutableMapping
from typing import Any

__all__ = ["PORTABLE_ENV", "kernel_state", "pin_kernels"]

#: The environment :func:`pin_kernels` sets on x86-64 (MKL_CBWR everywhere).
PORTABLE_ENV: dict[str, str] = {"ATEN_CPU_CAPABILITY": "avx2", "MKL_CBWR": "COMPATIBLE"}


def _x86() -> bool:
    return platform.machine().lower() in ("x86_64", "amd64", "i686", "i386")


def pin_kernels(environ: MutableMapping[str, str] | None = None) -> bool:
    """Set :data:`PORTABLE_ENV` in ``environ`` (default ``os.environ``) unless ``SBO_KERNELS=native``.

    Overrides values already there: a run must not depend on what the shell exported. Child
    processes inherit the setting.

    Returns
    -------
    bool
        True if the portable kernels were requested, False for ``SBO_KERNELS=native``.
    """
    env = os.environ if environ is None else environ
    if env.get("SBO_KERNELS", "portable").lower() == "native":
        return False
    for name, value in PORTABLE_ENV.items():
        if name == "ATEN_CPU_CAPABILITY" and not _x86():
            continue
        env[name] = value
    return True


def kernel_state() -> dict[str, Any]:
    """The kernels this process uses (JSON-ready), for a result's provenance.

    ``cpu_capability`` is torch's effective vector ISA (None when torch is not imported, so this
    never imports it); ``portable`` is False when the effective state is not the pinned one, e.g.
    a torch computation ran before :func:`pin_kernels`.
    """
    torch = sys.modules.get("torch")
    capability = None
    if torch is not None:
        capability = str(torch.backends.cpu.get_cpu_capability())
    mode = os.environ.get("SBO_KERNELS", "portable").lower()
    portable = mode != "native" and os.environ.get("MKL_CBWR") == PORTABLE_ENV["MKL_CBWR"]
    if _x86() and capability is not None:
        portable = portable and capability == PORTABLE_ENV["ATEN_CPU_CAPABILITY"].upper()
    return {
        "kernels": mode,
        "cpu_capability": capability,
        "mkl_cbwr": os.environ.get("MKL_CBWR"),
        "portable": portable,
    }
