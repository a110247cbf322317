"""Design sweeps: many candidate booms from one spec, each studied over its workspace.

Every combination of the varied spec keys (``section.1.box.height=0.9:1.3:0.1``) becomes
a boom through the generator (:mod:`boomkit.generator`); each is studied over the same
poses (a grid, or the same random draw) under every load case, and summarised in one
row: its masses, its largest deviation and where, the deviation's 95th percentile, the
``paper`` method's largest residual, and each joint's largest holding torque. The
largest values are searched over the joint ranges (:func:`boomkit.worst.search`, as
``boomkit worst`` does), from the best of the study's poses and a quasi-random sample:
they are never below the study's own (``sample_max_deviation_m`` keeps its largest
deviation), and a design takes about half a second more for it. Booms whose links give
``W`` and ``f_y`` also get ``max_utilisation`` (the largest of every link's
``utilisation:LINK``, searched likewise) and, with a limit, ``over_utilisation``. A spec
the generator refuses, or a boom whose deflection is implausible, is reported in its
row, not fatal. The designs run one after the other here, or as tasks on a Dask
cluster; the rows do not depend on where they ran.
"""

from __future__ import annotations

import contextlib
import copy
import csv
import difflib
import io
import itertools
import math
import re
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np

from boomkit.boom import Boom, load
from boomkit.errors import BoomkitError, ImplausibleDeflection, SpecError
from boomkit.files import scratch_folder
from boomkit.generator import numeric_keys, spec_from_data, urdf_text
from boomkit.model import Load
from boomkit.numbers import decimal
from boomkit.rows import WholeRows
from boomkit.states import DEFAULT_THEORY
from boomkit.stress import utilised
from boomkit.study import MAX_POSES, parse_grid, random_poses
from boomkit.worst import Leaders, quantity, search

__all__ = [
    "MAX_DESIGNS",
    "Design",
    "Limit",
    "Poses",
    "SweepSummary",
    "Vary",
    "check_keys",
    "columns",
    "design_boom",
    "designs",
    "evaluate",
    "parse_vary",
    "stress_limit",
    "sweep",
    "write_sweep",
]

#: Most designs a sweep may have (each is a whole study).
MAX_DESIGNS = 10_000
#: Quasi-random poses of a design's search for its maxima, beyond the sweep's own.
SWEEP_SAMPLES = 1024
#: Best poses refined for each maximum of a design.
SWEEP_STARTS = 4
#: Poses a design is studied at at once: the memory of a study's arrays stays bounded
#: (a few hundred bytes a pose), and a multiple of its chunk, so the same chunks.
BLOCK = 64 * 1024


@dataclass(frozen=True)
class Vary:
    """One varied spec key and its values.

    Attributes:
        key: a dotted path into the spec, sections counted from 1
            (``section.2.box.flange``, ``end_hose.mass``, ``slew.turret_mass``).
        values: the values it takes, in the units of the spec.
    """

    key: str
    values: tuple[float, ...]


def parse_vary(text: str) -> Vary:
    """``KEY=START:STOP:STEP`` (inclusive) or ``KEY=A|B|C``.

    Raises:
        BoomkitError: a malformed part, naming what would be valid.
    """
    usage = (
        "write KEY=START:STOP:STEP (inclusive) or KEY=A|B|C, e.g. section.1.box.height=0.9:1.3:0.1"
    )
    key, sep, spec = text.partition("=")
    key = key.strip()
    if not sep or not re.fullmatch(r"[A-Za-z_]\w*(\.(\d+|[A-Za-z_]\w*))*", key):
        raise BoomkitError(f"--vary {text!r}: {usage}")
    try:
        if ":" in spec:
            parts = [decimal(v) for v in spec.split(":")]
            if len(parts) != 3:
                raise ValueError
            start, stop, step = parts
            if not (math.isfinite(start) and math.isfinite(stop) and step > 0 and stop >= start):
                raise ValueError
            count = math.floor((stop - start) / step + 1e-9) + 1
            if count > MAX_DESIGNS:
                raise BoomkitError(f"--vary {text!r}: {count} values, more than {MAX_DESIGNS:,}")
            values = tuple(round(start + k * step, 12) for k in range(count))
        else:
            values = tuple(decimal(v) for v in spec.split("|"))
            if not values or not all(math.isfinite(v) for v in values):
                raise ValueError
    except ValueError:
        raise BoomkitError(f"--vary {text!r}: {usage}") from None
    return Vary(key, values)


