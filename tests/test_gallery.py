"""docs/gallery.md: every mission on it validates against its scenario, runs, and is drawn as shown."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from figures import svg_figure

from pushpull.cli.main import main
from pushpull.spec.models import load_mission
from pushpull.targets.simulate import scenario_with_mission, simulate, world_info
from pushpull.views.diagram import mission_graph

ROOT = Path(__file__).resolve().parent.parent

# scenario, mission, the texts its diagram must carry (every range and count)
GALLERY = [
    ("sentry", "sentry", [">= 1 mark within 15 m", "no mark within 25 m"]),
    ("relay", "relay", ["in wp1", ">= 2 mark within 10 m or after 300 steps"]),
    (
        "stuck",
        "pusher_recover",
        ["moved < 1 m in 100 steps and obstacle within 12 m", "after 80 steps or chance 0.02"],
    ),
    ("patrol", "patrol_sentry", [">= 1 mark within 15 m", ">= 3 mark in goal", "in wp1"]),
]


@pytest.mark.parametrize(("scenario", "mission", "labels"), GALLERY, ids=[g[1] for g in GALLERY])
def test_a_gallery_mission_validates_runs_and_states_its_parameters(
    scenario, mission, labels, capsys, tmp_path
):
    mfile = ROOT / "missions" / "gallery" / f"{mission}.yaml"
    sfile = ROOT / "scenarios" / "gallery" / f"{scenario}.yaml"
    assert main(["mission", "validate", "--scenario", str(sfile), str(mfile)]) == 0
    assert main(["scenario", "validate", str(sfile)]) == 0
    out = tmp_path / "fsa.svg"  # labelled with the triggers bound in the scenario
    assert main(["mission", "diagram", str(mfile), "--scenario", str(sfile), "-o", str(out)]) == 0
    assert "warning" not in capsys.readouterr().err
    team, result = simulate(scenario_with_mission(mfile, sfile), steps=300, trials=2)
    assert set(world_info(team)["fsa"]) == {r.name for r in team.roles}  # what replays draw
    assert result.steps_run.tolist() == [300, 300]
    role = next(r for r in team.roles if r.mission.file == mfile)
    occ = result.occupancy[:, role.first_state : role.first_state + len(role.state_names)]
    assert (occ.sum(1) == 300 * (role.agents.stop - role.agents.start)).all()
    drawn = " | ".join(
        " ".join(d["label"].split())
        for _, _, d in mission_graph(load_mission(mfile)).edges(data=True)
    )
    for text in labels:
        assert text in drawn, drawn


def test_the_gallery_shows_each_mission_file_as_it_is():
    text = (ROOT / "docs/gallery.md").read_text()
    blocks = re.findall(r"```yaml\n(.*?)```", text, flags=re.S)
    files = sorted((ROOT / "missions/gallery").glob("*.yaml"))
    assert len(files) >= 5
    for f in files:
        assert f.read_text() in blocks, f"docs/gallery.md does not show {f.name} as it is"


def test_the_gallery_diagrams_are_current(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    text = (ROOT / "docs/gallery.md").read_text()
    block = re.search(r"<!-- generate -->\s*```sh\n(.*?)```", text, re.S)
    assert block
    cmds = [ln.split()[1:] for ln in block.group(1).splitlines() if ln.startswith("pushpull ")]
    shown = set(re.findall(r"\(diagrams/(gallery-[\w-]+\.svg)\)", text))
    made = {Path(c[c.index("-o") + 1]).name for c in cmds}
    assert shown == made and len(made) >= 5
    for cmd in cmds:
        out = ROOT / cmd[cmd.index("-o") + 1]
        assert "--force" in cmd, f"{cmd}: the files exist, so regenerating them needs --force"
        fresh = tmp_path / out.name
        cmd[cmd.index("-o") + 1] = str(fresh)
        assert main(cmd) == 0, cmd
        assert "warning" not in capsys.readouterr().err, cmd
        assert svg_figure(fresh.read_bytes()) == svg_figure(out.read_bytes()), f"{out} is stale"


@pytest.mark.slow
def test_the_gallery_figures_are_those_of_the_script(capsys):
    """The table in docs/gallery.md is what benchmarks/gallery.py prints (20 trials each)."""
    import runpy
    import sys

    argv = sys.argv
    sys.argv = ["gallery.py", "--trials", "20"]
    try:
        runpy.run_path(str(ROOT / "benchmarks/gallery.py"), run_name="__main__")
    finally:
        sys.argv = argv
    printed = capsys.readouterr().out.strip()
    assert printed in (ROOT / "docs/gallery.md").read_text()
