"""The benchmarks' reference: the numpy formulas the compiled kernels replaced, read from git history.

They are not kept in the tree (one implementation of each formula lives in src/): the
benchmarks and the scripts that wrote the kernel tests' reference numbers
(src/*/test/reference_numbers.json) import them from the last commit that held them.

    baseline_numpy            the plant's and the environment's formulas (numpy, from commit 7d12d64)
    baseline_controller_numpy the controller's (numpy and sympy lambdify, from commit 5186ce1)

Both files were bench/ modules at REFERENCE_COMMIT; each imports the unchanged parts
(VesselParameters, the sympy derivation, ...) from src/, so they still run beside today's kernels.
"""

from __future__ import annotations

import importlib
import subprocess
import sys
import tempfile
from pathlib import Path
from types import ModuleType

ROOT = Path(__file__).resolve().parents[1]
REFERENCE_COMMIT = "23f00bd85da2e2173d0af7038a86898f33376ee7"  # the last commit with bench/baseline_*.py
BASELINES = ("baseline_numpy", "baseline_controller_numpy")
_FOLDER = Path(tempfile.mkdtemp(prefix="ship-sil-baselines-"))


def baseline(name: str) -> ModuleType:
    """The module bench/NAME.py as REFERENCE_COMMIT held it (SystemExit naming why if git cannot)."""
    if name not in BASELINES:
        raise ValueError(f"baseline {name!r}: one of {', '.join(BASELINES)}")
    if name in sys.modules:
        return sys.modules[name]
    path = _FOLDER / f"{name}.py"
    if not path.exists():
        try:
            source = subprocess.run(
                ["git", "show", f"{REFERENCE_COMMIT}:bench/{name}.py"],
                cwd=ROOT,
                capture_output=True,
                text=True,
                check=True,
                timeout=30,
            ).stdout
        except (OSError, subprocess.SubprocessError) as exc:
            raise SystemExit(
                f"bench: the numpy baseline {name} is read from git history (commit {REFERENCE_COMMIT[:7]}); "
                f"this checkout cannot show it ({exc}): use a full clone (git fetch --unshallow)"
            ) from exc
        path.write_text(source)
    if str(_FOLDER) not in sys.path:
        sys.path.insert(0, str(_FOLDER))
    return importlib.import_module(name)
