"""What the `pushpull` commands share: argument types and the problem printer.

Kept small and free of heavy imports so that every command module can import it.
"""

from __future__ import annotations

import argparse
import sys

from pushpull.errors import SpecError, clip
from pushpull.escaping import printable

#: The most problems printed for one error: past that, a count.
MAX_PROBLEMS = 50


def print_problems(exc: SpecError, seen: set | None = None) -> None:
    """Print each problem once, in file and line order; past `MAX_PROBLEMS`, how many more."""
    seen = set() if seen is None else seen
    fresh = [
        p
        for p in sorted(set(exc.problems), key=lambda p: (p.file, p.line, p.col, p.message))
        if p not in seen
    ]
    seen.update(fresh)
    for p in fresh[:MAX_PROBLEMS]:
        print(p, file=sys.stderr)
    if len(fresh) > MAX_PROBLEMS:
        print(f"pushpull: {len(fresh) - MAX_PROBLEMS} more problems not shown", file=sys.stderr)


class Parser(argparse.ArgumentParser):
    """An argument parser whose error messages are bounded and safe to print: a huge argument
    is not echoed, and one holding control characters is shown escaped (`printable`)."""

    def error(self, message: str):
        super().error(printable(clip(message, 500)))


def add_force(p: argparse.ArgumentParser, what: str) -> None:
    """The `--force` of a command that writes `what`: without it an existing file is kept."""
    p.add_argument("--force", action="store_true", help=f"replace {what} if it exists")


def whole_number(minimum: int):
    """An argparse type: a whole number written in digits, at least `minimum`."""

    def parse(text: str) -> int:
        digits = text.isascii() and text.isdigit() and len(text) <= 18
        value = int(text) if digits else None
        if value is None or value < minimum:
            raise argparse.ArgumentTypeError(
                f"must be a whole number of at least {minimum}, of at most 18 digits "
                f"(got '{clip(text, 40)}')"
            )
        return value

    return parse


def number_list(text: str) -> list[int]:
    """An argparse type: whole numbers separated by commas ('100,400'), sorted, each once."""
    parts = [p.strip() for p in text.split(",")]
    if not all(p.isascii() and p.isdigit() for p in parts):
        raise argparse.ArgumentTypeError(
            f"'{text}' is not a list of whole numbers like 100,400,800"
        )
    return sorted({int(p) for p in parts})


def robot_list(text: str) -> str | list[int]:
    """An argparse type for choosing robots: 'all', 'none' (an empty list) or numbers '0,3'."""
    word = text.strip().lower()
    if word in ("all", "none"):
        return "all" if word == "all" else []
    try:
        return number_list(word)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(
            f"'{text}' is not a choice of robots; write all, none, or robot numbers like 0,3,5"
        ) from None
