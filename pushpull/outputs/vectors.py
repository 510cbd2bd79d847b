"""Why a robot moved: each behaviour's weighted vector and their sum, step by step.

A run records them when asked (`Runtime.run(..., vectors=[agents])`); `mission run --out DIR`
writes them to `DIR/vectors.npz` beside trace.csv. The layout (see docs/watching.md):

- `terms`: one column per (role, assemblage, term) of the team, in mission and file order;
  a term is named `role.assemblage.label`, the label being the assemblage file's `label` (or
  the behaviour's name), made unique within its assemblage with a `#2`, `#3`, ... suffix.
- `values[t, r, k]`: term k's vector times its gain, for recorded robot `agents[r]`, computed
  at step t (from the positions at t, in the state the robot acts in at t); zero where the
  term's assemblage is not the one the robot runs. Shape [steps, robots, terms, 2].
- `total[t, r]`: the sum of the robot's terms at t, the vector that the motion settings turn
  into that step's displacement. Shape [steps, robots, 2]. The last step has no motion: zeros.
- `assemblages[role][state]`: the assemblage each state runs, so that a reader can tell a
  term that pulled with zero force (it counts) from a term of another state (it does not).
"""

from __future__ import annotations

import io
import json
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pushpull.errors import Problem, SpecError
from pushpull.spec.reading import DATA_LIMIT, read_bytes

FILE = "vectors.npz"
FORMAT = 1
# `mission run` records every robot's vectors by default up to this many robots (beyond it,
# every robot's every term at every step grows to hundreds of MB; choose robots instead).
DEFAULT_ROBOTS = 50
# Arrow colours by term label (the same in the replay page and `trace plot --vectors`): apart
# from the role colours of pushpull.views.style, and told apart by colour-blind readers first.
TERM_COLORS = (
    "#e69f00",
    "#56b4e9",
    "#cc79a7",
    "#7f7f7f",
    "#d55e00",
    "#0072b2",
    "#009e73",
    "#9467bd",
    "#bcbd22",
    "#17becf",
    "#e377c2",
    "#8c564b",
)
SUM_COLOR = "#111111"


@dataclass(frozen=True)
class Term:
    """One weighted behaviour of an assemblage, as a column of the recorded vectors."""

    role: str
    assemblage: str
    label: str  # unique within the assemblage
    behavior: str
    gain: float

    @property
    def name(self) -> str:
        return f"{self.role}.{self.assemblage}.{self.label}"


def team_terms(team) -> list[Term]:
    """Every term of every role's assemblages: the term axis of the recorded vectors."""
    out: list[Term] = []
    for role in team.roles:
        for asm in role.assemblages:
            seen: dict[str, int] = {}
            for label, gain, beh in zip(asm.labels, asm.gains, asm.behaviors, strict=True):
                seen[label] = seen.get(label, 0) + 1
                unique = label if seen[label] == 1 else f"{label}#{seen[label]}"
                out.append(Term(role.name, asm.name, unique, beh.name, float(gain)))
    return out


def term_colors(terms: Sequence[Term]) -> dict[str, str]:
    """A colour for each term label, in order of first use (one label, one colour everywhere)."""
    out: dict[str, str] = {}
    for t in terms:
        if t.label not in out:
            k = len(out)
            out[t.label] = TERM_COLORS[k % len(TERM_COLORS)]
    return out


def team_assemblages(team) -> dict[str, dict[str, str]]:
    """Role -> state -> the assemblage the state runs."""
    return {
        role.name: {
            s: role.assemblages[int(role.assemblage_of_state[i])].name
            for i, s in enumerate(role.state_names)
        }
        for role in team.roles
    }


