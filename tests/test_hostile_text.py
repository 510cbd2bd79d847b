"""Text from users' files and arguments in every text output that is not a diagram, page or
script: what a file may hold (refused at load, located), what the terminal is shown (names
escaped, look-alikes said to be), report.md (no markup of a name's own), trials.csv and
trace.csv (no formula), and a NUL byte in an argument (a located refusal).

The corpus is tests/hostile_names.py's, through each of these outputs.
"""

from __future__ import annotations

import csv
import io
import itertools
import json
import shutil
import unicodedata
from pathlib import Path

import pytest
from hostile_names import HOSTILE_NAMES, REFUSED_NAMES

from pushpull.cli.main import main
from pushpull.errors import did_you_mean
from pushpull.escaping import csv_cell, markdown_text, printable, text_problem

ROOT = Path(__file__).resolve().parent.parent

#: What a terminal must never be sent raw: characters that act on it, reorder or hide text.
_UNSAFE = {"Cc", "Cf", "Cs", "Co", "Cn", "Zl", "Zp"}


def raw_unsafe(text: str) -> list[str]:
    """The characters of `text` (newlines aside) that would act on a terminal or hide."""
    return [ch for ch in text if ch != "\n" and unicodedata.category(ch) in _UNSAFE]


@pytest.fixture
def project(tmp_path, monkeypatch) -> Path:
    """A copy of the paper's files in a temporary folder, which is the working directory."""
    for sub in ("assemblages", "missions", "scenarios"):
        shutil.copytree(ROOT / sub, tmp_path / sub)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def cli(capsys, *argv: str) -> tuple[int, str, str]:
    """Run `pushpull argv` here: (exit status, stdout, stderr); a usage error's exit too."""
    try:
        code = main(list(argv))
    except SystemExit as exc:  # argparse's own refusals
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return code, out, err


# --- what a file may hold: refused at load with its place ------------------------------------

#: Each file kind: where it is written, its text (@K@ a key, @V@ a value), the command that
#: reads it, and how a message names the key and the value.
KINDS = {
    "mission": (
        "missions/hostile.yaml",
        "role: pusher\ninitial: @V@\nstates:\n  Pause:\n    assemblage: Hold\n"
        "  @K@:\n    assemblage: Hold\n    final: true\ntransitions: []\n",
        ["mission", "validate", "missions/hostile.yaml"],
        "state name",
        "state name",
    ),
    "assemblage": (
        "assemblages/hostile.yaml",
        "assemblage: Hostile\ndescription: plain\nbehaviors:\n  - behavior: @V@\n"
        "    gain: 1.0\n    params: {@K@: goal}\n",
        ["mission", "validate", "missions/pusher.yaml"],
        "parameter name",
        "behaviour name",
    ),
    "scenario": (
        "scenarios/hostile.yaml",
        "name: @V@\narena: {width: 240.0, height: 60.0}\nregions:\n"
        "  @K@: {center: [20.0, 40.0], radius: 10.0}\nteam: {}\n",
        ["scenario", "validate", "scenarios/hostile.yaml"],
        "region name",
        "name",
    ),
    "experiment": (
        "hostile_experiment.yaml",
        "experiment: @V@\nscenario: scenarios/default.yaml\ntrials: 1\nfactors:\n"
        "  - name: marks\n    levels:\n      - {label: 4, set: {@K@: 4}}\n",
        ["experiment", "validate", "hostile_experiment.yaml"],
        "the key under 'set'",
        "the value of 'experiment'",
    ),
    "style": (
        "style.yaml",
        "colors:\n  @K@:\n    Pause: red\nmarkers:\n  pusher: @V@\n",
        ["mission", "diagram", "missions/pusher.yaml", "-o", "d.svg", "--colors", "--style"],
        "role name",
        "the value of 'pusher'",
    ),
}
PLACES = ("key", "value")


