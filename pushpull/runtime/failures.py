"""What the runtime raises when the code of a behaviour or trigger fails, or returns what the
runtime cannot use: one error, naming the class, the distribution that provides it, where the
team uses it, the step and the cause.

Behaviours and triggers are code from installed distributions (docs/plugins.md). Every call
the runtime makes into them (construction, `reset`, each step's `__call__` or `kernel`, the
questions the runtime asks them when a run is set up) is made inside a `try`, which costs
nothing until something is raised; what is raised there, `SystemExit` included and only
`KeyboardInterrupt` left alone, becomes a `PluginFailure` (`contain`). Their results are
checked before the runtime uses them: on the numpy path, at every call, an array of the right
class, shape and dtype (`vectors_problem`, `truth_problem`: one comparison each); on the
scalar path, a kernel's list in full (`kernel_vectors_problem`, `kernel_truth_problem`) on
the calls that may be its first of the run, and its values where they are summed; on both,
finite sums (`blame` names the behaviour that returned NaN or infinity).
"""

from __future__ import annotations

import inspect
import math
import numbers
import weakref
from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING, Any, NoReturn

import numpy as np

from pushpull.behaviors.base import Behavior
from pushpull.errors import PushpullError, clip
from pushpull.escaping import printable
from pushpull.triggers import Combined, InScope, Trigger

if TYPE_CHECKING:
    from pushpull.runtime.team import Team


class BehaviorFailure(PushpullError, RuntimeError):
    """A behaviour returned NaN or infinite values, or the wrong shape."""

    exit_code = 1


class PluginFailure(BehaviorFailure):
    """The code of a behaviour or trigger (a plugin's, or a built-in's) raised, or returned
    what the runtime cannot use. The message names the class, its distribution, where the
    team uses it, the step, and the cause (an exception's type and message)."""

    exit_code = 1


#: The longest cause quoted from a plugin's exception, in characters.
CAUSE_LIMIT = 400

# id(class) -> (a weak reference to the class, "distribution version, module:attribute"): who
# provides each class the registry loaded (keyed by id, so that no plugin code runs to hash it).
_ORIGINS: dict[int, tuple[weakref.ref, str]] = {}


def note_origin(cls: type, provider: str, version: str, source: str) -> None:
    """Record which distribution provided `cls` (the registry calls this for every class it
    loads), so that a failure can name it."""
    try:
        ref = weakref.ref(cls)  # (an entry outliving its class matches no other: see origin_of)
    except TypeError:  # not weakly referable: not a class the runtime binds
        return
    _ORIGINS[id(cls)] = (ref, ", ".join(p for p in (f"{provider} {version}".strip(), source) if p))


def origin_of(cls: type) -> str:
    """'distribution version, module:attribute' of a class the registry loaded; else where
    the class is defined."""
    found = _ORIGINS.get(id(cls))
    if found is not None and found[0]() is cls:
        return found[1]
    return _source(cls)


def _source(cls: type) -> str:
    try:  # read from the type itself: no descriptor of a plugin's metaclass runs
        module = type.__dict__["__module__"].__get__(cls, type)
        name = type.__dict__["__qualname__"].__get__(cls, type)
        return f"{module}:{name}"
    except Exception:
        return "(unknown class)"


def raised(exc: BaseException) -> str:
    """'TypeError: message' of an exception raised by plugin code: printable and bounded, and
    never an error itself (a message whose `__str__` raises is said to be unprintable)."""
    name = _source(type(exc)).rpartition(":")[2]
    try:
        text = str(exc)
    except BaseException:  # its own __str__ failed (KeyboardInterrupt is caught by the caller)
        text = "(its message cannot be shown)"
    return clip(printable(f"{name}: {text}" if text else name), CAUSE_LIMIT)


# --- who and where ------------------------------------------------------------------------------
def leaves(expr: Any) -> list[Any]:
    """The registered triggers an expression is made of (through `any_of`/`all_of`/`not` and
    the scopes of sub-missions); a behaviour is its own leaf."""
    if isinstance(expr, Combined):
        return [leaf for child in expr.children for leaf in leaves(child)]
    if isinstance(expr, InScope):
        return leaves(expr.inner)
    return [expr]


def who(obj: Any) -> str:
    """'behaviour Spin (pushpull-spin 1.2, spin_plugin:Spin)': the class's kind, its name
    and its origin, read without running any of its code."""
    cls = obj if isinstance(obj, type) else type(obj)
    kind = "trigger" if issubclass(cls, Trigger) else "behaviour"
    name = inspect.getattr_static(cls, "name", None)
    if not isinstance(name, str):
        name = _source(cls).rpartition(":")[2]
    return f"{kind} {printable(name)} ({printable(origin_of(cls))})"


