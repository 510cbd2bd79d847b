"""`pushpull robotarium export`: a scenario as a self-contained Robotarium submission.

The script written needs only what the Robotarium provides (numpy, scipy, matplotlib, cvxopt
and rps): the compiled team travels as plain data (`pushpull.runtime.program`), and pushpull's own
run-time modules, with the plugins' modules the missions use, travel as their sources
(`pushpull.runtime.bundle`), so the Robotarium runs the code that runs in simulation.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import jinja2

from pushpull import escaping
from pushpull.behaviors import Behavior
from pushpull.errors import Problem, SpecError, UsageError
from pushpull.outputs.files import write_atomic
from pushpull.parameters import is_declaration
from pushpull.runtime.bundle import Module, Unbundlable, modules
from pushpull.runtime.program import NotPlainData, params_data, program_data
from pushpull.spec.compile import Team, compile_team
from pushpull.spec.models import Mission, Scenario, TriggerNode
from pushpull.spec.registry import Registry
from pushpull.targets.robotarium import RUN_FILE, RUN_FORMAT
from pushpull.targets.robotarium.drive import Limits, startup_spacing
from pushpull.targets.robotarium.target import (
    BARRIER_GAIN,
    SAFETY_RADIUS,
    WHEEL_MARGIN,
    check_start,
    start_poses,
    startup_seed,
)
from pushpull.targets.simulate import world_info
from pushpull.triggers import Trigger

TEMPLATES = Path(__file__).resolve().parents[2] / "templates" / "robotarium"
#: The files an export writes into its folder.
EXPORT_FILES = ("main.py", "README.md")
#: What the Robotarium's servers provide besides the standard library (its libraries.txt).
PROVIDED = {"numpy", "scipy", "matplotlib", "cvxopt", "rps", "yaml", "networkx", "jinja2"}
#: The most robots an experiment may ask for (the Robotarium's Python guide; its simulator
#: takes 50).
MAX_ROBOTS = 20
#: The longest an experiment may run on the Robotarium (s; its Python guide).
MAX_SECONDS = 15 * 60
#: The modules the script itself imports.
ROOTS = [
    "pushpull.runtime.program",
    "pushpull.runtime.engine",
    "pushpull.targets.interface",
    "pushpull.targets.robotarium.drive",
    "pushpull.targets.robotarium.robots",
]


#: A behaviour's or a trigger's class.
Bindable = type[Behavior[Any]] | type[Trigger[Any]]


def _classes(team: Team) -> list[Bindable]:
    """Every behaviour and trigger class the team binds."""
    found: dict[Bindable, None] = {}
    for role in team.roles:
        for asm in role.assemblages:
            found.update((type(b), None) for b in asm.behaviors)
        for t in role.transitions:
            found.update((type(leaf), None) for leaf in t.trigger.leaves())
    if team.stop_when is not None:
        found.update((type(leaf), None) for leaf in team.stop_when.leaves())
    return list(found)


def _where(scenario: Scenario, cls: type) -> Problem:
    """The first place a file names `cls` (an assemblage's behaviour, a mission's or the
    scenario's trigger)."""
    name = getattr(cls, "name", cls.__name__)

    def nodes(node: TriggerNode) -> Iterator[TriggerNode]:
        yield node
        for child in node.children:
            yield from nodes(child)

    def in_trigger(top: TriggerNode | None) -> Problem | None:
        for node in [] if top is None else nodes(top):
            if node.name == name and node.params is not None:
                return node.origin.problem("", (name,), key=True)
        return None

    def search(mission: Mission) -> Problem | None:
        for asm in mission.assemblages.values():
            for term in asm.terms:
                if term.use.behavior == name:
                    return term.origin.problem("", ("behavior",))
        for top in mission.triggers:
            found = in_trigger(top)
            if found is not None:
                return found
        for sub in mission.subs.values():
            found = search(sub)
            if found is not None:
                return found
        return None

    for mission in scenario.missions.values():
        found = search(mission)
        if found is not None:
            return found
    found = in_trigger(scenario.stop_when)
    if found is not None:
        return found
    return Problem(str(scenario.file), 0, 0, "")


def _refuse(scenario: Scenario, cls: type, why: str) -> SpecError:
    at = _where(scenario, cls)
    return SpecError([Problem(at.file, at.line, at.col, why)])


def _carried(scenario: Scenario, team: Team) -> list[Module]:
    """The modules the script carries; a located error for a class that cannot travel."""
    classes = _classes(team)
    for cls in classes:
        if not is_declaration(cls.Params):
            raise _refuse(
                scenario,
                cls,
                f"'{cls.name}' ({cls.__module__}) declares its parameters as a pydantic model, "
                "which the Robotarium does not have: declare them as a dataclass of "
                "pushpull.parameters.param fields to export it (docs/plugins.md)",
            )
    ours = {"pushpull"} | {cls.__module__.split(".")[0] for cls in classes}
    roots = [*ROOTS, *(cls.__module__ for cls in classes)]
    try:
        return modules(roots, ours, PROVIDED)
    except Unbundlable as exc:
        # The class whose module led to the import (through the helper modules it imports),
        # to locate the error where a file names that class.
        owner = next((c for m in exc.chain for c in classes if c.__module__ == m), None)
        how = ", ".join(
            [f"imported by {exc.chain[-1]}", *(f"which {m} imports" for m in exc.chain[-2::-1])]
        )
        why = (
            f"the exported script would need {exc.imported!r} ({how}), which the Robotarium "
            "does not provide (it has numpy, scipy, matplotlib, cvxopt, PyYAML, networkx and "
            "Jinja2)"
        )
        if owner is None:  # pushpull's own run-time modules: nothing in the user's files
            raise SpecError([Problem(str(scenario.file), 0, 0, why)]) from None
        raise _refuse(scenario, owner, why) from None


def _check_params(scenario: Scenario, team: Team) -> None:
    """A located error for a parameter value the script's plain data cannot hold."""
    bound: list[Behavior[Any] | Trigger[Any]] = []
    for role in team.roles:
        for asm in role.assemblages:
            bound.extend(asm.behaviors)
        for t in role.transitions:
            bound.extend(t.trigger.leaves())
    if team.stop_when is not None:
        bound.extend(team.stop_when.leaves())
    for obj in bound:
        try:
            params_data(obj.params)
        except NotPlainData as exc:
            shown = repr(exc.value)
            shown = shown if len(shown) <= 60 else shown[:57] + "..."
            raise _refuse(
                scenario,
                type(obj),
                f"'{type(obj).name}' ({type(obj).__module__}): its parameter '{exc.field}' holds "
                f"{type(exc.value).__name__} {shown}, which the exported script cannot carry: "
                "it holds parameters as plain data (numbers, strings, None, lists, tuples, "
                "mappings with string keys); declare the parameter as one of those",
            ) from None


def _literal(value: Any) -> _Code:
    """A Python string literal holding `value` as JSON (the script json.loads it)."""
    return _Code(escaping.python_literal(json.dumps(value, sort_keys=False)))


def render(
    scenario: Scenario,
    seed: int | None = None,
    steps: int | None = None,
    registry: Registry | None = None,
) -> dict[str, str]:
    """The files of a submission, by name: main.py and README.md.

    `registry`: where the behaviours and triggers are found (the installed ones by default),
    as for `compile_team`.
    """
    team = compile_team(scenario, registry)
    spec = scenario.spec
    seed = spec.seed if seed is None else seed
    given_steps = steps
    steps = spec.steps if steps is None else steps
    n = team.world.n_agents
    if n > MAX_ROBOTS:
        counts = ", ".join(f"{r.agents.stop - r.agents.start} {r.name}" for r in team.roles)
        raise SpecError(
            [
                scenario.doc.problem(
                    ("team",),
                    f"the team has {n} robots ({counts}); the Robotarium runs at most "
                    f"{MAX_ROBOTS}: lower the roles' counts",
                    key=True,
                )
            ]
        )
    limits = Limits()
    if steps * limits.time_step > MAX_SECONDS:
        why = (
            f"{steps} iterations of {limits.time_step:g} s are {steps * limits.time_step:.0f} s, "
            f"more than the {MAX_SECONDS // 60} minutes the Robotarium gives an experiment "
            f"(at most {int(MAX_SECONDS / limits.time_step)} iterations, less the start-up phase)"
        )
        if given_steps is not None:
            raise UsageError(f"--steps {steps}: {why}")
        raise SpecError([scenario.doc.problem(("steps",), why)])
    poses = start_poses(scenario, team.world, seed)
    # The Robotarium runs rps 2.x, whose start-up phase must reach the starts.
    check_start(scenario, team.world, poses, limits, SAFETY_RADIUS, startup_spacing())
    carried = _carried(scenario, team)
    _check_params(scenario, team)
    team_line = ", ".join(f"{r.agents.stop - r.agents.start} {r.name}" for r in team.roles)
    numbers = {
        "seed": seed,
        "steps": steps,
        "n_agents": team.world.n_agents,
        "seconds": math.ceil(steps * limits.time_step),
        "n_marks": team.measure_agents.stop - team.measure_agents.start,
    }
    code = {  # main.py: Python literals only
        **numbers,
        "program": _literal(program_data(team)),
        "world": _literal(world_info(team)),
        "scenario": _literal(spec.name),
        "about": _literal(
            {
                "name": spec.name,
                "description": spec.description,
                "file": str(scenario.file),
                "team": team_line,
            }
        ),
        "measure": _literal({"role": spec.measure.role, "region": spec.measure.region}),
        "modules": _Code(
            "{\n"
            + "".join(f"    {m.name!r}: ({m.package!r}, {m.source!r}),\n" for m in carried)
            + "}"
        ),
        "data_file_literal": _Code(escaping.python_literal(RUN_FILE)),
        "run_format": _Code(escaping.python_literal(RUN_FORMAT)),
        "poses": _literal(poses.tolist()),  # JSON keeps every bit of each float
        "startup_seed": startup_seed(seed),
        "safety_radius": SAFETY_RADIUS,
        "barrier_gain": BARRIER_GAIN,
        "wheel_margin": WHEEL_MARGIN,
    }
    text = {  # README.md: Markdown, and shell words in its command lines
        **numbers,
        "name": _Text(escaping.markdown_text(spec.name)),
        "scenario_file": _Text(escaping.markdown_text(str(scenario.file))),
        "scenario_word": _Text(escaping.shell_word(escaping.printable(str(scenario.file)))),
        "team_line": _Text(escaping.markdown_text(team_line)),
        "data_file": _Text(RUN_FILE),  # pushpull's own name (in code spans)
        "startup_spacing": _Text(f"{startup_spacing():.2f}"),
    }
    main, readme = EXPORT_FILES
    source = _template("main.py.j2", _Code).render(**code)
    try:  # (the template and the literals above are pushpull's: a failure here is a bug)
        compile(source, main, "exec")
    except SyntaxError as exc:
        raise RuntimeError(f"the exported {main} does not compile: {exc}") from exc
    return {main: source, readme: _template("README.md.j2", _Text).render(**text)}


class _Code(str):
    """Python source written by pushpull: a literal (`repr`, or JSON in a string literal)."""


class _Text(str):
    """README text escaped for where it goes (Markdown, or one shell word)."""


def _template(name: str, allowed: type[str]) -> jinja2.Template:
    """The template `name`, rendering only numbers and `allowed` strings: any other value (text
    not escaped for the file) fails the export instead of being pasted in."""

    def only(value: object) -> object:
        if isinstance(value, allowed) or (
            isinstance(value, int | float) and not isinstance(value, bool)
        ):
            return value
        raise TypeError(f"{name}: a {type(value).__name__} value would be pasted in unescaped")

    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(TEMPLATES)),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        finalize=only,
    )
    return env.get_template(name)


def export(
    scenario: Scenario,
    out: Path,
    seed: int | None = None,
    steps: int | None = None,
    registry: Registry | None = None,
) -> list[Path]:
    """Write main.py and README.md into `out`; return their paths."""
    written = []
    for name, text in render(scenario, seed, steps, registry).items():
        path = Path(out) / name
        write_atomic(path, text.encode())
        written.append(path)
    return written
