"""The worst case over the joint ranges, found by a search rather than read off a sample.

"What is the largest sag (or residual, or holding torque) anywhere in the workspace under
this load?" A random study's largest value answers it from below: its poses fall near
the worst pose, rarely on it. :func:`search` looks for the maximum itself:

1. a quasi-random sample of the joint ranges (a scrambled Halton sequence, seeded), and
   any poses the caller already knows the values of (a sweep's own);
2. from its best few poses, far enough apart to lie on different slopes, a bounded local
   refinement: at every iteration each start probes one step up and down every joint
   (a pattern that also gives the gradient and each joint's curvature by central
   differences), then a ladder of steps along that gradient and towards the top of each
   joint's parabola, clipped to the joint ranges; it moves to the best pose probed if
   that one is higher, else halves its step. The probes of every start go
   through the engine's batch path in one call per phase, so an iteration costs what a
   few hundred poses of a study cost.

The search only ever moves uphill from poses of the sample, so its answer is never below
the sample's best (it checks so). A start stops when its step is below :data:`LAST_STEP`
of the joint ranges or its value has stopped rising (:data:`VALUE_TOLERANCE`); the search
when every start has, or after ``max_iterations``.

What can be searched is a small registry of quantity kinds (:data:`KINDS`), each named
as ``--of`` names it: ``deviation``, ``residual:METHOD``, ``torque:JOINT`` and
``utilisation:LINK`` (the link's largest stress over its yield strength,
:mod:`boomkit.stress`; refused in words for a link without ``W`` or ``f_y``).
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from boomkit.compensation import METHODS, compensate_batch
from boomkit.defaults import MAX_SAMPLES, SAMPLES, STARTS
from boomkit.deflection import Engine
from boomkit.errors import BoomkitError
from boomkit.states import BatchState
from boomkit.stress import stressed, utilisations

__all__ = [
    "KINDS",
    "LAST_STEP",
    "MAX_ITERATIONS",
    "MAX_SAMPLES",
    "SAMPLES",
    "STARTS",
    "Kind",
    "Leaders",
    "Quantity",
    "QuantityError",
    "Worst",
    "bounds",
    "quantity",
    "register",
    "search",
]

#: Most refinement iterations: far more than the search takes on the bundled booms
#: (30–80), a bound on the time of one that creeps along a flat ridge.
MAX_ITERATIONS = 300
#: First pattern step of a start, as a fraction of every joint's range.
FIRST_STEP = 1.0 / 32.0
#: A start stops once its step is below this fraction of the ranges (1e-9 of a 720°
#: slew range is 1.3e-8 rad): the value is then known far better than the model is.
LAST_STEP = 1e-9
#: Fractions of the step to the top of every joint's parabola tried at once.
NEWTON = np.array([2.0, 1.0, 0.5, 0.25])
#: A start also stops once its value rose by less than this fraction in the last
#: :data:`PATIENCE` iterations: along a kink (a residual where a compensation is clamped)
#: the pattern would otherwise creep on by ever smaller gains.
VALUE_TOLERANCE = 1e-10
#: Iterations between the checks of :data:`VALUE_TOLERANCE`.
PATIENCE = 10
#: Gradient steps tried at once, as fractions of a start's trust length.
LADDER = 2.0 ** -np.arange(7)
#: Starts closer than this (the largest joint difference, as a fraction of its range)
#: to a better one are skipped while distant ones are left: two starts on one slope
#: would climb to one top.
SPREAD = 0.1
#: Most poses evaluated in one call to the engine (memory stays bounded).
BATCH = 8192
#: A joint this close to a limit, as a fraction of its range, is at it.
AT_LIMIT = 1e-7


class QuantityError(BoomkitError):
    """``--of`` (``of=``) names no quantity that can be searched.

    Attributes:
        given: what was given.
        valid: the quantities that could be, as they are written.
    """

    def __init__(self, given: str, reason: str, valid: Sequence[str]) -> None:
        self.given = given
        self.valid = tuple(valid)
        super().__init__(f"--of {given!r}: {reason}; use {', '.join(self.valid)}")


class HasJoints(Protocol):
    """What naming a quantity needs of a :class:`boomkit.Boom`."""

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the joints of q."""
        ...

    @property
    def boom_model(self) -> Any:
        """The loaded model (its prismatic joints, its links)."""
        ...


