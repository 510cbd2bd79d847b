"""No command replaces a file silently: an existing output is refused before any work, with
the fix (another name, or --force); with --force it is replaced, whole."""

from __future__ import annotations

from pathlib import Path

import pytest

from pushpull.cli.main import main

ROOT = Path(__file__).resolve().parent.parent
MARK = str(ROOT / "missions/mark.yaml")
RUN = ["mission", "run", MARK, "--steps", "5", "--quiet", "--json"]


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("run") / "run"
    assert main([*RUN, "--out", str(out)]) == 0
    return out


def _refused(argv: list[str], old: Path, flag: str, capsys) -> None:
    """`argv` exits 2 naming `old` and the fix, leaves it as it was, and replaces it with
    --force."""
    capsys.readouterr()
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert f"{old}:0:0: error: exists; give another {flag}, or add --force" in err, err
    assert old.read_bytes() == b"earlier"
    assert main([*argv, "--force"]) == 0, capsys.readouterr().err
    assert old.read_bytes() != b"earlier"
    assert [p.name for p in old.parent.iterdir() if p.name.startswith(".")] == []


def _earlier(path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(b"earlier")
    return path


def test_mission_run_keeps_an_earlier_recording(tmp_path, capsys):
    old = _earlier(tmp_path / "run.mcap")
    _refused([*RUN, "--record", str(old)], old, "--record", capsys)


@pytest.mark.parametrize("suffix", [".html", ".gif"])
def test_mission_run_keeps_an_earlier_animation(tmp_path, capsys, suffix):
    old = _earlier(tmp_path / f"run{suffix}")
    _refused([*RUN, "--animate", str(old)], old, "--animate", capsys)


def test_a_refused_output_costs_no_run_and_leaves_the_other_outputs_alone(tmp_path, capsys):
    old = _earlier(tmp_path / "run.mcap")
    out = tmp_path / "folder"
    assert main([*RUN, "--record", str(old), "--out", str(out)]) == 2
    assert not out.exists() and "running" not in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv",
    [
        ["trace", "plot", "{run}", "-o", "{old}.png"],
        ["trace", "plot", "{run}", "--vectors", "0", "-o", "{old}.png"],
        ["trace", "animate", "{run}", "-o", "{old}.html"],
        ["trace", "compare", "{run}", "{run}", "-o", "{old}.png", "--json"],
    ],
    ids=["plot", "vectors", "animate", "compare"],
)
def test_trace_commands_keep_an_earlier_figure(tmp_path, capsys, run_folder, argv):
    argv = [a.format(run=run_folder, old=tmp_path / "fig") for a in argv]
    old = _earlier(Path(argv[argv.index("-o") + 1]))
    _refused(argv, old, "--output", capsys)


@pytest.mark.parametrize(
    ("kind", "file"), [("mission", MARK), ("scenario", str(ROOT / "scenarios/default.yaml"))]
)
def test_diagrams_keep_an_earlier_figure(tmp_path, capsys, kind, file):
    old = _earlier(tmp_path / "fsa.mmd")
    _refused([kind, "diagram", file, "-o", str(old)], old, "--out", capsys)


def test_robotarium_export_keeps_an_earlier_export(tmp_path, capsys):
    old = _earlier(tmp_path / "export" / "main.py")
    argv = ["robotarium", "export", "--scenario", str(ROOT / "scenarios/robotarium.yaml")]
    _refused([*argv, "-o", str(old.parent)], old, "--out", capsys)


def test_experiment_report_keeps_an_earlier_report(tmp_path, capsys):
    old = _earlier(tmp_path / "report" / "report.md")
    capsys.readouterr()
    # Refused before the results folder is even read.
    assert main(["experiment", "report", str(tmp_path / "none"), "-o", str(old.parent)]) == 2
    err = capsys.readouterr().err
    assert f"{old}:0:0: error: exists; give another --output, or add --force" in err
    assert old.read_bytes() == b"earlier"


def test_an_animation_is_written_beside_under_a_name_of_its_own(tmp_path, capsys):
    # A file that happens to bear the name a partial animation once had is left alone.
    mine = _earlier(tmp_path / ".run.partial.gif")
    out = tmp_path / "run.gif"
    assert main([*RUN, "--animate", str(out)]) == 0
    assert mine.read_bytes() == b"earlier" and out.read_bytes()[:6] == b"GIF89a"
    assert sorted(p.name for p in tmp_path.iterdir()) == [".run.partial.gif", "run.gif"]
    assert out.stat().st_mode & 0o777 == 0o644
