"""One exception root, `PushpullError`, carrying the command's exit code; and the problems of
users' files, each with its location (`SpecError`).

A problem's text is safe to print: its file name and message are shown through
`pushpull.escaping.printable`, so a name quoted from a hostile file cannot send a terminal an
escape sequence, reorder the line or hide a character. A name that differs from a known one only
by characters a reader cannot see or tell apart is said to (`did_you_mean`).
"""

from __future__ import annotations

import difflib
import unicodedata
from collections.abc import Iterable
from dataclasses import dataclass

from pushpull.escaping import confusable_skeleton, printable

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
    from a hostile file cannot make a message of a megabyte. They are kept as given and shown
    (`str`) through `printable`: control, bidirectional and invisible characters escaped.
    """

    file: str
    line: int
    col: int
    message: str

    def __post_init__(self) -> None:
        object.__setattr__(self, "file", clip(self.file, NAME_LIMIT))
        object.__setattr__(self, "message", clip(self.message, MESSAGE_LIMIT))

    def __str__(self) -> str:
        # Escaped, then bounded again: an escape is longer than the character it shows.
        file = clip(printable(self.file), NAME_LIMIT)
        message = clip(printable(self.message), MESSAGE_LIMIT)
        return f"{file}:{self.line}:{self.col}: error: {message}"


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
    """A ' (did you mean X?)' suffix naming the closest choice, or a list of the choices.

    A name that reads like a choice but is not it (a Greek omicron for an o, a zero-width
    space, a full-width letter: `confusable_skeleton` equal) gets
    " (it looks like 'Goal' but differs in U+03BF GREEK SMALL LETTER OMICRON)" instead.
    """
    choices = sorted(set(choices))
    if len(name) > 100:  # no name is that long; comparing would only cost time
        return ""
    look = _looks_like(name, choices)
    if look:
        return look
    close = difflib.get_close_matches(name, choices, n=1, cutoff=0.6)
    if close:
        return f" (did you mean '{close[0]}'?)"
    if choices:
        return f" (known: {', '.join(choices)})"
    return ""


#: The most differing characters a look-alike hint names.
_MOST_NAMED = 4


def _looks_like(name: str, choices: list[str]) -> str:
    """The look-alike hint for `name` among `choices`, or '' (none alike, or only in case)."""
    skeleton = confusable_skeleton(name)
    for known in choices:
        if known == name or confusable_skeleton(known) != skeleton:
            continue
        differ = _differing(name, known)
        if not differ:
            continue  # they differ in case only: a plain "did you mean"
        named = ", ".join(
            f"U+{ord(ch):04X} {unicodedata.name(ch, 'an unnamed character')}"
            for ch in differ[:_MOST_NAMED]
        )
        more = f" and {len(differ) - _MOST_NAMED} more" if len(differ) > _MOST_NAMED else ""
        return f" (it looks like '{known}' but differs in {named}{more})"
    return ""


def _differing(name: str, known: str) -> list[str]:
    """The characters one of two look-alike names holds and the other does not, leaving out
    differences of case; the unusual ones (not ASCII) only, where there are any."""
    out = []
    for ch in dict.fromkeys(name + known):  # each character once, in order
        if (ch in name) == (ch in known):
            continue
        other = known if ch in name else name
        if any(o != ch and o.casefold() == ch.casefold() for o in other):
            continue  # the other name has it in another case
        out.append(ch)
    unusual = [ch for ch in out if not ch.isascii()]
    return unusual or out