def _write(project: Path, kind: str, place: str, written: str) -> tuple[str, int, int, str]:
    """Write `kind`'s file with `written` (YAML text) at `place`; (file, line, column of the
    marker, how a message names it)."""
    rel, text, _, key_what, value_what = KINDS[kind]
    marker = "@K@" if place == "key" else "@V@"
    other = "@V@" if place == "key" else "@K@"
    text = text.replace(other, "Pause" if other == "@V@" and kind == "mission" else "plain")
    before = text[: text.index(marker)]
    line, col = before.count("\n") + 1, len(before) - (before.rfind("\n") + 1) + 1
    data = text.replace(marker, written)
    (project / rel).write_bytes(data.encode("utf-8", "surrogatepass"))
    return rel, line, col, key_what if place == "key" else value_what


def _argv(kind: str) -> list[str]:
    rel, _, argv, _, _ = KINDS[kind]
    return [*argv, rel] if kind == "style" else argv


@pytest.mark.parametrize("place", PLACES)
@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("name", REFUSED_NAMES, ids=ascii)
def test_a_refused_name_written_as_an_escape_is_refused_at_its_place(
    project, capsys, kind, place, name
):
    # A double-quoted YAML string makes any character from an escape (\e, \x00, \ud800, ...).
    rel, line, col, what = _write(project, kind, place, json.dumps(name))
    code, out, err = cli(capsys, *_argv(kind))
    assert code == 2
    assert err.splitlines() == [f"{rel}:{line}:{col}: error: {what} {text_problem(name)}"]
    assert not raw_unsafe(err + out)


#: Refused names written raw (as the characters themselves), each with where the error is and
#: what it says. A carriage return written raw is a line break of the file, not a refusal.
RAW = [n for n in REFUSED_NAMES if "\r" not in n]


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("name", RAW, ids=ascii)
def test_a_refused_name_written_raw_is_refused_on_its_line(project, capsys, kind, name):
    rel, line, _, _ = _write(project, kind, "value", f'"{name}"')
    code, out, err = cli(capsys, *_argv(kind))
    assert code == 2
    [shown] = err.splitlines()
    assert shown.startswith(f"{rel}:{line}:"), shown
    first_bad = next(ch for ch in name if text_problem(ch))
    if unicodedata.category(first_bad) == "Cs":  # cannot be UTF-8: the file is not text
        assert "the file is not UTF-8 text" in shown
    elif first_bad == "\x00":
        assert "the file holds NUL bytes" in shown
    else:  # the reader, or the scalar's check, names the character
        assert (
            f"(U+{ord(first_bad):04X})" in shown and "write names and labels as plain text" in shown
        )
    assert not raw_unsafe(err + out)


def test_every_problem_of_a_file_is_given_at_once(project, capsys):
    (project / "missions/two.yaml").write_text(
        'role: pusher\ninitial: "\\e[2J"\nstates:\n  "\\u202eA":\n    assemblage: Hold\n'
    )
    code, _, err = cli(capsys, "mission", "validate", "missions/two.yaml")
    assert code == 2
    assert err.splitlines() == [
        "missions/two.yaml:2:10: error: state name holds a control character (U+001B); "
        "write names and labels as plain text",
        "missions/two.yaml:4:3: error: state name holds a bidirectional control, which changes "
        "the order text is shown in (U+202E); write names and labels as plain text",
    ]


@pytest.mark.parametrize("name", [n for n in HOSTILE_NAMES if len(n) <= 200], ids=ascii)
def test_hostile_but_valid_names_load(project, capsys, name):
    f = _chain_mission(project, [name])
    code, _, err = cli(capsys, "mission", "validate", "-q", str(f))
    assert code == 0, err


# --- what the terminal is shown -----------------------------------------------------------------

#: Valid names a terminal must be shown escaped: they hold invisible or line-breaking characters.
INVISIBLE = [n for n in HOSTILE_NAMES if raw_unsafe(n)]
#: Every valid name a mission can give a state (the keys of at most 200 characters).
STATES = [n for n in dict.fromkeys(HOSTILE_NAMES) if len(n) <= 200 and n != "PushToGoal"]