def set_key(data: dict, key: str, value: float, where: str) -> None:
    """Set the dotted ``key`` of a spec dict in place (sections counted from 1).

    A key holding a ``[root, tip]`` pair takes the value at the root, and its tip the
    same factor.

    Raises:
        SpecError: the key names no section or table of the spec.
    """
    node: Any = data
    parts = key.split(".")
    for k, part in enumerate(parts[:-1]):
        if isinstance(node, list):
            if not part.isdigit() or not 1 <= int(part) <= len(node):
                raise SpecError(where, key, f"there are {len(node)} of them; count from 1")
            node = node[int(part) - 1]
        elif isinstance(node, dict):
            if part not in node:
                if k + 1 < len(parts) - 1 and parts[k + 1].isdigit():
                    raise SpecError(where, key, f"the spec has no '{part}'")
                node[part] = {}
            node = node[part]
        else:
            raise SpecError(where, key, f"'{'.'.join(parts[:k])}' is a value, not a table")
    if not isinstance(node, dict):
        raise SpecError(where, key, "does not end in a table's key")
    old = node.get(parts[-1])
    if (
        isinstance(old, list)
        and len(old) == 2
        and all(isinstance(v, int | float) and not isinstance(v, bool) for v in old)
        and old[0] != 0
    ):
        # A [root, tip] pair (a tapered box dimension): the value is the root's, and
        # the tip keeps its ratio to the root (both ends scaled by the same factor).
        node[parts[-1]] = [value, old[1] * value / old[0]]
        return
    node[parts[-1]] = value


def check_keys(base: dict, varies: Sequence[Vary]) -> None:
    """Refuse a varied key that names no number of the spec, before any design is made.

    A typo (``box.heigth``), a section beyond the spec's, or a key its section does not
    use (``box`` on a section given by ``properties``) would otherwise refuse every
    design, one row at a time.

    Raises:
        BoomkitError: naming the key, the keys near it and every valid key.
    """
    valid = numeric_keys(base)
    sections = base.get("section")
    count = len(sections) if isinstance(sections, list) else 0
    for vary in varies:
        if vary.key in valid:
            continue
        near = difflib.get_close_matches(vary.key, valid, n=2, cutoff=0.8)
        generic = list(dict.fromkeys(re.sub(r"^section\.\d+\.", "section.N.", k) for k in valid))
        listed = ", ".join(generic) + (f" (N = 1 … {count})" if count else "")
        raise BoomkitError(
            f"--vary {vary.key}: names no number of this spec ({count} section(s), counted "
            f"from 1)"
            + (f"; did you mean {' or '.join(near)}?" if near else "")
            + f"; valid keys: {listed}"
        )


@dataclass(frozen=True)
class Design:
    """One candidate boom: the values of the varied keys and the spec they make."""

    index: int
    values: tuple[float, ...]
    data: dict


def designs(base: dict, varies: Sequence[Vary]) -> list[Design]:
    """Every combination of the varied keys' values applied to ``base``, in order.

    Raises:
        BoomkitError: a key that names no number of the spec (:func:`check_keys`), or
            more than :data:`MAX_DESIGNS` combinations.
    """
    check_keys(base, varies)
    count = math.prod(len(v.values) for v in varies)
    if count > MAX_DESIGNS:
        raise BoomkitError(f"the sweep has {count:,} designs, more than {MAX_DESIGNS:,}")
    out = []
    for index, values in enumerate(itertools.product(*(v.values for v in varies))):
        data = copy.deepcopy(base)
        for vary, value in zip(varies, values, strict=True):
            set_key(data, vary.key, value, f"design {index}")
        out.append(Design(index, tuple(values), data))
    return out


