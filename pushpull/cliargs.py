"""What the `pushpull` commands share: argument types and the problem printer.

Kept small and free of heavy imports so that every command module can import it.
"""

from __future__ import annotations

import argparse
import sys

from pushpull.errors import SpecError


def print_problems(exc: SpecError, seen: set | None = None) -> None:
    """Print each problem once, in file and line order."""
    seen = set() if seen is None else seen
    for p in sorted(exc.problems, key=lambda p: (p.file, p.line, p.col)):
        if p not in seen:
            seen.add(p)
            print(p, file=sys.stderr)


def whole_number(minimum: int):
    """An argparse type: a whole number written in digits, at least `minimum`."""

    def parse(text: str) -> int:
        value = int(text) if text.isascii() and text.isdigit() else None
        if value is None or value < minimum:
            raise argparse.ArgumentTypeError(
                f"must be a whole number of at least {minimum} (got '{text}')"
            )
        return value

    return parse
