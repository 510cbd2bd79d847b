"""Virtual environments holding one generation of the Robotarium's simulator each, for tests.

The 1.x and 2.1.0 sources are archives in ../shared/vendor/robotarium (PUSHPULL_RPS_VENDOR
elsewhere); the 2020 code is the PyPI release 0.0.0. Each environment holds the simulator and
its dependencies at the versions the Robotarium's servers run, nothing of pushpull, and is
kept under .venv/rps-envs (PUSHPULL_RPS_CACHE elsewhere) in a folder named by the hash of
what went into it, so that later runs reuse it.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
VENDOR = Path(os.environ.get("PUSHPULL_RPS_VENDOR", ROOT.parent / "shared/vendor/robotarium"))
CACHE = Path(os.environ.get("PUSHPULL_RPS_CACHE", ROOT / ".venv/rps-envs"))
# The Robotarium's servers (libraries.txt of the 2.1.0 repository); rps needs no more.
PINS = ["numpy==2.2.6", "matplotlib==3.10.8", "cvxopt==1.3.2"]
GENERATIONS = {
    "0.0.0": "robotarium-python-simulator==0.0.0",  # PyPI: the 2020 code
    "1.x": "robotarium_python_simulator-1.x-*.tar.gz",
    "2.1.0": "robotarium_python_simulator-2.1.0-*.tar.gz",
}


def _source(generation: str) -> tuple[str, bytes]:
    """What pip installs for `generation` and the bytes that identify it (skips if absent)."""
    spec = GENERATIONS[generation]
    if "*" not in spec:
        return spec, spec.encode()
    found = sorted(VENDOR.glob(spec))
    if not found:
        pytest.skip(f"no {spec} in {VENDOR} (the Robotarium simulator archives are not here)")
    return str(found[-1]), found[-1].read_bytes()


def simulator_python(generation: str) -> Path:
    """The python of a cached environment holding only `generation` of rps and its needs."""
    target, ident = _source(generation)
    key = hashlib.sha256(ident + "\n".join([*PINS, sys.version]).encode()).hexdigest()[:16]
    home = CACHE / f"{generation}-{key}"
    python = home / "bin" / "python"
    if (home / "ready").is_file():
        return python
    CACHE.mkdir(parents=True, exist_ok=True)
    build = Path(tempfile.mkdtemp(prefix=f"{generation}-", dir=CACHE))
    try:
        subprocess.run([sys.executable, "-m", "venv", str(build)], check=True)
        env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
        pip = subprocess.run(
            [str(build / "bin" / "python"), "-m", "pip", "install", "-q", *PINS, target],
            capture_output=True,
            text=True,
            env=env,
        )
        if pip.returncode != 0:
            pytest.fail(f"installing rps {generation} failed:\n{pip.stderr[-3000:]}")
        (build / "ready").write_text(target + "\n")
        try:
            build.rename(home)  # another test process may have made it meanwhile
        except OSError:
            if not (home / "ready").is_file():
                raise
    finally:
        shutil.rmtree(build, ignore_errors=True)
    return python


def rps_path(python: Path) -> Path:
    """A folder holding only the environment's `rps` package, to put on PYTHONPATH."""
    site = subprocess.run(
        [
            str(python),
            "-c",
            "import rps, os; print(os.path.dirname(os.path.dirname(rps.__file__)))",
        ],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    only = python.parent.parent / "rps-only"
    if not (only / "rps").exists():
        only.mkdir(exist_ok=True)
        (only / "rps").symlink_to(Path(site) / "rps")
    return only


def clean_env(**extra: str) -> dict[str, str]:
    """This process's environment without its Python settings, plus `extra`."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    return {**env, "MPLBACKEND": "Agg", **extra}