@dataclass(frozen=True)
class Limit:
    """The utilisation a sweep reports: its largest, and the limit designs are marked beyond.

    Attributes:
        max_utilisation: designs whose largest utilisation passes this are marked
            (``over_utilisation``); ``None`` marks none.
    """

    max_utilisation: float | None = None

    def __post_init__(self) -> None:
        u = self.max_utilisation
        if u is not None and not (math.isfinite(u) and u > 0):
            raise BoomkitError(
                f"--max-utilisation must be a positive number (1 is the yield strength), got {u}"
            )


def stress_limit(boom: Boom, max_utilisation: float | None) -> Limit | None:
    """The sweep's utilisation columns for designs like ``boom``.

    ``None`` when its links give no ``W`` and ``f_y``: the sweep's columns are then
    those of a sweep without stresses.

    Raises:
        BoomkitError: ``max_utilisation`` is given for such a boom, or is not positive.
    """
    limit = Limit(max_utilisation)
    if any(utilised(f.spec) for f in boom.flex_links):
        return limit
    if max_utilisation is not None:
        raise BoomkitError(
            "--max-utilisation needs links that give a section modulus W and a yield strength "
            "f_y in their <beam>; the spec's booms give neither"
        )
    return None


@dataclass(frozen=True)
class Poses:
    """The poses every design is studied at: a grid spec, or a random draw.

    Attributes:
        grid: a grid spec (as ``study``'s), or ``None`` for a random draw.
        random: how many random poses.
        seed: the random draw's seed.
        max_poses: the most pose evaluations the sweep takes (``--max-poses``), counted
            before any pose is made: poses × ``per[0]`` (designs × load cases).
        per: how many times each pose is evaluated, and why in words.
    """

    grid: str | None = None
    random: int = 0
    seed: int = 0
    max_poses: int = MAX_POSES
    per: tuple[int, str] = (1, "")

    def of(self, boom: Any) -> np.ndarray:
        """The poses for ``boom`` [rad] (its joint names and ranges).

        Raises:
            BoomkitError: more than :attr:`max_poses` evaluations (before any is made).
        """
        if self.grid is not None:
            return parse_grid(self.grid, boom, self.max_poses, self.per)
        return random_poses(boom, self.random, self.seed, self.max_poses, self.per)


def design_boom(data: dict, where: str) -> tuple[Any, Boom]:
    """The spec and the boom a design's data make (through a URDF in a scratch folder).

    Raises:
        SpecError: the generator refuses the spec.
    """
    spec = spec_from_data(copy.deepcopy(data), where)
    with scratch_folder("boomkit-design-") as folder:
        path = folder / f"{spec.name}.urdf"
        path.write_text(urdf_text(spec), encoding="utf-8")
        return spec, load(path)


