"""`experiment calibrate` end to end on a small experiment: search, resume, best file, verdict."""

from __future__ import annotations

import csv
import shutil
from pathlib import Path

import pytest

from pushpull.cli.main import main
from pushpull.experiment.calibrate import CalibrationError, calibrate
from pushpull.experiment.runner import make_plan
from pushpull.experiment.spec import load_experiment

ROOT = Path(__file__).resolve().parent.parent
PERSISTENCE = "assemblages.FollowShill.behaviors.Wander.params.persistence"


def _project(tmp: Path, calibration: str | None = None) -> Path:
    """The paper's 4-mark, no-obstacle cells with 1 shill (with and without the pusher), short."""
    for sub in ("missions", "assemblages", "scenarios"):
        shutil.copytree(ROOT / sub, tmp / sub, dirs_exist_ok=True)
    default = f"""calibration:
  train_seeds: [1]
  test_seeds: [2]
  evaluations: 3
  parameters:
    - name: persistence
      set: {PERSISTENCE}
      range: [1, 4]
      integer: true
      why: the paper gives the noise gain only
    - name: hold
      set: {PERSISTENCE.replace("persistence", "hold")}
      choices: [geometric, fixed]
      why: MissionLab holds a direction for persistence + 1 steps
"""
    calibration = default if calibration is None else calibration
    f = tmp / "mini.yaml"
    f.write_text(
        f"""experiment: mini
scenario: scenarios/default.yaml
trials: 2
steps: 40
seed: 5
set: {{team.mark.count: 4, obstacles: []}}
factors:
  - name: marks
    levels:
      - {{label: 4}}
  - name: obstacle
    levels:
      - {{label: none}}
  - name: team
    levels:
      - {{label: 1P1S, set: {{team.pusher.count: 1, team.shill.count: 1}}}}
      - {{label: 1S, set: {{team.pusher.count: 0, team.shill.count: 1}}}}
{calibration}"""
    )
    return f


def _history(folder: Path) -> list[dict]:
    return list(csv.DictReader((folder / "history.csv").open()))


@pytest.mark.parametrize("optimizer", ["optuna", "differential-evolution"])
def test_calibrate_searches_resumes_and_judges_on_held_out_seeds(tmp_path, optimizer):
    if optimizer == "optuna":
        pytest.importorskip("optuna")
    f = _project(tmp_path)
    out = tmp_path / "cal"
    first = calibrate(f, out, optimizer=optimizer, stream=None)
    assert first.ran == 3 and len(_history(out)) == 3
    rows = _history(out)
    assert set(rows[0]) >= {"evaluation", "persistence", "hold", "x2", "holm_cells"}
    assert all(1 <= int(r["persistence"]) <= 4 for r in rows)
    # The best settings are an experiment file that `experiment run` takes.
    best = load_experiment(first.best_file)
    assert best.spec.calibration is None and best.spec.trials == 2
    assert best.spec.set[PERSISTENCE] == first.best.params["persistence"]
    make_plan(best)
    # The verdict on the held-out seed, which the search never ran.
    assert first.test.seeds == [2] and (out / "test/seed-2/trials.csv").is_file()
    assert not (out / "evaluations/0000/seed-2").exists()
    assert first.report.is_file()
    # Resuming: nothing is run again; a larger budget runs only the new evaluations.
    again = calibrate(f, out, optimizer=optimizer, stream=None)
    assert again.ran == 0 and len(again.evaluations) == 3
    more = calibrate(f, out, optimizer=optimizer, evaluations=4, stream=None)
    assert more.ran == 1 and len(_history(out)) == 4


def test_an_evaluation_cut_off_is_finished_with_its_own_values(tmp_path):
    f = _project(tmp_path)
    out = tmp_path / "cal"
    calibrate(f, out, optimizer="differential-evolution", evaluations=2, stream=None)
    rows = _history(out)
    # Drop the last evaluation's record, as if the run had stopped before writing it.
    text = (out / "history.csv").read_text().splitlines()
    (out / "history.csv").write_text("\n".join(text[:-1]) + "\n")
    redo = calibrate(f, out, optimizer="differential-evolution", evaluations=2, stream=None)
    assert redo.ran == 1 and _history(out)[1] == {**rows[1], "seconds": _history(out)[1]["seconds"]}


