"""The iterates of second order: their state, the poses' bookkeeping, Anderson's mixing.

What :class:`~boomkit.theories.second_order.SecondOrder`'s iteration does with its poses
besides mapping them: flatten their responses into the state iterated and back, take the
poses still iterating (or stack them with their disturbed states, for one map call), mix
the last iterates (Anderson's), and gather the converged answers.
"""

from __future__ import annotations

from dataclasses import fields, replace
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from boomkit import _second_order
from boomkit.statics import DriveForces, LinkLoads
from boomkit.theories.base import Chain, Evaluation, Response

if TYPE_CHECKING:
    from collections.abc import Sequence

__all__ = [
    "Answer",
    "Disturbance",
    "Geometry",
    "anderson",
    "cat_drives",
    "cat_loads",
    "flatten",
    "rigid",
    "take_rows",
    "take",
    "take_chain",
    "take_drives",
    "unflatten",
]


def flatten(responses: Sequence[Response], n: int) -> np.ndarray:
    """The iterated state of n poses: every section's displacement and rotation, (n, D)."""
    parts = [a.reshape(n, a.shape[1] * a.shape[2]) for r in responses for a in (r.disp, r.rot)]
    return np.concatenate([np.zeros((n, 0)), *parts], axis=1)


def unflatten(
    state: np.ndarray, like: Sequence[Response], rows: np.ndarray | None = None
) -> list[Response]:
    """Responses of the sections of ``like`` (its poses ``rows``) holding the state ``state``.

    The inverse of :func:`flatten`.
    """
    out, at = [], 0
    n = state.shape[0]
    for r in like:
        size = r.disp[0].size
        disp = state[:, at : at + size].reshape(n, *r.disp.shape[1:])
        rot = state[:, at + size : at + 2 * size].reshape(n, *r.rot.shape[1:])
        out.append(Response(r.x if rows is None else r.x[rows], disp, rot))
        at += 2 * size
    return out


def anderson(
    mapped: np.ndarray,
    residual: np.ndarray,
    d_mapped: np.ndarray,
    d_residual: np.ndarray,
    history: np.ndarray | None = None,
) -> np.ndarray:
    """Anderson's next iterate (type II) of each pose from its last few, (n, D).

    The combination of the last iterates whose residual (mapped − iterate) is least in
    the least-squares sense: x = G − ΔG γ, γ minimising |F − ΔF γ|, by the normal
    equations (ΔF ΔFᵀ + ε I) γ = ΔF F regularised by ε = 1e-10 of the trace (+1e-300):
    nearly parallel differences give no large γ, empty columns of the history (all
    zero) γ = 0. Solved by Gaussian elimination with partial pivoting, one compiled
    kernel call (``boomkit/_second_order.c``, ``anderson``).

    Args:
        mapped: G(x) of the current iterates, (n, D).
        residual: F = G(x) − x, (n, D).
        d_mapped: differences of successive G, (n, m, D).
        d_residual: differences of successive F, (n, m, D).
        history: each pose's filled columns, (n,); where 0, the plain step G (all mixed
            when ``None``).
    """
    n = mapped.shape[0]
    if history is None:
        history = np.ones(n, dtype=np.int64)
    out = np.empty(mapped.shape)
    _second_order.anderson(
        np.ascontiguousarray(mapped, dtype=float),
        np.ascontiguousarray(residual, dtype=float),
        np.ascontiguousarray(d_mapped, dtype=float),
        np.ascontiguousarray(d_residual, dtype=float),
        np.ascontiguousarray(history, dtype=np.int64),
        out,
    )
    return out


def take_chain(chain: Chain, keep: np.ndarray) -> Chain:
    """The poses ``keep`` of a deflected chain."""
    transforms, oD, oMf_r, oMf_d = chain
    return {k: v[keep] for k, v in transforms.items()}, oD[keep], oMf_r[keep], oMf_d[keep]


def take_drives(drives: DriveForces | None, keep: np.ndarray | slice) -> DriveForces | None:
    """The poses ``keep`` of the drives' forces."""
    if drives is None:
        return None
    return DriveForces(*(getattr(drives, f.name)[keep] for f in fields(drives)))


def take(first: Evaluation, keep: np.ndarray) -> Evaluation:
    """The poses ``keep`` of an evaluation (what an iteration reads of it)."""
    return replace(
        first,
        q=first.q[keep],
        liMi=first.liMi[keep],
        oMi=first.oMi[keep],
        spans=first.spans[keep],
        gravity=first.gravity[keep],
        static=first.static[keep],
        wrench=first.wrench[keep],
        loads=[ld.select(keep) for ld in first.loads],
        responses=[Response(r.x[keep], r.disp[keep], r.rot[keep]) for r in first.responses],
        chain=take_chain(first.chain, keep),
        iterations=first.iterations[keep],
        drives=take_drives(first.drives, keep),
    )


