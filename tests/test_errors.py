"""One exception root: every public error derives from PushpullError, which carries the exit
code, and the command line prints each through one printer."""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import types

import pytest

import pushpull
from pushpull.cli import main as cli
from pushpull.errors import PushpullError, SpecError, UsageError
from pushpull.experiment.trials import ConditionFailed
from pushpull.spec.registry import UnknownName

#: Public errors not yet derived from PushpullError, by "module.Class" (none).
NOT_YET_ROOTED: set[str] = {"pushpull.targets.robotarium.drive.RpsMissing"}  # drive.py stands alone


def _modules() -> list[types.ModuleType]:
    names = [
        m.name
        for m in pkgutil.walk_packages(pushpull.__path__, prefix="pushpull.")
        if m.name != "pushpull.__main__"  # runs the command when imported
    ]
    return [importlib.import_module(name) for name in sorted(names)]


def _public_errors() -> list[type[BaseException]]:
    found = []
    for module in _modules():
        for name, obj in vars(module).items():
            if (
                inspect.isclass(obj)
                and issubclass(obj, Exception)
                and obj.__module__ == module.__name__
                and not name.startswith("_")
            ):
                found.append(obj)
    return found


def test_the_walk_finds_the_package_errors():
    names = {f"{e.__module__}.{e.__qualname__}" for e in _public_errors()}
    assert {
        "pushpull.errors.SpecError",
        "pushpull.experiment.store.StoreError",
        "pushpull.spec.registry.UnknownName",
        "pushpull.targets.robotarium.drive.RpsMissing",
    } <= names


def test_every_public_error_derives_from_the_root():
    unrooted = [
        f"{e.__module__}.{e.__qualname__}"
        for e in _public_errors()
        if not issubclass(e, PushpullError)
        and f"{e.__module__}.{e.__qualname__}" not in NOT_YET_ROOTED
    ]
    assert unrooted == []


def test_every_error_has_an_exit_code_of_1_or_2():
    for e in _public_errors():
        if issubclass(e, PushpullError):
            assert e.exit_code in (1, 2), e


def test_errors_keep_the_bases_code_catches_them_by():
    from pushpull.spec.registry import InvalidPlugin, NameClash
    from pushpull.targets.robotarium.drive import RpsMissing
    from pushpull.testing import ConformanceError

    assert issubclass(RpsMissing, ImportError)
    assert issubclass(InvalidPlugin, ValueError) and issubclass(NameClash, ValueError)
    assert issubclass(UnknownName, KeyError)
    assert issubclass(ConformanceError, AssertionError)


def _spy(monkeypatch) -> list[PushpullError]:
    seen: list[PushpullError] = []
    printer = cli.print_error

    def spy(exc: PushpullError) -> int:
        seen.append(exc)
        return printer(exc)

    monkeypatch.setattr(cli, "print_error", spy)
    return seen


def test_the_cli_prints_a_spec_error_through_the_printer(tmp_path, monkeypatch, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("role: [1\n")
    seen = _spy(monkeypatch)
    assert cli.main(["mission", "run", str(bad)]) == 2
    err = capsys.readouterr().err
    assert [type(e) for e in seen] == [SpecError]
    assert f"{bad}:2:1: error: invalid YAML" in err
    assert "pushpull: error:" not in err and "Traceback" not in err


def test_the_cli_prints_a_usage_error_through_the_printer(tmp_path, monkeypatch, capsys):
    seen = _spy(monkeypatch)
    argv = ["trace", "plot", str(tmp_path), "-o", str(tmp_path / "x.png"), "--steps", "100"]
    assert cli.main(argv) == 2
    assert [type(e) for e in seen] == [UsageError]
    assert capsys.readouterr().err == (
        "pushpull: error: --steps chooses the steps of --vectors ROBOT\n"
    )
    assert not (tmp_path / "x.png").exists()


@pytest.mark.parametrize(
    "exc, line, code",
    [
        (UsageError("--x needs --y"), "pushpull: error: --x needs --y", 2),
        (ConditionFailed("a behaviour failed"), "pushpull: error: a behaviour failed", 1),
        # A KeyError, whose str() quotes the message: printed unquoted.
        (
            UnknownName("behavior 'Nope' is unknown"),
            "pushpull: error: behavior 'Nope' is unknown",
            2,
        ),
    ],
)
def test_the_printer_prints_one_line_and_returns_the_exit_code(exc, line, code, capsys):
    assert cli.print_error(exc) == code
    assert capsys.readouterr().err == line + "\n"