def where(team: Team | None, obj: Any) -> str:
    """Where the team uses `obj`: ' in assemblage A (role mark)', ' on the transition
    S -> T (role mark)', ' in the scenario's stop_when'; '' when it is not found."""
    if team is None:
        return ""
    places = []
    for role in team.roles:
        role_name = printable(role.name)
        if isinstance(obj, Behavior):
            names = [a.name for a in role.assemblages if any(b is obj for b in a.behaviors)]
            if names:
                plural = "s" if len(names) > 1 else ""
                shown = ", ".join(printable(n) for n in names)
                places.append(f"in assemblage{plural} {shown} (role {role_name})")
            continue
        first = role.first_state
        for t in role.transitions:
            if any(x is obj for x in (t.trigger, *leaves(t.trigger))):
                source = printable(role.state_names[t.source - first])
                target = printable(role.state_names[t.target - first])
                places.append(f"on the transition {source} -> {target} (role {role_name})")
    stop = team.stop_when
    if stop is not None and any(x is obj for x in (stop, *leaves(stop))):
        places.append("in the scenario's stop_when")
    if len(places) > 3:
        places = [*places[:3], f"and {len(places) - 3} more"]
    return (" " + "; ".join(places)) if places else ""


def culprit(candidates: Iterable[Any], exc: BaseException) -> tuple[Any, str] | None:
    """The candidate whose method raised `exc` (the outermost frame of its traceback whose
    `self` is one of them) and the method's name; None when no frame is one of theirs."""
    wanted = {id(c): c for c in candidates}
    tb = exc.__traceback__
    while tb is not None:
        frame = tb.tb_frame
        me = frame.f_locals.get("self")
        if id(me) in wanted and wanted[id(me)] is me:
            return me, frame.f_code.co_name
        tb = tb.tb_next
    return None


def everything(team: Team) -> list[Any]:
    """Every behaviour and registered trigger of the team."""
    out: list[Any] = [b for role in team.roles for a in role.assemblages for b in a.behaviors]
    for expr in team.triggers():
        out.extend(leaves(expr))
    return out


def failure(obj: Any, place: str, when: str, cause: str) -> PluginFailure:
    """The error for a failure of `obj` (a bound behaviour or trigger, or its class)."""
    return PluginFailure(f"{who(obj)}{place}, {when}: {cause}")


def contain(
    team: Team | None,
    obj: Any,
    exc: BaseException,
    when: str,
    action: str = "__call__",
    among: Iterable[Any] | None = None,
) -> NoReturn:
    """Raise the PluginFailure for `exc`, raised while the runtime called into `obj` (a
    behaviour or a trigger expression; or None, with `among` the objects it may have been).

    The one to blame is the object whose method the traceback passes through first (a leaf
    of an expression, say); `action` names the method called when no frame says. `when`:
    'at step 3', 'at reset', ... KeyboardInterrupt, and a PluginFailure already made, pass
    unchanged.
    """
    if isinstance(exc, KeyboardInterrupt | PluginFailure):
        raise exc
    try:
        pool = list(among) if among is not None else leaves(obj)
        found = culprit(pool, exc)
        if found is not None:
            obj, action = found
        elif len(pool) == 1:
            obj = pool[0]
        cause = f"{action} raised {raised(exc)}"
        if obj is None or isinstance(obj, Combined | InScope):
            names = "; ".join(who(leaf) for leaf in pool[:6])
            error = PluginFailure(f"one of {names}{where(team, obj)}, {when}: {cause}")
        else:
            error = failure(obj, where(team, obj), when, cause)
    except Exception:  # describing it must never be a second failure
        error = PluginFailure(f"a behaviour or trigger failed {when}: {raised(exc)}")
    raise error from exc


def guarded(
    team: Team | None, among: Iterable[Any], when: str, call: Callable[..., Any], *args: Any
) -> Any:
    """`call(*args)`, with what it raises contained (see `contain`; `among`: the behaviours
    and triggers whose code it runs), for calls made once a run or once a compile."""
    try:
        return call(*args)
    except BaseException as exc:
        contain(team, None, exc, when, among=list(among))


# --- results ----------------------------------------------------------------------------------
def _shape(shape: tuple) -> str:
    return "[" + ", ".join(str(s) for s in shape) + "]"