#: A quantity's values at the poses of a state: (engine, q (n, nv), state) → (n,).
Values = Callable[[Engine, np.ndarray, BatchState], np.ndarray]


@dataclass(frozen=True)
class Quantity:
    """One quantity the search maximises over the joint ranges.

    Attributes:
        name: as ``--of`` names it (``deviation``, ``residual:paper``, ``torque:j1``).
        unit: its SI unit as printed (``m``, ``N·m``, ``N``; ``1`` for a ratio).
        key: the unit as a JSON key's suffix (``m``, ``Nm``, ``N``, ``ratio``).
        description: what it is, in a few words.
        values: its value at every pose of a state.
    """

    name: str
    unit: str
    key: str
    description: str
    values: Values = field(repr=False, compare=False)


@dataclass(frozen=True)
class Kind:
    """A kind of quantity: ``NAME``, or ``NAME:ARGUMENT`` for one of many.

    Attributes:
        name: the kind's name.
        argument: what follows the colon (``METHOD``, ``JOINT``, ``LINK``), or ``None``.
        choices: the arguments valid on a boom.
        make: the quantity of an argument (``None`` without one) on a boom; ``None``
            for a kind not supported yet.
        refusal: why the kind cannot be searched yet (then ``make`` is ``None``).
    """

    name: str
    argument: str | None
    choices: Callable[[HasJoints], Sequence[str]]
    make: Callable[[HasJoints, str | None], Quantity] | None
    refusal: str = ""

    def written(self, boom: HasJoints) -> str:
        """How the kind is written, its arguments on ``boom`` named."""
        if self.argument is None:
            return self.name
        return f"{self.name}:{self.argument} ({'|'.join(self.choices(boom))})"


#: The kinds of quantity, by name (:func:`register` adds one).
KINDS: dict[str, Kind] = {}


def register(kind: Kind) -> Kind:
    """Add a kind of quantity to :data:`KINDS` (the one place ``--of`` looks)."""
    KINDS[kind.name] = kind
    return kind


def _deviation(engine: Engine, q: np.ndarray, state: BatchState) -> np.ndarray:
    return state.deviation


register(
    Kind(
        "deviation",
        None,
        lambda boom: (),
        lambda boom, arg: Quantity(
            "deviation", "m", "m", "endpoint deviation |deflected − rigid|", _deviation
        ),
    )
)


def _residual(method: str) -> Values:
    def values(engine: Engine, q: np.ndarray, state: BatchState) -> np.ndarray:
        return compensate_batch(engine, q, method, target=state).residual

    return values


#: Methods whose residual is searched (``none`` leaves the whole deviation).
RESIDUAL_METHODS = tuple(m for m in METHODS if m != "none")

register(
    Kind(
        "residual",
        "METHOD",
        lambda boom: RESIDUAL_METHODS,
        lambda boom, method: Quantity(
            f"residual:{method}",
            "m",
            "m",
            f"residual of the {method} compensation |compensated − target|",
            _residual(str(method)),
        ),
    )
)


def _torque(index: int) -> Values:
    def values(engine: Engine, q: np.ndarray, state: BatchState) -> np.ndarray:
        return np.abs(state.static_torque[:, index])

    return values


def _joint_index(boom: HasJoints, name: str) -> int:
    names = list(boom.joint_names)
    if name in names:
        return names.index(name)
    return int(name[1:])  # qK, checked by the caller


def _make_torque(boom: HasJoints, joint: str | None) -> Quantity:
    index = _joint_index(boom, str(joint))
    name = boom.joint_names[index]
    prismatic = bool(boom.boom_model.prismatic[index])
    unit, key = ("N", "N") if prismatic else ("N·m", "Nm")
    what = "force" if prismatic else "torque"
    return Quantity(
        f"torque:{name}",
        unit,
        key,
        f"|holding {what}| of joint {name} (gravity and external loads)",
        _torque(index),
    )