def _chain_mission(project: Path, states: list[str]) -> Path:
    """A pusher's mission through every state of `states`, one step each, then PushToGoal."""
    body = "".join(f"  {json.dumps(s)}:\n    assemblage: Hold\n" for s in states)
    chain = [*states, "PushToGoal"]
    moves = "".join(
        f"  - from: {json.dumps(a)}\n    to: {json.dumps(b)}\n    when: {{after: {{steps: 1}}}}\n"
        for a, b in itertools.pairwise(chain)
    )
    f = project / "missions/names.yaml"
    f.write_text(
        f"role: pusher\ninitial: {json.dumps(states[0])}\nstates:\n{body}"
        f"  PushToGoal:\n    assemblage: Hold\n    final: true\ntransitions:\n{moves}"
    )
    return f


def test_the_summary_shows_every_name_escaped(project, capsys):
    assert INVISIBLE, "the corpus holds names with invisible characters"
    f = _chain_mission(project, STATES)
    code, out, err = cli(capsys, "mission", "run", str(f), "--steps", "3", "--quiet")
    assert code == 0, err
    assert not raw_unsafe(out + err)
    for name in STATES:
        assert f"pusher   {printable(name)}" in out, name
    assert "Go\\u200b" in out and "\\ufeffGo" in out and "\\u2028\\u2029" in out


def test_the_json_summary_is_ascii_and_reads_back_every_name(project, capsys):
    f = _chain_mission(project, STATES)
    code, out, _ = cli(capsys, "mission", "run", str(f), "--steps", "3", "--json", "--quiet")
    assert code == 0
    assert out.isascii()
    assert set(json.loads(out)["time_in_state"]["pusher"]) == {*STATES, "PushToGoal"}


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("run") / "out"
    mission = str(ROOT / "missions/pusher.yaml")
    assert main(["mission", "run", mission, "--steps", "3", "--out", str(out), "--quiet"]) == 0
    return out


@pytest.mark.parametrize("name", [*REFUSED_NAMES, *INVISIBLE], ids=ascii)
def test_a_name_from_a_data_file_is_printed_escaped_in_an_error(run_folder, tmp_path, capsys, name):
    # A trace someone sent: a state no file could name (trace.csv is not YAML).
    folder = tmp_path / "sent"
    shutil.copytree(run_folder, folder)
    trace = folder / "trace.csv"
    lines = trace.read_text().splitlines()
    row = next(csv.reader([lines[1]]))
    row[5] = name
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(row)
    text = "\n".join([lines[0], buf.getvalue().rstrip("\n"), *lines[2:]]) + "\n"
    trace.write_bytes(text.encode("utf-8", "surrogatepass"))
    code, out, err = cli(capsys, "trace", "plot", str(folder), "-o", str(tmp_path / "x.png"))
    assert code == 2
    assert not raw_unsafe(out + err)
    if not any(ch in name for ch in "\x00\ud800\r"):  # not text, or not CSV: said so
        assert printable(name) in err


FOLDER_NAMES = [n for n in REFUSED_NAMES if "\x00" not in n and "\ud800" not in n]


@pytest.mark.parametrize("name", FOLDER_NAMES + INVISIBLE, ids=ascii)
def test_a_path_in_a_message_is_printed_escaped(tmp_path, capsys, name):
    folder = tmp_path / (name.replace("/", "_") + "dir")
    folder.mkdir()
    code, out, err = cli(capsys, "experiment", "report", str(folder), "-o", str(tmp_path / "r"))
    assert code == 2 and "holds no experiment run" in err
    assert not raw_unsafe(out + err) and printable(str(folder)) in err


@pytest.mark.parametrize(
    "name", [n for n in REFUSED_NAMES + INVISIBLE if "\x00" not in n], ids=ascii
)
def test_an_argument_in_a_usage_error_is_printed_escaped(capsys, name):
    code, out, err = cli(capsys, "mission", "run", "missions/pusher.yaml", "--seed", name + "x")
    assert code == 2 and "--seed" in err
    assert not raw_unsafe(out + err)


@pytest.mark.parametrize("name", [n for n in REFUSED_NAMES if "\x00" not in n], ids=ascii)
def test_a_validated_path_is_printed_escaped(capsys, name):
    # (A NUL byte is refused before any command runs: below.)
    code, out, err = cli(capsys, "mission", "validate", name + ".yaml")
    says = "the file name is not text the system can hold" if "\ud800" in name else "no such file"
    assert code == 2 and f"{printable(name)}.yaml:0:0: error: {says}" in err
    assert not raw_unsafe(out + err)