def evaluate(
    design: Design,
    poses: Poses,
    loads: Sequence[Load],
    theory: str = DEFAULT_THEORY,
    limit: Limit | None = None,
) -> dict[str, Any]:
    """One design's summary row (``status`` says why the numbers are missing, if they are).

    With ``limit``, also the largest utilisation of any link that gives ``W`` and
    ``f_y`` over the joint ranges (searched, as the other maxima), and whether it passes
    the limit's ``max_utilisation``.

    Raises nothing for a refused design: its row says what was refused.
    """
    row: dict[str, Any] = {"design": design.index, "status": "ok"}
    try:
        spec, boom = design_boom(design.data, f"design {design.index}")
        q = poses.of(boom)
        row["total_mass_kg"] = boom.total_mass
        for section in spec.sections:
            row[f"{section.name}_mass_kg"] = boom.link_mass(section.name)
        # Block by block: of each pose only its deviation is kept (8 bytes), not a
        # study's arrays, whatever the number of poses; of the maxima, the best few
        # poses, where the search starts.
        searched = [quantity(boom, "deviation")]
        searched += [quantity(boom, f"torque:q{k}") for k in range(q.shape[1])]
        searched.append(quantity(boom, "residual:paper"))
        stressed = [k for k, f in enumerate(boom.flex_links) if utilised(f.spec)]
        if limit is not None:
            names = [boom.flex_links[k].name for k in stressed]
            searched += [quantity(boom, f"utilisation:{name}") for name in names]
        stresses = limit is not None and bool(stressed)
        dev = np.empty((len(loads), q.shape[0]))
        found = []
        for c, case in enumerate(loads):
            leaders = Leaders(len(searched), keep=4 * SWEEP_STARTS)
            for start in range(0, q.shape[0], BLOCK):
                block = q[start : start + BLOCK]
                try:
                    arrays, comps = boom.study(
                        block, load=case, methods=("paper",), theory=theory, utilisation=stresses
                    )
                except ImplausibleDeflection as exc:  # named by its index in q
                    raise ImplausibleDeflection(
                        exc.deviation, exc.length, exc.rotation, exc.pose + start
                    ) from None
                # A pose a cylinder cannot hold (dead centre) has no deviation to count.
                held = ~np.asarray(arrays.refused)
                dev[c, start : start + block.shape[0]] = np.where(held, arrays.deviation, np.nan)
                values = np.column_stack(
                    [
                        arrays.deviation,
                        np.abs(arrays.static_torque),
                        comps["paper"].residual,
                        arrays.utilisation[:, stressed if stresses else []],
                    ]
                )
                leaders.add(block, np.where(held[:, None], values, np.nan))
            # The maxima over the joint ranges, searched from the best of these poses
            # and a quasi-random sample of the ranges.
            engine = boom.engine(case, theory=theory)
            found.append(
                search(
                    engine,
                    searched,
                    boom.joint_names,
                    SWEEP_SAMPLES,
                    SWEEP_STARTS,
                    poses.seed,
                    leaders,
                )  # fmt: skip
            )
        flat = dev.reshape(-1)
        flat = flat[np.isfinite(flat)] if np.isfinite(flat).any() else np.zeros(1)
        case_index = max(range(len(loads)), key=lambda c: found[c][0].value)
        deviation = found[case_index][0]
        row["max_deviation_m"] = deviation.value
        for k, value in enumerate(np.degrees(deviation.q)):
            row[f"max_deviation_q{k}_deg"] = float(value)
        row["max_deviation_load"] = loads[case_index].describe()
        row["p95_deviation_m"] = float(np.percentile(flat, 95))
        row["paper_max_residual_m"] = max(f[-1].value for f in found)
        for k in range(q.shape[1]):
            row[f"max_tau{k}_Nm"] = max(f[1 + k].value for f in found)
        row["sample_max_deviation_m"] = float(flat.max())
        if limit is not None:
            first = 2 + q.shape[1]  # after the deviation, the torques and the residual
            top = max((w.value for f in found for w in f[first:]), default=math.nan)
            row["max_utilisation"] = top
            if limit.max_utilisation is not None and stresses:
                row["over_utilisation"] = int(top > limit.max_utilisation)
    except BoomkitError as exc:
        row = {"design": design.index, "status": " ".join(str(exc).split())}
    return row


def columns(
    base: dict, varies: Sequence[Vary], where: str, limit: Limit | None = None
) -> list[str]:
    """The sweep CSV's columns for a spec (its sections and joints), units in the names.

    With ``limit`` (a spec whose booms give ``W`` and ``f_y``), ``max_utilisation``,
    and ``over_utilisation`` (1 beyond ``limit.max_utilisation``, else 0) when it has one.

    Raises:
        SpecError: the base spec itself is refused.
    """
    spec = spec_from_data(copy.deepcopy(base), where)
    nv = 1 + len(spec.sections)  # the slewing joint and one per section
    cols = ["design", *[v.key for v in varies], "status", "total_mass_kg"]
    cols += [f"{s.name}_mass_kg" for s in spec.sections]
    cols += ["max_deviation_m", *[f"max_deviation_q{k}_deg" for k in range(nv)]]
    cols += ["max_deviation_load", "p95_deviation_m", "paper_max_residual_m"]
    cols += [f"max_tau{k}_Nm" for k in range(nv)]
    cols += ["sample_max_deviation_m"]
    if limit is not None:
        cols += ["max_utilisation"]
        if limit.max_utilisation is not None:
            cols += ["over_utilisation"]
    return cols


def sweep(
    items: Sequence[Design],
    poses: Poses,
    loads: Sequence[Load],
    theory: str = DEFAULT_THEORY,
    client: Any = None,
    limit: Limit | None = None,
) -> Iterator[dict[str, Any]]:
    """The designs' rows in order, computed here or on a Dask cluster (``client``)."""
    if client is None:
        for design in items:
            yield evaluate(design, poses, loads, theory, limit)
        return
    from boomkit.cluster import ordered_map

    yield from ordered_map(
        client, _remote_evaluate, (poses, tuple(loads), theory, limit), ((d,) for d in items)
    )


