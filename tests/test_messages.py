"""Messages for a full disk and for animation names that say no format."""

from __future__ import annotations

import errno
import io
from pathlib import Path

import pytest

from pushpull.cli.main import main
from pushpull.errors import SpecError
from pushpull.experiment.runner import make_plan
from pushpull.experiment.spec import load_experiment
from pushpull.experiment.store import StoreError, TrialStore
from pushpull.experiment.trials import run_condition
from pushpull.outputs.files import write_atomic

ROOT = Path(__file__).resolve().parent.parent


class _Full(io.BytesIO):
    def write(self, data):
        raise OSError(errno.ENOSPC, "No space left on device")


def test_a_full_disk_names_the_file_and_keeps_the_old_one(tmp_path, monkeypatch):
    path = tmp_path / "summary.json"
    path.write_bytes(b"old")
    monkeypatch.setattr("pushpull.outputs.files.os.fdopen", lambda fd, mode: _Full())
    with pytest.raises(SpecError) as err:
        write_atomic(path, b"x" * 5000)
    [p] = err.value.problems
    assert p.file == str(path) and "No space left on device" in p.message
    assert "5,000 bytes" in p.message and "left as it was" in p.message
    assert path.read_bytes() == b"old" and list(tmp_path.iterdir()) == [path]


def test_a_full_disk_during_an_experiment_says_how_much_is_saved(tmp_path):
    f = ROOT / "experiments/sweep_wander.yaml"
    plan = make_plan(load_experiment(f), trials=2, steps=5)
    rows, _ = run_condition(plan.experiment, 0, [0, 1], plan.seeds[0], plan.steps)
    with TrialStore.open(tmp_path / "o", plan.manifest) as store:
        store.append(rows[:1])
        csv = tmp_path / "o/trials.csv"
        csv.unlink()
        csv.symlink_to("/dev/full")  # every write to it fails as on a full disk
        with pytest.raises(StoreError, match=r"trials\.csv: No space left on device; 1 trials"):
            store.append(rows[1:])


@pytest.mark.parametrize(
    ("name", "says"), [("movie", "has no suffix"), (".", "is a folder"), ("x.avi", "'.avi'")]
)
def test_an_animation_name_that_says_no_format_is_explained(tmp_path, capsys, name, says):
    mission = str(ROOT / "missions/mark.yaml")
    assert main(["mission", "run", mission, "--steps", "3", "--animate", name]) == 2
    err = capsys.readouterr().err
    assert says in err and "name a file ending in .gif, .mp4, .html" in err