def array_problem(value: Any, shape: tuple, kind: str, what: str) -> str | None:
    """Why `value` is not an array of `shape` with dtype kind `kind` ('f': float, 'b': bool);
    None when it is one. `what` describes the axes."""
    want = f"a numpy array of shape {_shape(shape)} ({what}) of {_DTYPES[kind]}"
    if not isinstance(value, np.ndarray):
        return f"returned {a_class(value)}; it must return {want}"
    arr = np.ndarray.view(value, np.ndarray)
    if arr.shape != shape:
        return f"returned an array of shape {_shape(arr.shape)}; it must return {want}"
    if arr.dtype.kind != kind:
        return f"returned an array of dtype {printable(str(arr.dtype))}; it must return {want}"
    return None


_DTYPES = {"f": "floats", "b": "booleans"}


def a_class(value: Any) -> str:
    """'a list', 'an int': the class of a value, named without running any of its code."""
    name = _source(type(value)).rpartition(":")[2]
    return f"{'an' if name[:1].lower() in 'aeiou' else 'a'} {printable(name)}"


def vectors_problem(value: Any, shape: tuple) -> str | None:
    """Why `value` cannot be a behaviour's [B, n, 2] float result, or None."""
    return array_problem(value, shape, "f", "trials, robots, x and y")


def truth_problem(value: Any, shape: tuple) -> str | None:
    """Why `value` cannot be a trigger's [B, n] bool result, or None."""
    return array_problem(value, shape, "b", "trials, robots")


def kernel_vectors_problem(value: Any, n: int, by: str = "kernel ") -> str | None:
    """Why `value` cannot be a scalar kernel's result for `n` robots (a list of n (x, y)
    pairs of finite numbers), or None. `by`: what returned it, for the message."""
    if not isinstance(value, list | tuple):
        return f"{by}returned {a_class(value)}; it must return a list of {n} (x, y) pairs"
    if len(value) != n:
        return f"{by}returned {len(value)} values for {n} robots"
    for i, v in enumerate(value):
        if not isinstance(v, list | tuple) or len(v) != 2:
            return f"{by}returned {a_class(v)} for robot {i}; it must be an (x, y) pair"
        for c in v:
            if isinstance(c, bool) or not isinstance(c, numbers.Real):
                return f"{by}returned {a_class(c)} in robot {i}'s pair, not a number"
            if not math.isfinite(c):
                return f"{by}returned non-finite values (NaN or infinity; robot {i}: {c!r})"
    return None


def kernel_truth_problem(value: Any, n: int, by: str = "kernel ") -> str | None:
    """Why `value` cannot be a trigger kernel's result for `n` robots (a list of n bools)."""
    if not isinstance(value, list | tuple):
        return f"{by}returned {a_class(value)}; it must return a list of {n} bools"
    if len(value) != n:
        return f"{by}returned {len(value)} values for {n} robots"
    for i, v in enumerate(value):
        if not isinstance(v, bool | np.bool_):
            return f"{by}returned {a_class(v)} for robot {i}, not a bool"
    return None


def bad_result(team: Team | None, obj: Any, problem: str, when: str) -> NoReturn:
    """Raise the PluginFailure for a result the runtime cannot use."""
    raise failure(obj, where(team, obj), when, problem)


def blame(team: Team, computed: dict[int, Any], state: np.ndarray, step: int) -> NoReturn:
    """Raise the PluginFailure naming the first behaviour whose vectors this step (`computed`,
    by id() of the behaviour: arrays, or a kernel's lists) are not finite, in the assemblages
    that `state` [B, N] runs; or, when each is finite, the first assemblage run, whose sum
    overflowed."""
    when = f"at step {step}"
    running = []
    for role in team.roles:
        sl = role.agents
        if sl.stop == sl.start:
            continue
        runs = set(role.assemblage_of_state[state[:, sl] - role.first_state].ravel().tolist())
        for i, asm in enumerate(role.assemblages):
            if i not in runs:
                continue
            running.append((role, asm))
            for beh in asm.behaviors:
                vec = computed.get(id(beh))
                problem = None if vec is None else _values_problem(vec)
                if problem is not None:
                    bad_result(team, beh, problem, when)
    if running:
        role, asm = running[0]
        raise BehaviorFailure(
            f"assemblage {printable(asm.name)} (role {printable(role.name)}) summed to "
            f"non-finite values {when}: its behaviours' vectors or gains are too large"
        )
    raise BehaviorFailure(f"the summed vectors are not finite {when}")


def _values_problem(vec: Any) -> str | None:
    """What is wrong with one step's vectors of a behaviour (an array, or a kernel's list)
    that made the sum fail, or None."""
    if isinstance(vec, np.ndarray):
        if np.isfinite(vec).all():
            return None
        return "returned non-finite values (NaN or infinity)"
    return kernel_vectors_problem(vec, len(vec) if isinstance(vec, list | tuple) else 0, "")