def _remote_evaluate(shared: tuple, design: Design) -> dict[str, Any]:
    poses, loads, theory, limit = shared
    return evaluate(design, poses, loads, theory, limit)


@dataclass(frozen=True)
class SweepSummary:
    """How a sweep went.

    Attributes:
        rows: the rows written, in order (for plots), as :func:`sweep` gives them with
            the varied keys' values added.
        designs: designs planned.
        interrupted: the sweep was stopped by Ctrl-C.
        seconds: wall time [s].
    """

    rows: tuple[dict[str, Any], ...]
    designs: int
    interrupted: bool
    seconds: float

    @property
    def refused(self) -> int:
        """Designs whose row says why they have no numbers."""
        return sum(r["status"] != "ok" for r in self.rows)


def _cell(value: Any) -> Any:
    """A sweep CSV cell: floats ``%.10g``, the rest as they are."""
    return f"{value:.10g}" if isinstance(value, float) else value


def write_sweep(
    items: Sequence[Design],
    varies: Sequence[Vary],
    cols: Sequence[str],
    poses: Poses,
    loads: Sequence[Load],
    output: str | Path | IO[str],
    theory: str = DEFAULT_THEORY,
    scheduler: Any = None,
    on_row: Callable[[int], None] | None = None,
    limit: Limit | None = None,
) -> SweepSummary:
    """Run a sweep into a CSV, one whole row per design as it is done.

    Args:
        items: the designs (:func:`designs`).
        varies: the varied keys, whose values lead each row after ``design``.
        cols: the CSV's columns (:func:`columns`).
        poses: the poses every design is studied at.
        loads: the load cases.
        output: the CSV file, or a text stream (left open).
        theory: ``linear`` or ``second-order``.
        scheduler: a Dask scheduler's address or ``distributed.Client`` (the designs run
            there; an address is reached first and left after), or ``None``.
        on_row: told the number of designs done after each row is written (a
            progress bar).
        limit: the utilisation columns (:func:`columns`), or ``None`` for none.

    Returns:
        The summary; on Ctrl-C the file holds the designs done, in whole rows.

    Raises:
        BoomkitError: the file cannot be written (it is then cut back to whole rows, and
            the message says how many), or the scheduler cannot be reached.
    """
    client = None
    if isinstance(scheduler, str):
        from boomkit.cluster import connect

        client = scheduler = connect(scheduler)
    keys = list(cols[1 : 1 + len(varies)])
    rows: list[dict[str, Any]] = []
    started = time.perf_counter()
    interrupted = False
    try:
        with contextlib.ExitStack() as stack:
            if isinstance(output, str | Path):
                try:
                    out: IO[str] = stack.enter_context(Path(output).open("w", newline=""))
                except OSError as exc:
                    raise BoomkitError(
                        f"{output}: cannot write the sweep ({exc.strerror}); nothing was written"
                    ) from None
            else:
                out = output
            # A full disk mid-row cuts the file back to the rows written whole, and
            # the error counts those (as a study's CSV does).
            writer = WholeRows(out, "the sweep")
            text = io.StringIO()
            csv.DictWriter(text, fieldnames=cols, lineterminator="\n").writeheader()
            writer.write_text(text.getvalue(), 0)
            try:
                for row in sweep(items, poses, loads, theory, scheduler, limit):
                    row.update(zip(keys, items[row["design"]].values, strict=True))
                    text = io.StringIO()
                    csv.DictWriter(text, fieldnames=cols, lineterminator="\n").writerow(
                        {k: _cell(v) for k, v in row.items()}
                    )
                    writer.write_text(text.getvalue(), len(rows))  # one whole row at a time
                    rows.append(row)
                    if on_row is not None:
                        on_row(len(rows))
            except KeyboardInterrupt:
                interrupted = True
    finally:
        if client is not None:
            client.close()
    return SweepSummary(tuple(rows), len(items), interrupted, time.perf_counter() - started)
