"""The controller's kernels: ship_plant.jit's options, the cache key extended by the controller's sources.

`kernel` is ship_plant.jit.kernel (njit, error_model="numpy", cached on disk) with a cache
key that holds, besides ship_plant's digest of the plant's kernel sources, a digest of the
controller's own kernel modules (CONTROLLER_KERNEL_SOURCES): the controller's kernels call
the plant's (model forces, rotation, Euler angles) and each other's, and numba checks only
a function's own file.

The constraint kernels are generated per structure of constraint set (constraints.py writes
their source into generated_dir(), named by a hash of the structure and of KERNELS_DIGEST,
and imports it): a generated file is never rewritten, so its numba cache stays valid, and a
change of any kernel source (or of numba's or sympy's version) gives new names.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import os
from pathlib import Path

import numba
from numba import njit

from ship_plant.jit import KERNELS, SOURCES_DIGEST, KernelCache, sources_digest

HERE = Path(__file__).resolve().parent
CONTROLLER_KERNEL_SOURCES = (
    "jit.py",
    "constraints.py",
    "fundamental_equation.py",
    "uncertainty_control.py",
    "control_law.py",
)
CONTROLLER_DIGEST = sources_digest([HERE / name for name in CONTROLLER_KERNEL_SOURCES])
# what a generated constraint module depends on besides its constraint set (sympy's version read
# from its metadata: importing sympy costs 0.5 s, and a cached set needs none of it)
KERNELS_DIGEST = hashlib.sha256(
    f"{SOURCES_DIGEST} {CONTROLLER_DIGEST} numba {numba.__version__} "
    f"sympy {importlib.metadata.version('sympy')}".encode()
).hexdigest()


class ControllerKernelCache(KernelCache):
    """KernelCache (plant sources) with the controller's sources in the index key too."""

    def _index_key(self, sig, codegen):
        return (*super()._index_key(sig, codegen), CONTROLLER_DIGEST)


def kernel(function):
    """njit(cache=True, error_model="numpy") with ControllerKernelCache (ship_plant.jit.kernel's options)."""
    dispatcher = njit(error_model="numpy")(function)
    dispatcher._cache = ControllerKernelCache(dispatcher.py_func)
    KERNELS.append(dispatcher)
    return dispatcher


def generated_dir() -> Path:
    """Where generated constraint kernels are written: $SHIP_KERNEL_DIR, else a folder of the
    numba cache ($NUMBA_CACHE_DIR/ship_controller), else $XDG_CACHE_HOME (~/.cache)/ship_sil/constraints."""
    if os.environ.get("SHIP_KERNEL_DIR"):
        return Path(os.environ["SHIP_KERNEL_DIR"])
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"]) / "ship_controller"
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "ship_sil" / "constraints"