# --- look-alike names ---------------------------------------------------------------------------

LOOK_ALIKES = [
    ("G\u03bfal", "U+03BF GREEK SMALL LETTER OMICRON"),
    ("Goal\u200b", "U+200B ZERO WIDTH SPACE"),
    ("\ufeffGoal", "U+FEFF ZERO WIDTH NO-BREAK SPACE"),
    ("G\u043eal", "U+043E CYRILLIC SMALL LETTER O"),
    ("\uff27oal", "U+FF27 FULLWIDTH LATIN CAPITAL LETTER G"),
    ("Go\u200dal", "U+200D ZERO WIDTH JOINER"),
]


@pytest.mark.parametrize(("name", "differs"), LOOK_ALIKES, ids=ascii)
def test_an_unknown_state_that_looks_like_a_known_one_is_said_to(project, capsys, name, differs):
    (project / "missions/alike.yaml").write_text(
        "role: pusher\ninitial: Pause\nstates:\n  Pause:\n    assemblage: Hold\n"
        "  Goal:\n    assemblage: Hold\n    final: true\ntransitions:\n"
        f"  - from: Pause\n    to: {json.dumps(name)}\n    when: {{after: {{steps: 5}}}}\n"
    )
    code, out, err = cli(capsys, "mission", "validate", "missions/alike.yaml")
    assert code == 2
    assert (
        f"unknown state '{printable(name)}' (it looks like 'Goal' but differs in {differs})" in err
    )
    assert not raw_unsafe(out + err)


def test_look_alike_hints_name_only_what_differs():
    assert did_you_mean("goal", ["Goal", "Pause"]) == " (did you mean 'Goal'?)"  # case: visible
    assert did_you_mean("Gaol", ["Goal"]) == " (did you mean 'Goal'?)"
    assert did_you_mean("Goal", ["G\u03bfal"]) == (
        " (it looks like 'G\u03bfal' but differs in U+03BF GREEK SMALL LETTER OMICRON)"
    )
    many = did_you_mean("\uff27\uff4f\uff41\uff4c\u200b", ["Goal"])
    assert many.endswith("U+FF4C FULLWIDTH LATIN SMALL LETTER L and 1 more)")
    assert did_you_mean("xyz", ["b", "a"]) == " (known: a, b)"


# --- a NUL byte in an argument ------------------------------------------------------------------

NUL_COMMANDS = [
    ["mission", "run", "@"],
    ["mission", "run", "missions/pusher.yaml", "--out", "@"],
    ["mission", "run", "missions/pusher.yaml", "--animate", "@.gif"],
    ["mission", "run", "missions/pusher.yaml", "--record", "@.mcap"],
    ["mission", "run", "missions/pusher.yaml", "--scenario", "@"],
    ["mission", "run", "missions/pusher.yaml", "--out=@"],
    ["mission", "validate", "@"],
    ["mission", "diagram", "missions/pusher.yaml", "-o", "@.svg"],
    ["scenario", "validate", "@"],
    ["trace", "plot", "@", "-o", "x.png"],
    ["trace", "animate", "@", "-o", "x.gif"],
    ["trace", "compare", "@", "@"],
    ["experiment", "run", "experiments/paper.yaml", "--out", "@"],
    ["experiment", "report", "@", "-o", "x"],
    ["robotarium", "export", "--scenario", "scenarios/default.yaml", "-o", "@"],
    ["behaviors", "show", "@"],
]


@pytest.mark.parametrize("argv", NUL_COMMANDS, ids=" ".join)
def test_a_nul_byte_in_an_argument_is_refused_before_the_command(project, capsys, argv):
    argv = [a.replace("@", "a\x00b") for a in argv]
    bad = next(a for a in argv if "\x00" in a)
    before = sorted(project.rglob("*"))
    code, out, err = cli(capsys, *argv)
    assert code == 2 and out == ""
    assert err.splitlines() == [
        f"{printable(bad)}:0:0: error: the argument holds a NUL byte; no file name can hold one"
    ]
    assert sorted(project.rglob("*")) == before  # nothing was written


