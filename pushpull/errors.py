"""One exception root, `PushpullError`, carrying the command's exit code; and the problems of
users' files, each with its location (`SpecError`)."""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from dataclasses import dataclass

#: The longest problem message printed, in characters; a longer one is cut in the middle.
MESSAGE_LIMIT = 1000
#: The longest file name printed.
NAME_LIMIT = 300


def clip(text: str, limit: int = 80) -> str:
    """`text` if it is at most `limit` characters, else its start and end with the count cut."""
    text = str(text)
    if len(text) <= limit:
        return text
    cut = f" [... {len(text) - limit:,} characters ...] "
    keep = max(limit - len(cut), 2)
    return text[: keep - keep // 4] + cut + text[len(text) - keep // 4 :]


@dataclass(frozen=True)
class Problem:
    """One thing wrong in a user's file, at a line and column (1-based; 0 when unknown).

    The message and file name are bounded (`MESSAGE_LIMIT`, `NAME_LIMIT`): a value quoted
    from a hostile file cannot make a message of a megabyte.
    """

    file: str
    line: int
    col: int
    message: str

    def __post_init__(self) -> None:
        object.__setattr__(self, "file", clip(self.file, NAME_LIMIT))
        object.__setattr__(self, "message", clip(self.message, MESSAGE_LIMIT))

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.col}: error: {self.message}"


class PushpullError(Exception):
    """The root of pushpull's errors: the command line prints one as `pushpull: error: ...`
    (a `SpecError` as its problems) and exits with its `exit_code`.

    `exit_code` is 2 for a user's mistake in files or arguments, 1 for a run that failed.
    """

    exit_code: int = 2


class UsageError(PushpullError):
    """Arguments that cannot be used together or as given; the message says why."""

    exit_code = 2


class SpecError(PushpullError):
    """A user's file (mission, assemblage, scenario) is invalid; carries every problem found."""

    exit_code = 2

    def __init__(self, problems: Iterable[Problem]):
        self.problems = list(problems)
        super().__init__("\n".join(str(p) for p in self.problems))


def did_you_mean(name: str, choices: Iterable[str]) -> str:
    """A ' (did you mean X?)' suffix naming the closest choice, or a list of the choices."""
    choices = sorted(set(choices))
    if len(name) > 100:  # no name is that long; comparing would only cost time
        return ""
    close = difflib.get_close_matches(name, choices, n=1, cutoff=0.6)
    if close:
        return f" (did you mean '{close[0]}'?)"
    if choices:
        return f" (known: {', '.join(choices)})"
    return ""