register(Kind("torque", "JOINT", lambda boom: boom.joint_names, _make_torque))


def _utilisation(index: int) -> Values:
    def values(engine: Engine, q: np.ndarray, state: BatchState) -> np.ndarray:
        return utilisations(engine, state, [index])[:, 0]

    return values


def _make_utilisation(boom: HasJoints, link: str | None) -> Quantity:
    links = boom.boom_model.flex_links
    index = next(k for k, f in enumerate(links) if f.name == link)
    spec = links[index].spec
    missing = [
        what
        for what, given in (
            ("its section modulus W", stressed(spec)),
            ("its yield strength f_y", spec.f_y is not None),
        )
        if not given
    ]
    if missing:
        raise QuantityError(
            f"utilisation:{link}",
            f"link '{link}' gives no {' and no '.join(m.removeprefix('its ') for m in missing)} "
            'in its <beam> (W="m³" f_y="Pa"), which its utilisation needs',
            [k.written(boom) for k in KINDS.values() if k.make is not None],
        )
    return Quantity(
        f"utilisation:{link}",
        "1",
        "ratio",
        f"utilisation of link {link} (largest |N|/A + |M|/W + |M_lateral|/W_lateral over f_y)",
        _utilisation(index),
    )


register(
    Kind(
        "utilisation",
        "LINK",
        lambda boom: tuple(f.name for f in boom.boom_model.flex_links),
        _make_utilisation,
    )
)


def quantity(boom: HasJoints, text: object) -> Quantity:
    """The quantity ``text`` names on ``boom`` (``deviation``, ``torque:j1``, …).

    A joint is named by its name or its index in q (``q1``).

    Raises:
        QuantityError: an unknown kind, or an argument the kind does not take (naming
            the valid ones), or a kind not supported yet (saying why).
    """
    text = str(text).strip()
    valid = [k.written(boom) for k in KINDS.values() if k.make is not None]
    name, colon, argument = text.partition(":")
    kind = KINDS.get(name.strip())
    if kind is None:
        raise QuantityError(text, "unknown quantity", valid)
    if kind.make is None:
        raise QuantityError(text, kind.refusal, valid)
    arg = argument.strip() if colon else None
    if kind.argument is None:
        if colon:
            raise QuantityError(text, f"{kind.name} takes no ':{argument}'", valid)
        return kind.make(boom, None)
    choices = list(kind.choices(boom))
    if arg is None or not arg:
        raise QuantityError(
            text, f"{kind.name} needs a {kind.argument.lower()}: {kind.name}:{choices[0]}", valid
        )
    known = arg in choices or (
        kind.argument == "JOINT"
        and re.fullmatch(r"q\d+", arg) is not None
        and int(arg[1:]) < len(choices)
    )
    if not known:
        raise QuantityError(
            text,
            f"unknown {kind.argument.lower()} '{arg}'; the {kind.argument.lower()}s are "
            f"{', '.join(choices)}",
            valid,
        )
    return kind.make(boom, arg)


