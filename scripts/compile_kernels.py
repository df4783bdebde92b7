"""Compile (or load from the on-disk cache) every numba kernel the nodes use, once.

`make venv` runs it after installing, so the first `make run` or test does not pay the
compilation (about 10 s on the project's 2-core machine); see ship_bringup.kernels.
"""

from __future__ import annotations

import time

from ship_bringup.kernels import warm_kernels


def main() -> None:
    start = time.monotonic()
    warm_kernels()
    print(f"kernels compiled or loaded in {time.monotonic() - start:.1f} s")


if __name__ == "__main__":
    main()
