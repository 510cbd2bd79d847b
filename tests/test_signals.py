"""SIGTERM ends an experiment run as Ctrl-C does: rows kept and counted, no trace on stderr."""

from __future__ import annotations

import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _experiment(folder: Path) -> Path:
    for sub in ("missions", "assemblages", "scenarios"):
        shutil.copytree(ROOT / sub, folder / sub, dirs_exist_ok=True)
    f = folder / "e.yaml"
    f.write_text(
        "experiment: e\nscenario: scenarios/default.yaml\ntrials: 8\nsteps: 300\nfactors:\n"
        "  - name: marks\n    levels:\n"
        + "".join(f"      - {{label: {n}, set: {{team.mark.count: {n}}}}}\n" for n in (4, 6, 8))
    )
    return f


@pytest.mark.parametrize("when", ["while loading", "while running"])
def test_sigterm_ends_a_run_cleanly(tmp_path, when):
    f = _experiment(tmp_path)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "pushpull", "experiment", "run", str(f), "--out", str(out)]
    proc = subprocess.Popen(
        [*cmd, "--workers", "1", "-q"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    if when == "while running":
        deadline = time.monotonic() + 120
        csv = out / "trials.csv"
        while time.monotonic() < deadline and proc.poll() is None:
            if csv.is_file() and csv.read_text().count("\n") > 1:
                break
            time.sleep(0.05)
    else:
        time.sleep(0.5)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    # 130, or death by SIGINT (which a shell reports as 130 too) when it came mid-import
    assert proc.returncode in (130, -signal.SIGINT), err
    assert "Traceback" not in err and "Exception ignored" not in err, err
    assert "interrupted" in err
    if when == "while running":
        assert "trials are saved in" in err