@dataclass(frozen=True)
class Worst:
    """The largest value of a quantity over the joint ranges, and how it was found.

    Attributes:
        quantity: what was searched, as ``--of`` names it.
        unit: the value's SI unit (``m``, ``N·m``, ``N``).
        key: the unit as a JSON key's suffix.
        description: the quantity in words.
        value: the largest value found [unit].
        q: the pose it is found at [rad] ([m] for prismatic joints), (nv,).
        joint_names: the joints of ``q``.
        at_limit: the joints at a limit of their range at ``q`` (none: an interior
            optimum).
        sample_value: the best value of the sample it started from [unit].
        sample_q: the pose of that value, (nv,).
        samples: poses of the sample (the quasi-random ones and those given).
        starts: poses of the sample refined.
        iterations: refinement iterations (the most any start took).
        evaluations: poses evaluated in all, the sample's included.
        seconds: wall time of the search [s].
        seed: the quasi-random sample's seed.
        theory: ``linear`` or ``second-order``.
        load: the load case in words.
    """

    quantity: str
    unit: str
    key: str
    description: str
    value: float
    q: np.ndarray
    joint_names: tuple[str, ...]
    at_limit: tuple[str, ...]
    sample_value: float
    sample_q: np.ndarray
    samples: int
    starts: int
    iterations: int
    evaluations: int
    seconds: float
    seed: int
    theory: str
    load: str

    @property
    def interior(self) -> bool:
        """No joint is at a limit of its range at the worst pose."""
        return not self.at_limit

    @property
    def gain(self) -> float:
        """What the search added to the sample's best [unit] (never negative)."""
        return self.value - self.sample_value

    def to_dict(self) -> dict[str, object]:
        """The JSON form: SI units, named in the keys (q in radians, metres if prismatic)."""
        return {
            "of": self.quantity,
            "description": self.description,
            f"value_{self.key}": self.value,
            "joints": list(self.joint_names),
            "q_rad": self.q.tolist(),
            "at_limit": list(self.at_limit),
            "interior": self.interior,
            "theory": self.theory,
            "load": self.load,
            "sample": {
                "poses": self.samples,
                "seed": self.seed,
                f"best_value_{self.key}": self.sample_value,
                "best_q_rad": self.sample_q.tolist(),
            },
            "search": {
                "starts": self.starts,
                "iterations": self.iterations,
                "evaluations": self.evaluations,
                "seconds": self.seconds,
            },
        }