def take_rows(responses: Sequence[Response], rows: np.ndarray | slice) -> list[Response]:
    """The poses ``rows`` of every link's responses."""
    return [Response(r.x[rows], r.disp[rows], r.rot[rows]) for r in responses]


def cat_loads(a: Sequence[LinkLoads], b: Sequence[LinkLoads]) -> list[LinkLoads]:
    """Every link's loads of the poses of ``a`` then those of ``b``."""
    names = ("length", "q_root", "q_tip", "forces", "moments", "positions", "ramps")
    return [
        LinkLoads.trusted(
            **{f: np.concatenate([getattr(x, f), getattr(y, f)]) for f in names},
            ramp_positions=np.concatenate([x.ramp_positions, y.ramp_positions]),
        )
        for x, y in zip(a, b, strict=True)
    ]


def cat_drives(a: DriveForces | None, b: DriveForces | None) -> DriveForces | None:
    """The drives' forces of the poses of ``a`` then those of ``b``."""
    if a is None or b is None:
        return None
    return DriveForces(
        *(np.concatenate([getattr(a, f.name), getattr(b, f.name)]) for f in fields(a))
    )


class Geometry(NamedTuple):
    """The rigid geometry of some poses: what a map reads of their evaluation."""

    q: np.ndarray
    liMi: np.ndarray
    oMi: np.ndarray
    spans: np.ndarray
    key: tuple[float, ...]
    points: Sequence[int]
    all_frames: bool


def rigid(first: Evaluation, keep: np.ndarray) -> Geometry:
    """The poses ``keep`` of an evaluation's rigid geometry (what a map reads of it)."""
    return Geometry(
        first.q[keep], first.liMi[keep], first.oMi[keep], first.spans[keep], first.key,
        first.points, first.all_frames,
    )  # fmt: skip


class Disturbance:
    """The buckling probe's sideways disturbances, mapped along with their iterates.

    Row i disturbs the active pose ``rows[i]``: its state is that pose's iterate x plus
    ``delta[i]`` (flat, as :func:`flatten` lays out a state), mapped in the same call as
    x; the next disturbance is the difference of the two maps, G(x + δ) − G(x) (two
    plain steps of the disturbance, as
    :meth:`~boomkit.theories.second_order.SecondOrder._probe` takes from the converged
    answer).
    """

    def __init__(self, rows: np.ndarray, delta: np.ndarray) -> None:
        self.rows = rows
        self.delta = delta
        #: Their loads and drives' forces from their last map (``None``: none yet, the
        #: iterate's serve), where they are mapped apart from the iterates.
        self.loads: list[LinkLoads] | None = None
        self.drives: DriveForces | None = None
        #: The steps taken, and the size of the first mapped disturbance [m].
        self.steps = 0
        self.first = np.zeros(rows.size)
        #: The rigid geometry their maps read (``SecondOrder._map_along``), and the
        #: section positions of its rows, while the poses iterated and disturbed stay
        #: the same.
        self.geometry: Evaluation | Geometry | None = None
        self.at = np.zeros(0, dtype=np.int64)  # its rows of the iterates'
        self.like: list[Response] = []
        self.buffer = np.zeros((0, 0))
        #: … and, mapped in one call, the loads and drives' forces of the last map of
        #: them all (the ``na`` iterates' then theirs, as the next map takes them).
        self.stacked: list[LinkLoads] | None = None
        self.stacked_drives: DriveForces | None = None
        self.na = 0
        #: The growth of each over its last step (``NaN`` before its second).
        self.growth = np.full(rows.size, np.nan)

    def own(
        self, loads: Sequence[LinkLoads], drives: DriveForces | None, every: bool
    ) -> tuple[list[LinkLoads], DriveForces | None]:
        """Their loads and drives' forces of their last map; before one, their iterates'.

        ``loads`` and ``drives`` are the iterates'; ``every``: every iterate is disturbed.
        """
        if self.stacked is not None:
            tail = slice(self.na, None)
            return [ld.select(tail) for ld in self.stacked], take_drives(self.stacked_drives, tail)
        if self.loads is not None:
            return self.loads, self.drives
        if every:
            return list(loads), drives
        return [ld.select(self.rows) for ld in loads], take_drives(drives, self.rows)

    def _unstack(self) -> None:
        """Their own loads out of the stacked ones, before the rows change."""
        if self.stacked is not None:
            self.loads, self.drives = self.own([], None, False)
        self.geometry, self.stacked, self.stacked_drives, self.like = None, None, None, []

    def renumber(self, rows: np.ndarray) -> None:
        """The same disturbances, of the iterates now numbered ``rows``."""
        self._unstack()
        self.rows = rows

    def keep(self, keep: np.ndarray) -> None:
        """Only the rows ``keep`` (a mask) go on."""
        if not keep.any():
            # The usual end (every disturbance judged): nothing more to map.
            self.rows = self.rows[:0]
            return
        self._unstack()
        self.rows, self.delta, self.first = self.rows[keep], self.delta[keep], self.first[keep]
        self.growth = self.growth[keep]
        if self.loads is not None:
            self.loads = [ld.select(keep) for ld in self.loads]
        self.drives = take_drives(self.drives, keep)