@dataclass
class Vectors:
    """The recorded vectors of some robots over one trial (layout in the module's docstring)."""

    agents: np.ndarray  # [R] agent indices
    terms: list[Term]  # [K]
    values: np.ndarray  # [T, R, K, 2]
    total: np.ndarray  # [T, R, 2]
    assemblages: dict[str, dict[str, str]]

    def row(self, agent: int) -> int:
        """The index of `agent` on the robots axis; KeyError when it was not recorded."""
        hits = np.flatnonzero(self.agents == agent)
        if not len(hits):
            raise KeyError(agent)
        return int(hits[0])

    def columns(self, role: str, state: str) -> list[int]:
        """The term columns a robot of `role` sums while in `state`."""
        asm = self.assemblages[role][state]
        return [k for k, t in enumerate(self.terms) if t.role == role and t.assemblage == asm]

    def to_bytes(self) -> bytes:
        """The .npz file's bytes (compressed; no pickled objects, so any numpy can read it)."""
        meta = {
            "format": FORMAT,
            "terms": [
                {
                    "name": t.name,
                    "role": t.role,
                    "assemblage": t.assemblage,
                    "label": t.label,
                    "behavior": t.behavior,
                    "gain": t.gain,
                }
                for t in self.terms
            ],
            "assemblages": self.assemblages,
        }
        buf = io.BytesIO()
        np.savez_compressed(
            buf,
            meta=np.array(json.dumps(meta)),
            agents=np.asarray(self.agents, dtype=np.int64),
            values=np.asarray(self.values, dtype=np.float32),
            total=np.asarray(self.total, dtype=np.float32),
        )
        return buf.getvalue()

    @classmethod
    def load(cls, path: str | Path, n_steps: int, n_agents: int) -> Vectors:
        """Read a vectors.npz written with a trace of `n_steps` steps and `n_agents` robots."""
        name = str(path)

        def bad(message: str) -> SpecError:
            hint = "; write the run again with 'pushpull mission run --out DIR'"
            return SpecError([Problem(name, 0, 0, message + hint)])

        try:
            raw = io.BytesIO(read_bytes(path, DATA_LIMIT, "vectors.npz"))
            with np.load(raw, allow_pickle=False) as z:
                arrays = {k: z[k] for k in ("meta", "agents", "values", "total") if k in z.files}
        except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
            raise bad(f"not a vectors file ({exc})") from None
        missing = [k for k in ("meta", "agents", "values", "total") if k not in arrays]
        if missing:
            raise bad("no " + ", ".join(missing) + " array in the file")
        try:
            meta = json.loads(str(arrays["meta"]))
            terms = [
                Term(t["role"], t["assemblage"], t["label"], t["behavior"], float(t["gain"]))
                for t in meta["terms"]
            ]
            assemblages = {
                str(r): {str(s): str(a) for s, a in m.items()}
                for r, m in meta["assemblages"].items()
            }
        except (ValueError, KeyError, TypeError, AttributeError) as exc:
            raise bad(f"its description (meta) is not readable ({exc!r})") from None
        if meta.get("format") != FORMAT:
            raise bad(f"format {meta.get('format')!r}, this version reads format {FORMAT}")
        agents, values, total = arrays["agents"], arrays["values"], arrays["total"]
        r, k = len(agents), len(terms)
        if agents.ndim != 1 or not np.issubdtype(agents.dtype, np.integer):
            raise bad("agents must be a list of robot numbers")
        if len(set(agents.tolist())) != r or (
            r and not 0 <= agents.min() <= agents.max() < n_agents
        ):
            raise bad(f"agents must be distinct robot numbers from 0 to {n_agents - 1}")
        if values.shape != (n_steps, r, k, 2):
            raise bad(f"values has shape {values.shape}, expected {(n_steps, r, k, 2)}")
        if total.shape != (n_steps, r, 2):
            raise bad(f"total has shape {total.shape}, expected {(n_steps, r, 2)}")
        if not (np.isfinite(values).all() and np.isfinite(total).all()):
            raise bad("values and total must be finite numbers")
        return cls(agents, terms, values.astype(float), total.astype(float), assemblages)

    @classmethod
    def from_run(cls, team, result, trial: int = 0) -> Vectors | None:
        """The vectors of one trial of a run, or None when the run did not record them."""
        if result.trace_terms is None or result.trace_total is None:
            return None
        return cls(
            agents=np.asarray(result.vector_agents, dtype=np.int64),
            terms=team_terms(team),
            values=np.asarray(result.trace_terms[:, trial], dtype=float),
            total=np.asarray(result.trace_total[:, trial], dtype=float),
            assemblages=team_assemblages(team),
        )


def check_robots(robots: Sequence[int], n_agents: int, what: str = "--vectors") -> None:
    """ValueError naming the first robot number that is not in a team of `n_agents`."""
    wrong = [i for i in robots if not 0 <= i < n_agents]
    if wrong:
        raise ValueError(
            f"{what}: no robot {wrong[0]} in this team (robots are numbered 0 to {n_agents - 1})"
        )


__all__ = [
    "FILE",
    "Term",
    "Vectors",
    "check_robots",
    "team_assemblages",
    "team_terms",
    "term_colors",
]