def bounds(lower: np.ndarray, upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The search's box: the joint ranges, [−π, π] where a joint has none (as a study's)."""
    low = np.where(np.isfinite(lower), lower, -np.pi)
    high = np.where(np.isfinite(upper), upper, np.pi)
    return low.astype(float), high.astype(float)


def _primes(count: int) -> list[int]:
    """The first ``count`` primes."""
    out: list[int] = []
    k = 2
    while len(out) < count:
        if all(k % p for p in out):
            out.append(k)
        k += 1
    return out


def halton(count: int, dimension: int, seed: int) -> np.ndarray:
    """``count`` points of a scrambled Halton sequence in the unit cube, (count, dimension).

    Each dimension's digits (base the dimension's prime) are permuted at random, one
    permutation per digit, seeded: the points keep the sequence's even spread, and the
    corner the plain sequence starts at is not over-represented. (scipy.stats.qmc does
    the same, but importing it takes longer than the search.)
    """
    rng = np.random.default_rng(seed)
    out = np.zeros((count, dimension))
    index = np.arange(1, count + 1, dtype=np.int64)
    for j, base in enumerate(_primes(dimension)):
        digits = math.ceil(53 * math.log(2) / math.log(base))  # to the last bit of a float
        n, scale = index.copy(), 1.0 / base
        for _ in range(digits):
            out[:, j] += rng.permutation(base)[n % base] * scale
            n //= base
            scale /= base
    return np.minimum(out, np.nextafter(1.0, 0.0))


class Leaders:
    """The best few poses of each of several quantities seen so far, in bounded memory.

    What a caller that evaluates poses itself (a sweep, block by block) hands
    :func:`search` as ``known``, instead of every pose.

    Args:
        quantities: how many quantities (columns of the values).
        keep: poses kept per quantity.
    """

    def __init__(self, quantities: int, keep: int = 16 * STARTS) -> None:
        self.keep = keep
        self.count = 0
        self.q: np.ndarray | None = None
        self.values = np.zeros((0, quantities))

    def add(self, q: np.ndarray, values: np.ndarray) -> None:
        """Poses ``q`` (n, nv) and their values (n, quantities)."""
        self.count += q.shape[0]
        both_q = q if self.q is None else np.concatenate([self.q, q])
        both = np.concatenate([self.values, values])
        keep: set[int] = set()
        for c in range(both.shape[1]):
            column = np.where(np.isfinite(both[:, c]), both[:, c], -np.inf)
            top = np.argsort(-column, kind="stable")[: self.keep]
            keep.update(top.tolist())
        rows = np.array(sorted(keep), dtype=np.int64)
        self.q, self.values = both_q[rows], both[rows]


def _pick(u: np.ndarray, values: np.ndarray, count: int) -> np.ndarray:
    """Indices of up to ``count`` best poses, skipping ones near a better pick."""
    order = np.argsort(-values, kind="stable")
    order = order[np.isfinite(values[order])]
    chosen: list[int] = []
    for i in order[: 64 * count].tolist():
        if all(np.abs(u[i] - u[j]).max() > SPREAD for j in chosen):
            chosen.append(i)
            if len(chosen) == count:
                break
    # Fewer distinct slopes than starts: the best of the rest too.
    for i in order.tolist():
        if len(chosen) == count:
            break
        if i not in chosen:
            chosen.append(i)
    return np.array(chosen, dtype=np.int64)


class _Evaluator:
    """Values of the quantities at poses of the unit box, counted, in bounded batches."""

    def __init__(
        self,
        engine: Engine,
        quantities: Sequence[Quantity],
        low: np.ndarray,
        high: np.ndarray,
        allow_large_deflection: bool,
    ) -> None:
        self.engine = engine
        self.quantities = quantities
        self.low, self.high, self.span = low, high, high - low
        self.check = not allow_large_deflection
        self.evaluations = 0

    def at(self, q: np.ndarray, column: np.ndarray | None = None) -> np.ndarray:
        """Values at joint values ``q`` (n, nv), (n, quantities).

        With ``column`` (n,), each pose's own quantity only, (n,).
        """
        shape = (q.shape[0], len(self.quantities)) if column is None else (q.shape[0],)
        out = np.empty(shape)
        for start in range(0, q.shape[0], BATCH):
            block = q[start : start + BATCH]
            state = self.engine.evaluate(block, skip_implausible=self.check)
            # A pose a cylinder cannot hold is no candidate (NaN): the search does not
            # climb into dead centre, and one such pose does not stop it.
            unheld = state.dead_centre
            if self.check:
                bad = state.implausible() & ~unheld
                if bad.any():
                    # The study's pipeline (the Dask client with it) loads only here:
                    # importing boomkit.boom, which imports this module, stays quick.
                    from boomkit.pipeline import implausible_error

                    i = int(np.flatnonzero(bad)[0])
                    # Named by its number among the poses the search evaluated.
                    raise implausible_error(state, i, self.evaluations + start + i)
            rows = slice(start, start + block.shape[0])
            for c, quantity in enumerate(self.quantities):
                if column is None:
                    out[rows, c] = quantity.values(self.engine, block, state)
                    continue
                # Each quantity at its own starts' probes only (a residual costs a
                # compensation, which the probes of a torque need not pay).
                mine = np.flatnonzero(column[rows] == c)
                if mine.size == block.shape[0]:
                    out[rows] = quantity.values(self.engine, block, state)
                elif mine.size:
                    part = quantity.values(self.engine, block[mine], state.select(mine))
                    out[start + mine] = part
            if unheld.any():
                out[start + np.flatnonzero(unheld)] = np.nan
        self.evaluations += q.shape[0]
        return out

    def pose(self, u: np.ndarray) -> np.ndarray:
        """The joint values [rad] of poses ``u`` of the unit box, on the ranges to the bit."""
        return np.clip(self.low + u * self.span, self.low, self.high)

    def unit(self, u: np.ndarray, column: np.ndarray | None = None) -> np.ndarray:
        """Values at poses ``u`` of the unit box (see :meth:`at`)."""
        return self.at(self.pose(u), column)


def _climb(
    evaluate: _Evaluator,
    u: np.ndarray,
    f: np.ndarray,
    column: np.ndarray,
    max_iterations: int,
    progress: Callable[[int, int], None] | None,
) -> tuple[np.ndarray, np.ndarray, int]:
    """Refine starts ``u`` (s, d) of values ``f`` (s,), each on its quantity's ``column``.

    Returns:
        The refined poses, their values, and the iterations taken.
    """
    s, d = u.shape
    u, f = u.copy(), f.copy()
    h = np.full(s, FIRST_STEP)  # pattern (and finite-difference) step
    trust = np.full(s, 4 * FIRST_STEP)  # longest gradient step tried
    moving = evaluate.span > 0
    active = np.full(s, bool(moving.any()))
    eye = np.eye(d) * moving  # a joint of no range is not probed
    iterations = 0
    checkpoint = f.copy()
    while active.any() and iterations < max_iterations:
        iterations += 1
        if iterations % PATIENCE == 0:
            stalled = f - checkpoint <= VALUE_TOLERANCE * np.abs(f)
            active &= ~stalled
            checkpoint = f.copy()
            if not active.any():
                break
        idx = np.flatnonzero(active)
        a, here = idx.size, u[idx]
        # The pattern: one step up and down every joint, clipped to the ranges.
        step = h[idx, None, None] * eye
        up = np.clip(here[:, None, :] + step, 0.0, 1.0)
        down = np.clip(here[:, None, :] - step, 0.0, 1.0)
        pattern = np.concatenate([up, down], axis=1)  # (a, 2d, d)
        fp = evaluate.unit(pattern.reshape(-1, d), np.repeat(column[idx], 2 * d))
        fp = fp.reshape(a, 2 * d)
        # The gradient by central differences (one-sided where a limit clips the step).
        width = (up - down)[:, np.arange(d), np.arange(d)]
        with np.errstate(divide="ignore", invalid="ignore"):
            grad = np.where(width > 0, (fp[:, :d] - fp[:, d:]) / width, 0.0)
        norm = np.linalg.norm(grad, axis=1)
        direction = np.divide(grad, norm[:, None], out=np.zeros_like(grad), where=norm[:, None] > 0)
        lengths = trust[idx, None] * LADDER[None, :]  # (a, L)
        ladder = here[:, None, :] + lengths[..., None] * direction[:, None, :]
        # And the top of each joint's parabola through the pattern, where it curves
        # down: joints of very different curvature (a 720° slew, a 40° knuckle) are
        # climbed at their own pace, where the gradient alone would zigzag.
        centred = width >= 2 * h[idx, None] * (1 - 1e-12)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            curve = (fp[:, :d] + fp[:, d:] - 2 * f[idx, None]) / (h[idx, None] ** 2)
            newton = np.where(centred & (curve < 0), -grad / curve, 0.0)
        newton = np.where(np.isfinite(newton), newton, 0.0)
        ladder = np.concatenate(
            [ladder, here[:, None, :] + NEWTON[None, :, None] * newton[:, None, :]], axis=1
        )
        ladder = np.clip(ladder, 0.0, 1.0)
        rungs = ladder.shape[1]
        fl = evaluate.unit(ladder.reshape(-1, d), np.repeat(column[idx], rungs))
        fl = fl.reshape(a, rungs)
        candidates = np.concatenate([pattern, ladder], axis=1)
        fc = np.concatenate([fp, fl], axis=1)
        fc = np.where(np.isfinite(fc), fc, -np.inf)
        best = fc.argmax(axis=1)
        top = fc[np.arange(a), best]
        # Strictly higher, beyond rounding: the climb cannot cycle.
        better = top > f[idx] + 1e-14 * np.maximum(np.abs(f[idx]), 1e-300)
        for k, i in enumerate(idx.tolist()):
            if better[k]:
                u[i], f[i] = candidates[k, best[k]], top[k]
                rung = best[k] - 2 * d
                if rung == 0:
                    trust[i] = min(2 * trust[i], 1.0)  # the longest step was best: go further
                elif 0 < rung < LADDER.size:
                    trust[i] = max(2 * lengths[k, rung], h[i])
            else:
                h[i] /= 2
                trust[i] = max(trust[i] / 2, h[i])
                active[i] = h[i] >= LAST_STEP
        if progress is not None:
            progress(iterations, max_iterations)
    return u, f, iterations


def search(
    engine: Engine,
    quantities: Sequence[Quantity],
    joint_names: Sequence[str],
    samples: int = SAMPLES,
    starts: int = STARTS,
    seed: int = 0,
    known: Leaders | None = None,
    allow_large_deflection: bool = False,
    max_iterations: int = MAX_ITERATIONS,
    progress: Callable[[int, int], None] | None = None,
) -> tuple[Worst, ...]:
    """The largest value of each quantity over the joint ranges of ``engine``'s boom.

    Every quantity is searched from its own best poses, but their probes share the
    engine's batch calls (the engine computes every quantity of a pose at once).

    Args:
        engine: the boom under its load case and theory.
        quantities: what to maximise (:func:`quantity`).
        joint_names: the joints of q, in order.
        samples: quasi-random poses (scrambled Halton, seeded by ``seed``); 0 when
            ``known`` holds the sample.
        starts: best poses of the sample refined for each quantity.
        seed: the sample's seed: the same seed gives the same answer.
        known: poses already evaluated, with their values (a sweep's own poses), added
            to the sample.
        allow_large_deflection: evaluate poses that deflect beyond a quarter of the
            boom's length instead of refusing them as a likely unit slip.
        max_iterations: most refinement iterations.
        progress: ``progress(iteration, max_iterations)`` after every iteration.

    Returns:
        One :class:`Worst` per quantity, in order.

    Raises:
        ImplausibleDeflection: a pose of the sample or of the search deflects implausibly
            (unless ``allow_large_deflection``).
        BoomkitError: no pose to start from (no sample and nothing known).
    """
    started = time.perf_counter()
    low, high = bounds(engine.boom.lower, engine.boom.upper)
    span = high - low
    evaluate = _Evaluator(engine, quantities, low, high, allow_large_deflection)
    d = low.size
    u = halton(samples, d, seed)
    values = evaluate.unit(u) if samples else np.zeros((0, len(quantities)))
    if known is not None and known.q is not None:
        with np.errstate(divide="ignore", invalid="ignore"):
            given = np.where(span > 0, (known.q - low) / span, 0.0)
        u = np.concatenate([u, np.clip(given, 0.0, 1.0)])
        values = np.concatenate([values, known.values])
    count = samples + (known.count if known is not None else 0)
    if not u.shape[0]:
        raise BoomkitError("the search needs poses to start from: give samples ≥ 1")
    # Each quantity's best distinct poses of the sample, refined together.
    picks = [_pick(u, values[:, c], starts) for c in range(len(quantities))]
    rows = np.concatenate(picks)
    column = np.concatenate([np.full(p.size, c) for c, p in enumerate(picks)])
    refined, top, iterations = _climb(
        evaluate, u[rows], values[rows, column], column, max_iterations, progress
    )
    seconds = time.perf_counter() - started
    out = []
    for c, q in enumerate(quantities):
        mine = column == c
        k = int(np.flatnonzero(mine)[int(top[mine].argmax())])
        first = int(np.nanargmax(np.where(np.isfinite(values[:, c]), values[:, c], -np.inf)))
        value, sample_value = float(top[k]), float(values[first, c])
        # Uphill only, from poses of the sample: never below its best.
        assert value >= sample_value, (value, sample_value)
        best = refined[k]
        limits = (best <= AT_LIMIT) | (best >= 1.0 - AT_LIMIT)
        out.append(
            Worst(
                quantity=q.name,
                unit=q.unit,
                key=q.key,
                description=q.description,
                value=value,
                q=evaluate.pose(best),
                joint_names=tuple(joint_names),
                at_limit=tuple(
                    n for n, hit, m in zip(joint_names, limits, span > 0, strict=True) if hit and m
                ),
                sample_value=sample_value,
                sample_q=evaluate.pose(u[first]),
                samples=count,
                starts=int(mine.sum()),
                iterations=iterations,
                evaluations=evaluate.evaluations,
                seconds=seconds,
                seed=seed,
                theory=engine.theory,
                load=engine.load.describe(),
            )
        )
    return tuple(out)


def describe_search(worst: Worst) -> str:
    """How a maximum was found, in one line."""
    where = (
        "an interior optimum" if worst.interior else f"at the limit of {', '.join(worst.at_limit)}"
    )
    return (
        f"{worst.samples:,} quasi-random poses (seed {worst.seed}), then {worst.starts} starts "
        f"refined in {worst.iterations} iterations: {worst.evaluations:,} evaluations in "
        f"{worst.seconds:.2f} s; {where}"
    )
