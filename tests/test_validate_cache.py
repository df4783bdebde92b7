"""A remembered scenario check holds only while the kernels it compiled are in numba's cache.

The check (ship_bringup.validate) builds every node here before any node process starts,
which compiles their kernels into numba's on-disk cache; the node processes then load them.
A pass remembered from an earlier run but with the kernels' cache gone (a fresh clone in a
folder used before, another NUMBA_CACHE_DIR) used to skip the build: every node then
compiled at start, up to a minute on two cores, and the plant gave up on them after its
startup_timeout of 30 s (CI: the noble-versions run, "the graph did not connect").
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

from ship_bringup.scenario import load_scenario
from ship_bringup.validate import cache_key

CHECK = """
import sys
from ship_bringup.scenario import load_scenario
from ship_bringup.validate import validate
validate(load_scenario("paper_uncertain_compensated"), domain_id=int(sys.argv[1]),
         building=lambda: print("built"))
"""


def test_a_check_is_remembered_with_its_kernel_caches_and_redone_when_one_is_gone(tmp_path, domain_id):
    """Each check in a process of its own, as each `ship-sim run` is (a process that has a kernel
    in memory would not write its cache file again)."""
    env = dict(os.environ, XDG_CACHE_HOME=str(tmp_path / "xdg"))  # remembered checks of its own
    env.pop("SHIP_SIM_VALIDATE_CACHE", None)

    def check() -> bool:
        done = subprocess.run(
            [sys.executable, "-c", CHECK, str(domain_id)],
            env=env,
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert done.returncode == 0, done.stderr[-2000:]
        return "built" in done.stdout

    assert check()
    key = cache_key(load_scenario("paper_uncertain_compensated"), {}, ())
    entry = json.loads((tmp_path / "xdg" / "ship_sil" / "validated" / key).read_text())
    caches = [Path(f) for f in entry["kernel_caches"]]
    # numba's index files (*.nbi) of the kernels the plant, controller and disturbance use
    assert len(caches) >= 10 and all(f.suffix == ".nbi" and f.is_file() for f in caches), caches
    assert {"dynamics", "control_law", "morison"} <= {f.name.split(".")[0] for f in caches}

    assert not check()  # remembered: the nodes are not built again

    gone = caches[len(caches) // 2]
    kept = tmp_path / gone.name
    shutil.move(gone, kept)
    try:
        assert check()  # one kernel's cache gone: the nodes built again, that kernel compiled here
        assert gone.is_file()
        assert not check()
    finally:
        if not gone.exists():
            shutil.move(kept, gone)