class Answer:
    """The converged results of all n poses, gathered as poses converge.

    Each :meth:`put` keeps its arrays as they are; :meth:`finish` assembles them. Where
    one put holds every pose in order (every pose converged at the same iteration, as
    one pose always does), its arrays are the answer, no copies; otherwise the first
    evaluation's are copied (the poses never iterated keep theirs) and the parts written
    into them.
    """

    def __init__(self, first: Evaluation) -> None:
        self.first = first
        self._parts: list[
            tuple[np.ndarray, np.ndarray, Sequence[LinkLoads], Sequence[Response], Chain,
                  np.ndarray, np.ndarray]
        ] = []  # fmt: skip
        self.loads: list[LinkLoads] = []
        self.responses: list[Response] = []
        self.chain: Chain = first.chain
        self.static = first.static
        self.wrench = first.wrench

    def put(
        self,
        at: np.ndarray,
        done: np.ndarray,
        loads: Sequence[LinkLoads],
        responses: Sequence[Response],
        chain: Chain,
        static: np.ndarray,
        wrench: np.ndarray,
    ) -> None:
        """Keep the results of the poses ``at`` (indices into all n).

        They are the rows ``done`` (a mask of the first ``len(done)`` rows) of the arrays
        given (their loads, responses, chain, static torques and joint wrenches).
        """
        self._parts.append((at, done, loads, responses, chain, static, wrench))

    def finish(self) -> None:
        """Assemble the answer of all n poses from what was put."""
        first, parts = self.first, self._parts
        n = first.q.shape[0]
        # (``at`` is sorted and distinct: n of them are every pose in order.)
        if len(parts) == 1 and parts[0][0].size == n and parts[0][1].all():
            _, _, loads, responses, chain, static, wrench = parts[0]
            # The first evaluation's sections and load positions, as the copies keep.
            self.loads = [
                LinkLoads.trusted(
                    length=f.length, q_root=p.q_root, q_tip=p.q_tip, forces=p.forces,
                    moments=p.moments, positions=f.positions, ramps=p.ramps,
                    ramp_positions=p.ramp_positions,
                )
                for f, p in zip(first.loads, loads, strict=True)
            ]  # fmt: skip
            self.responses = [
                Response(f.x, p.disp, p.rot)
                for f, p in zip(first.responses, responses, strict=True)
            ]
            self.chain = (chain[0], chain[1], first.chain[2], chain[3])
            self.static, self.wrench = static, wrench
            return
        self.loads = [ld.select(np.arange(ld.length.shape[0])) for ld in first.loads]
        self.responses = [Response(r.x, r.disp.copy(), r.rot.copy()) for r in first.responses]
        transforms, oD, oMf_r, oMf_d = first.chain
        self.chain = ({k: v.copy() for k, v in transforms.items()}, oD.copy(), oMf_r, oMf_d.copy())
        self.static = first.static.copy()
        self.wrench = first.wrench.copy()
        for at, done, loads, responses, chain, static, wrench in parts:
            for full, part in zip(self.loads, loads, strict=True):
                for name in ("q_root", "q_tip", "forces", "moments", "ramps", "ramp_positions"):
                    getattr(full, name)[at] = getattr(part, name)[done]
            for full_r, part_r in zip(self.responses, responses, strict=True):
                full_r.disp[at] = part_r.disp[done]
                full_r.rot[at] = part_r.rot[done]
            for key, value in chain[0].items():
                self.chain[0][key][at] = value[done]
            self.chain[1][at] = chain[1][done]
            self.chain[3][at] = chain[3][done]
            self.static[at] = static[done]
            self.wrench[at] = wrench[done]
