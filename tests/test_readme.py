"""The README's quickstart holds: its two commands, what CI runs, and the run it shows."""

from __future__ import annotations

import re
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _commands() -> list[str]:
    text = (ROOT / "README.md").read_text()
    quick = text.split("## Quickstart", 1)[1].split("\n## ", 1)[0]
    return [b.strip() for b in re.findall(r"```sh\n(.*?)```", quick, flags=re.S)]


def test_quickstart_has_exactly_two_commands():
    cmds = _commands()
    assert len(cmds) == 2
    assert all("\n" not in c for c in cmds)
    assert cmds[0].startswith("python3 -m venv .venv && ")
    assert cmds[0].endswith("pushpull mission run missions/mark.yaml")
    assert "pytest" in cmds[1]


def test_ci_runs_the_readme_test_command():
    ci = (ROOT / ".ci/run").read_text()
    assert _commands()[1] in ci.splitlines()


def test_quickstart_run_brings_the_marks_in():
    # The install part is what CI itself does; run the command it installs, from the repo root.
    run = _commands()[0].rsplit("&& ", 1)[1].split()
    assert run[0] == ".venv/bin/pushpull"
    out = subprocess.run(
        [sys.executable, "-m", "pushpull", *run[1:]],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert "marks in goal: 4 of 4" in out


def _slug(heading: str) -> str:
    """A heading's anchor as GitHub makes it: lower case, punctuation dropped, spaces to '-'."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def test_readme_links_are_absolute_and_lead_to_files_and_headings_of_the_repository():
    # PyPI shows the README as the long description: a relative link there leads nowhere.
    repo = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["urls"]["Repository"]
    text = (ROOT / "README.md").read_text()
    links = re.findall(r"\]\(([^)\s]+)\)", text) + re.findall(r'(?:src|href)="([^"]+)"', text)
    assert links
    for link in links:
        assert link.startswith(f"{repo}/blob/main/") or link.startswith(f"{repo}/tree/main/"), link
        path, _, anchor = link.split("/main/", 1)[1].partition("#")
        target = ROOT / path
        assert target.exists(), link
        if anchor:
            headings = re.findall(r"^#+ (.+)$", target.read_text(), flags=re.M)
            assert anchor in {_slug(h) for h in headings}, link
