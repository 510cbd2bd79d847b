"""The reading layer: special files, size and depth limits, bounded messages, no disclosure."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from pushpull.cli.main import main
from pushpull.errors import MESSAGE_LIMIT, Problem, SpecError
from pushpull.spec.reading import read_bytes
from pushpull.spec.yamlio import MAX_DEPTH, load_text

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture
def project(tmp_path: Path) -> Path:
    for d in ("missions", "assemblages", "scenarios"):
        shutil.copytree(ROOT / d, tmp_path / d)
    return tmp_path


def _validate(capsys, kind: str, path: Path) -> tuple[int, str]:
    code = main([kind, "validate", str(path)])
    return code, capsys.readouterr().err


def test_a_fifo_is_refused_not_waited_on(tmp_path, capsys):
    fifo = tmp_path / "mission.yaml"
    os.mkfifo(fifo)
    code, err = _validate(capsys, "mission", fifo)
    assert code == 2 and "named pipe (FIFO), not a regular file" in err


def test_a_device_is_refused_not_read(capsys):
    code, err = _validate(capsys, "mission", Path("/dev/zero"))
    assert code == 2 and "character device" in err


def test_special_files_in_an_assemblages_folder_are_located(project, capsys):
    os.mkfifo(project / "assemblages/pipe.yaml")
    (project / "assemblages/loop.yaml").symlink_to("loop.yaml")
    code, err = _validate(capsys, "scenario", project / "scenarios/default.yaml")
    assert code == 2 and "Traceback" not in err
    assert "pipe.yaml:0:0: error: is a named pipe" in err
    assert "loop.yaml:0:0: error: a symbolic link that loops" in err


def test_a_file_over_the_size_limit_is_refused_before_reading(tmp_path):
    big = tmp_path / "big.yaml"
    big.write_bytes(b"#" * 2000)
    with pytest.raises(SpecError, match=r"the file is 2\.0 kB; a mission file is at most 1\.0 kB"):
        read_bytes(big, limit=1000, what="mission file")


def test_nesting_past_the_depth_limit_is_an_error_not_a_recursion_error():
    deep = "a:\n" + "".join("  " * i + "- b:\n" for i in range(1, 500))
    with pytest.raises(SpecError, match="nests too deeply"):
        load_text(deep, "deep.yaml")
    ok = "a:\n" + "".join("  " * i + "- b:\n" for i in range(1, MAX_DEPTH // 2))
    load_text(ok, "ok.yaml")


def test_a_long_key_is_reported_as_such():
    for text in ("k" * 1_000_000 + ": 1\n", "a: 1\n" + "k" * 2000 + ": 2\n", "k" * 300 + ": 1\n"):
        with pytest.raises(SpecError) as err:
            load_text(text, "f.yaml")
        [p] = err.value.problems
        assert "key" in p.message and "characters" in p.message and len(p.message) < 200


def test_integers_are_bounded():
    for text in ("seed: " + "9" * 5000, "seed: 0x" + "f" * 40, "seed: 99999999999999999999"):
        with pytest.raises(SpecError, match="an integer too large"):
            load_text(text, "f.yaml")
    assert load_text("seed: 9223372036854775807", "f.yaml").data == {"seed": 2**63 - 1}


def test_messages_are_bounded_whatever_they_quote(project, capsys):
    name = "x" * 50_000
    asm = project / "assemblages/go_to_goal.yaml"
    asm.write_text(asm.read_text().replace("behavior: Wander", f"behavior: {name}", 1))
    code, err = _validate(capsys, "scenario", project / "scenarios/default.yaml")
    assert code == 2 and "characters ...]" in err
    assert all(len(line) < MESSAGE_LIMIT + 400 for line in err.splitlines())
    assert len(Problem("f", 1, 1, "m" * 10**6).message) == MESSAGE_LIMIT


def test_a_foreign_file_is_refused_without_quoting_it(project, capsys):
    secret = project / "shadow"
    secret.write_text("root:$6$s3cr3tHash:19000:0:99999:7:::\nsvc: hunter2\n")
    scenario = project / "scenarios/default.yaml"
    text = scenario.read_text().replace("../missions/mark.yaml", str(secret), 1)
    scenario.write_text(text)
    code, err = _validate(capsys, "scenario", scenario)
    assert code == 2 and "not a mission file" in err
    assert "s3cr3t" not in err and "hunter2" not in err and "19000" not in err


def test_yaml_errors_do_not_quote_the_file():
    with pytest.raises(SpecError) as err:
        load_text("a: *topsecretalias\n", "f.yaml")
    assert "topsecret" not in str(err.value)


def test_deep_json_in_a_run_folder_is_a_located_error(tmp_path, capsys):
    run = tmp_path / "run"
    run.mkdir()
    (run / "summary.json").write_text("[" * 100_000 + "]" * 100_000)
    (run / "trace.csv").write_text("step,agent,role,x,y,state\n")
    assert main(["trace", "plot", str(run), "-o", str(tmp_path / "f.png")]) == 2
    err = capsys.readouterr().err
    assert "summary.json:1:1: error: not JSON we can read: it nests too deeply" in err
