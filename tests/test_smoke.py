"""The default scenario runs end to end and its files validate."""

from pushpull.cli.main import main
from pushpull.targets.simulate import scenario_with_mission, simulate


def test_default_scenario_brings_all_marks_in(root):
    scenario = scenario_with_mission(root / "missions/mark.yaml", None)
    _, result = simulate(scenario, seed=1, trials=4)
    assert (result.in_region == 4).all()
    assert (result.all_in_step > 0).all()


def test_paper_files_validate(root, capsys):
    files = [str(p) for p in sorted((root / "missions").glob("*.yaml"))]
    assert main(["mission", "validate", *files]) == 0
    assert main(["scenario", "validate", str(root / "scenarios/default.yaml")]) == 0