def test_fix_holds_an_open_parameter(tmp_path):
    f = _project(tmp_path)
    out = tmp_path / "cal"
    calibrate(f, out, optimizer="differential-evolution", fixed={"hold": "fixed"}, stream=None)
    assert {r["hold"] for r in _history(out)} == {"fixed"}
    with pytest.raises(CalibrationError, match="no open parameter 'speed'"):
        calibrate(f, tmp_path / "other", fixed={"speed": "1"}, stream=None)
    with pytest.raises(CalibrationError, match="outside its range"):
        calibrate(f, tmp_path / "other", fixed={"persistence": "9"}, stream=None)
    for text in ("inf", "-inf"):  # a whole-number parameter: no integer to round to
        with pytest.raises(CalibrationError, match=f"persistence={text}: outside its range"):
            calibrate(f, tmp_path / "other", fixed={"persistence": text}, stream=None)


def test_another_calibration_in_the_folder_is_refused(tmp_path):
    f = _project(tmp_path)
    out = tmp_path / "cal"
    calibrate(f, out, optimizer="differential-evolution", evaluations=1, stream=None)
    with pytest.raises(CalibrationError, match="other trials"):
        calibrate(f, out, optimizer="differential-evolution", evaluations=1, trials=1, stream=None)


def test_bad_calibration_sections_are_located_errors(tmp_path, capsys):
    f = _project(
        tmp_path,
        f"""calibration:
  train_seeds: [1]
  test_seeds: [1]
  parameters:
    - name: shills
      set: team.shill.count
      range: [1, 3]
      why: the design
    - name: persistence
      set: {PERSISTENCE}
      range: [4, 1]
      why: backwards
    - name: both
      set: {PERSISTENCE}
      why: neither range nor choices
    - name: unbounded
      set: {PERSISTENCE.replace("persistence", "hold")}
      range: [1, .inf]
      integer: true
      why: no end
""",
    )
    assert main(["experiment", "calibrate", str(f), "--out", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err
    assert "mini.yaml:" in err
    assert "factor 'team' sets this" in err
    assert "low < high" in err
    assert "a range has finite ends" in err
    assert "give either range or choices" in err
    assert "seed 1 is also a training seed" in err
    assert not (tmp_path / "c").exists()


def test_an_experiment_without_open_parameters(tmp_path, capsys):
    f = _project(tmp_path, "")
    assert main(["experiment", "calibrate", str(f), "--out", str(tmp_path / "c")]) == 2
    assert "declares no open parameters" in capsys.readouterr().err


def test_a_range_that_breaks_a_condition_is_refused_before_the_search(tmp_path, capsys):
    f = _project(
        tmp_path,
        """calibration:
  train_seeds: [1]
  test_seeds: [2]
  parameters:
    - name: speed
      set: motion.speed
      range: [-1, 0.3]
      why: a bad range
""",
    )
    assert main(["experiment", "calibrate", str(f), "--out", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err
    assert "speed" in err and "greater than 0" in err
    assert not (tmp_path / "c").exists()


def test_calibrate_on_a_dask_cluster(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    f = _project(tmp_path)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        out = tmp_path / "cal"
        result = calibrate(
            f,
            out,
            optimizer="differential-evolution",
            evaluations=2,
            stream=None,
            scheduler=cluster.scheduler_address,
        )
    assert result.ran == 2 and result.test is not None
    local = calibrate(
        f, tmp_path / "local", optimizer="differential-evolution", evaluations=2, stream=None
    )
    # The same candidates score the same wherever their trials ran.
    assert [e.x2 for e in result.evaluations] == [e.x2 for e in local.evaluations]


def test_levels_narrow_the_search_not_the_verdict(tmp_path):
    f = _project(tmp_path)
    out = tmp_path / "cal"
    result = calibrate(
        f,
        out,
        optimizer="differential-evolution",
        evaluations=1,
        levels={"team": ["1S"]},
        stream=None,
    )
    rows = (out / "evaluations/0000/seed-1/trials.csv").read_text().splitlines()
    assert len(rows) == 1 + 2 and all(",1S," in r for r in rows[1:])
    assert len(result.test.cells) == 2  # both teams on the held-out seed
    with pytest.raises(CalibrationError, match="has the levels 1P1S, 1S"):
        calibrate(f, tmp_path / "x", levels={"team": ["2S"]}, stream=None)
