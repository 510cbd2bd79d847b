"""The paper's published results (pushpull/data/paper.yaml), loaded and checked."""

from __future__ import annotations

from functools import cache
from importlib import resources

from pydantic import BaseModel, ConfigDict, Field

from pushpull.errors import SpecError
from pushpull.spec.models import Origin, validate
from pushpull.spec.yamlio import load_text

_STRICT = ConfigDict(extra="forbid", strict=True, populate_by_name=True)


class TeamCounts(BaseModel):
    model_config = _STRICT
    pushers: int = Field(ge=0)
    shills: int = Field(ge=0)


class StepsCell(BaseModel):
    """Steps to bring every mark in: median, sd and number of trials where all arrived."""

    model_config = _STRICT
    median: float
    sd: float
    n: int = Field(ge=0)


class StepsTable(BaseModel):
    """One of Tables 3 and 4: 1 pusher with 1 shill against 1 pusher with 2 shills."""

    model_config = _STRICT
    one: StepsCell = Field(alias="1P1S")
    two: StepsCell = Field(alias="1P2S")
    U: float
    p: float


class Published(BaseModel):
    """Tables 1 to 4 of the paper and the findings its text reports."""

    model_config = _STRICT
    source: str
    trials: int
    step_limit: int
    obstacles: dict[str, str] = Field(description="label -> the paper's name of the environment")
    teams: dict[str, TeamCounts]
    #: marks -> obstacle -> team -> [mean, median, sd] (None where not printed)
    proportion: dict[str, dict[str, dict[str, list[float | None]]]]
    steps: dict[str, StepsTable]
    findings: dict[str, str]

    def cell(self, marks: int, obstacle: str, team: str) -> list[float | None] | None:
        """[mean, median, sd] of Table 1 or 2, or None when the paper has no such cell."""
        return self.proportion.get(str(marks), {}).get(obstacle, {}).get(team)


@cache
def published() -> Published:
    """The published values shipped with the package."""
    ref = resources.files("pushpull") / "data" / "paper.yaml"
    doc = load_text(ref.read_text(encoding="utf-8"), "pushpull/data/paper.yaml")
    problems: list = []
    out = validate(Published, doc.data, Origin(doc, ()), problems)
    if out is None:
        raise SpecError(problems)
    return out