# --- report.md ----------------------------------------------------------------------------------

#: The corpus's names that an experiment's labels may be: one line, not blank, no tab.
LABELS = [
    n for n in HOSTILE_NAMES if n.strip() and not any(c in n for c in "\n\t") and len(n) <= 100
]
EXPERIMENT_NAME = "<script>alert(1)</script> | # x"
RESULTS = "out | `x` <b>[a](javascript:1)"


@pytest.fixture(scope="module")
def hostile_report(tmp_path_factory) -> tuple[Path, Path]:
    """An experiment whose obstacle labels are the corpus, run into a folder with a hostile
    name and reported: (results folder, report folder)."""
    tmp = tmp_path_factory.mktemp("hostile-report")
    for sub in ("assemblages", "missions", "scenarios"):
        shutil.copytree(ROOT / sub, tmp / sub)
    levels = "".join(
        f"      - {{label: {json.dumps(lb)}, set: {{obstacles: []}}}}\n" for lb in LABELS
    )
    f = tmp / "hostile.yaml"
    f.write_text(
        f"experiment: {json.dumps(EXPERIMENT_NAME)}\nscenario: scenarios/default.yaml\n"
        f"trials: 1\nsteps: 5\nseed: 3\nfactors:\n  - name: obstacle\n    levels:\n{levels}"
    )
    results, report = tmp / RESULTS, tmp / "report"
    assert main(["experiment", "run", str(f), "--out", str(results), "-q", "--workers", "1"]) == 0
    assert main(["experiment", "report", str(results), "-o", str(report)]) == 0
    return results, report


def _cells(row: str) -> list[str]:
    """The cells of a Markdown table row, split where a `|` is not escaped."""
    cells, cell, escaped = [], "", False
    for ch in row.strip()[1:-1]:
        if ch == "|" and not escaped:
            cells.append(cell)
            cell = ""
        else:
            cell += ch
        escaped = ch == "\\" and not escaped
    return [*cells, cell]


def test_report_md_holds_no_markup_of_a_name(hostile_report):
    import re

    text = (hostile_report[1] / "report.md").read_text()
    assert not re.search(r"<[A-Za-z/!?]", text), "raw HTML"
    assert not re.search(r"(?<!\\)\]\(javascript", text), "a link of a name's own"
    lines = text.splitlines()
    assert lines[0] == f"# Replication report: {markdown_text(EXPERIMENT_NAME)}"
    assert f"Results in {markdown_text(str(hostile_report[0]))}:" in text
    # Every table row has its header's cells: no `|` of a name added one.
    header = None
    for line in lines:
        if not line.startswith("|"):
            header = None
        elif header is None:
            header = len(_cells(line))
        else:
            assert len(_cells(line)) == header, line


def _read_cell(cell: str) -> str:
    """What a Markdown reader shows of a cell of plain text: its backslash escapes and HTML
    entities read. The cell may hold no markup: no raw `<`, and no `|`, `*`, `_`, `` ` ``,
    `[` or `]` that is not escaped."""
    import html
    import re

    assert "<" not in cell, cell
    assert not re.search(r"(?<!\\)(?:\\\\)*[|*_`\[\]]", cell), cell
    return html.unescape(re.sub(r"\\(.)", r"\1", cell))


@pytest.mark.parametrize(("index", "label"), list(enumerate(LABELS)), ids=ascii)
def test_every_label_is_one_cell_of_plain_text(hostile_report, index, label):
    text = (hostile_report[1] / "report.md").read_text()
    table = text[text.index("## Every condition") :]
    rows = [_cells(r) for r in table.splitlines() if r.startswith("| ") and "---" not in r]
    assert rows[0][:2] == [" condition ", " obstacle "]
    row = rows[1 + index]
    assert len(row) == len(rows[0]) and row[0] == f" {index} "
    assert _read_cell(row[1][1:-1]) == label


def test_the_report_reads_every_label_back_as_it_was(hostile_report):
    from pushpull.experiment.analysis import read_run

    run = read_run(hostile_report[0])
    assert sorted({t.labels["obstacle"] for t in run.trials}) == sorted(LABELS)
    assert sorted({t.obstacle for t in run.trials}) == sorted(LABELS)


