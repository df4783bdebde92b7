"""The one place the compiled kernels' numba options are set.

`kernel` compiles a function with numba in nopython mode, cached on disk: the first
process that calls a kernel compiles it (all of them: about 10 s on the project's
machine) and writes the machine code next to the module, in its __pycache__ (where that
is not writable, in numba's user cache, ~/.cache/numba, or wherever NUMBA_CACHE_DIR
points); every later process loads it (all of them: about 0.3 s, most of it numba's own
start).  error_model="numpy": a division by zero gives inf or nan as numpy does, no
exception.  No fastmath: the kernels keep IEEE arithmetic in the order written, so a run
is reproducible and the kernels reproduce the numpy formulas they replaced to ~1e-15.

numba invalidates a cached function when its own source file changes, but a kernel
carries the kernels it calls from other files compiled into it: the cache key here also
holds a digest of every file in KERNEL_SOURCES, so editing any of them recompiles
every kernel (a module with kernels that call these adds itself to KERNEL_SOURCES).
"""

from __future__ import annotations

import hashlib
import importlib.util
from pathlib import Path

from numba import njit
from numba.core.caching import FunctionCache

# package -> its modules that define kernels
KERNEL_SOURCES = {
    "ship_plant": ("jit.py", "kinematics.py", "dynamics.py", "integration.py"),
    "ship_disturbance": ("waves.py", "morison.py", "wind.py"),
}


def sources_digest(files: list[Path]) -> str:
    """SHA-256 over the names and contents of the files that exist."""
    digest = hashlib.sha256()
    for path in files:
        if path.is_file():
            digest.update(path.name.encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


def kernel_source_files() -> list[Path]:
    """The files of KERNEL_SOURCES, located without importing their packages."""
    files = []
    for package, names in KERNEL_SOURCES.items():
        spec = importlib.util.find_spec(package)
        if spec is not None and spec.origin is not None:
            files += [Path(spec.origin).parent / name for name in names]
    return files


SOURCES_DIGEST = sources_digest(kernel_source_files())

# every kernel of this process (kernel() and ship_controller.jit.kernel add theirs), for cache_index_files
KERNELS: list = []


class KernelCache(FunctionCache):
    """numba's on-disk function cache, its index key extended by SOURCES_DIGEST."""

    def _index_key(self, sig, codegen):
        return (*super()._index_key(sig, codegen), SOURCES_DIGEST)


def kernel(function):
    """njit(cache=True, error_model="numpy"), with the cache of KernelCache."""
    dispatcher = njit(error_model="numpy")(function)
    dispatcher._cache = KernelCache(dispatcher.py_func)  # what Dispatcher.enable_caching does
    KERNELS.append(dispatcher)
    return dispatcher


def cache_index_files() -> list[str]:
    """The on-disk cache index of each kernel this process compiled or loaded (numba's file
    that lists a function's cached machine code): where they all exist, a node process built
    the same way loads its kernels instead of compiling them (ship_bringup.validate)."""
    return sorted({d._cache._cache_file._index_path for d in KERNELS if d.signatures})


def prepare_numba() -> None:
    """Do now what numba does before a process's first kernel, compiled or loaded: fill its
    CPU target's typing and lowering registries (importing most of numba.np and
    numba.cpython).  Measured: 0.25-0.35 s of CPU in each node process that loads kernels;
    the fork server (ship_bringup.forkserver) pays it once, 0.13-0.20 s, for all of them."""
    from numba.core.registry import cpu_target

    cpu_target.typing_context.refresh()
    cpu_target.target_context.refresh()