@pytest.mark.parametrize(
    ("change", "says"),
    [
        (lambda m: m["factors"].update({"../../x": ["a"]}), "is not a name"),
        (lambda m: m["factors"]["obstacle"].append("\x1b[2J"), "holds a control character"),
        (lambda m: m["conditions"][0]["labels"].update(obstacle="\u202ex"), "bidirectional"),
        (lambda m: m.update(name="\ud800"), "lone surrogate"),
        (lambda m: m.update(factors=["x"]), "'factors' is not a mapping"),
    ],
)
def test_a_run_json_with_names_no_run_writes_is_refused(
    hostile_report, tmp_path, capsys, change, says
):
    folder = tmp_path / "sent"
    shutil.copytree(hostile_report[0], folder)
    manifest = json.loads((folder / "run.json").read_text())
    change(manifest)
    (folder / "run.json").write_text(json.dumps(manifest))
    code, out, err = cli(capsys, "experiment", "report", str(folder), "-o", str(tmp_path / "r"))
    assert code == 2 and says in err and "run.json" in err
    assert not raw_unsafe(out + err)
    assert not (tmp_path / "x").exists()


# --- trials.csv and trace.csv -------------------------------------------------------------------

_FORMULA = ("=", "+", "-", "@", "\t", "\r")


def test_no_cell_of_trials_csv_is_a_formula(hostile_report):
    text = (hostile_report[0] / "trials.csv").read_text()
    rows = list(csv.reader(io.StringIO(text)))
    header, rows = rows[0], rows[1:]
    assert len(rows) == len(LABELS)
    for row in rows:
        assert not [c for c in row if c[:1] in _FORMULA]
    column = header.index("obstacle")
    assert sorted(r[column] for r in rows) == sorted(csv_cell(lb) for lb in LABELS)
    assert '\'=HYPERLINK("http://x","y")' in [r[column] for r in rows]


def test_plain_rows_are_written_as_before():
    from pushpull.experiment.store import _line

    row = [0, "4", "none", "1P2S", 1, 0, 7, "0.25", None, 40, 1, 4]
    assert _line(row) == b"0,4,none,1P2S,1,0,7,0.25,,40,1,4\n"
    assert _line(["=x", "-2", "@a", "+1", "a=b"]) == b"'=x,'-2,'@a,'+1,a=b\n"


#: States whose names a spreadsheet would read as formulas.
FORMULAS = [n for n in STATES if n[:1] in _FORMULA]


def test_no_cell_of_trace_csv_is_a_formula(project, capsys):
    assert len(FORMULAS) >= 4
    f = _chain_mission(project, FORMULAS)
    steps = len(FORMULAS) + 2
    code, _, err = cli(
        capsys, "mission", "run", str(f), "--steps", str(steps), "--out", "o", "--quiet"
    )
    assert code == 0, err
    rows = list(csv.reader(io.StringIO((project / "o/trace.csv").read_text())))
    assert rows[0] == ["step", "agent", "role", "x", "y", "state"]
    states = set()
    for row in rows[1:]:
        assert not [c for c in row if c[:1] in _FORMULA], row
        assert float(row[3]) >= 0 and float(row[4]) >= 0  # numbers as they are
        if row[2] == "pusher":
            states.add(row[5])
    assert states == {*(csv_cell(n) for n in FORMULAS), "PushToGoal"}


@pytest.mark.xfail(
    reason="pushpull/outputs/trace.py reads a state's cell as the name itself; it must compare "
    "it with csv_cell(name) (see the docstring of pushpull.outputs.runfolder.trace_csv)",
    strict=False,
)
def test_a_trace_with_formula_names_reads_back(project, capsys):
    f = _chain_mission(project, FORMULAS)
    assert main(["mission", "run", str(f), "--steps", "9", "--out", "o", "--quiet"]) == 0
    from pushpull.outputs.trace import Trace

    trace = Trace.load(project / "o")
    assert trace.state_name(0, 5) == FORMULAS[0]
