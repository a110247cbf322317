"""The loads on a flexible link at n poses, and the packed form the loads kernel writes.

:class:`LinkLoads` holds every link's cantilever loads in its beam frame, one row per
pose (:func:`boomkit.statics.beam_loads` makes them); :func:`line_load` and
:func:`outboard` read them at sections. A link of fixed geometry has its loads written
by the loads kernel (boomkit/_loads.c) into one block of all links' rows
(:class:`_Packing` says where), and its :class:`_PackedLoads` are views of that block,
each made when first read.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from boomkit.beam import CantileverLoad

__all__ = ["LinkLoads", "line_load", "outboard"]


@dataclass(frozen=True)
class LinkLoads:
    """The cantilever loads on one flexible link at n poses, in its beam frame.

    Point forces and moments share their positions (a force moved onto the span axis
    brings its transfer moment along).

    Attributes:
        length: current span L [m], (n,).
        q_root: distributed load per length at x = 0 [N/m], (n, 3).
        q_tip: distributed load per length at x = L [N/m], (n, 3); linear in between.
        forces: point forces [N], (n, k, 3).
        moments: point moments [N·m], (n, k, 3).
        positions: where they act, in [0, L] [m], (n, k).
        ramps: ramp loads c·(x − r)₊ per length [N/m²] added to the linear load from
            their starts r to the tip, (n, r, 3); none by default. With q_root and
            q_tip they make any piecewise-linear distributed load (the own weight
            following a tapered area A(x)).
        ramp_positions: their starts r, in [0, L] [m], (n, r).
    """

    length: np.ndarray
    q_root: np.ndarray
    q_tip: np.ndarray
    forces: np.ndarray
    moments: np.ndarray
    positions: np.ndarray
    ramps: np.ndarray = None  # type: ignore[assignment]
    ramp_positions: np.ndarray = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        n, k = self.positions.shape
        if self.ramps is None or self.ramp_positions is None:
            object.__setattr__(self, "ramps", np.zeros((n, 0, 3)))
            object.__setattr__(self, "ramp_positions", np.zeros((n, 0)))
        if (
            self.length.shape != (n,)
            or self.q_root.shape != (n, 3)
            or self.q_tip.shape != (n, 3)
            or self.forces.shape != (n, k, 3)
            or self.moments.shape != (n, k, 3)
        ):
            raise ValueError(
                f"LinkLoads: {n} poses and {k} point loads, but length {self.length.shape}, "
                f"q_root {self.q_root.shape}, q_tip {self.q_tip.shape}, forces "
                f"{self.forces.shape}, moments {self.moments.shape}"
            )

    @classmethod
    def trusted(cls, **fields: np.ndarray) -> LinkLoads:
        """Loads of the engine's own arrays, shaped by construction: unchecked.

        The constructor's checks are for loads a user builds; ``ramps`` and
        ``ramp_positions`` must be given.
        """
        out = object.__new__(cls)
        out.__dict__.update(fields)  # frozen: not through __setattr__
        return out

    def select(self, keep: np.ndarray | slice) -> LinkLoads:
        """The poses ``keep`` (indices, a mask or a slice) of these loads."""
        return LinkLoads.trusted(
            length=self.length[keep],
            q_root=self.q_root[keep],
            q_tip=self.q_tip[keep],
            forces=self.forces[keep],
            moments=self.moments[keep],
            positions=self.positions[keep],
            ramps=self.ramps[keep],
            ramp_positions=self.ramp_positions[keep],
        )

    def at(self, i: int) -> CantileverLoad:
        """The loads of pose ``i`` as a :class:`~boomkit.beam.CantileverLoad`."""
        return CantileverLoad.trusted(
            length=float(self.length[i]),
            q_root=self.q_root[i],
            q_tip=self.q_tip[i],
            forces=self.forces[i],
            force_positions=self.positions[i],
            moments=self.moments[i],
            moment_positions=self.positions[i],
            ramps=self.ramps[i],
            ramp_positions=self.ramp_positions[i],
        )


def line_load(loads: LinkLoads, x: np.ndarray) -> np.ndarray:
    """The distributed load per length at sections ``x`` (n, s) [m]: (n, s, 3) [N/m]."""
    f = (x / loads.length[:, None])[..., None]
    q = loads.q_root[:, None] + (loads.q_tip - loads.q_root)[:, None] * f
    if loads.ramps.shape[1]:
        lever = np.maximum(x[..., None] - loads.ramp_positions[:, None], 0.0)  # (n, s, r)
        q = q + np.einsum("nsr,nri->nsi", lever, loads.ramps)
    return q


def outboard(loads: LinkLoads, x: np.ndarray, points: bool = True) -> np.ndarray:
    """The resultant of the loads outboard of sections ``x`` (n, s) [m]: (n, s, 3) [N].

    The distributed load from x to the tip (ramps included) and, with ``points``, the
    point forces beyond x.
    """
    L = loads.length[:, None, None]
    x3 = x[..., None]
    dq = loads.q_tip - loads.q_root
    out = loads.q_root[:, None] * (L - x3) + dq[:, None] * (L * L - x3 * x3) / (2.0 * L)
    if loads.ramps.shape[1]:
        # A ramp c·(ξ − r)₊ carries c [(L − r)² − (max(x, r) − r)²]/2 beyond x.
        r = loads.ramp_positions[:, None]
        inner = np.maximum(x[..., None] - r, 0.0)
        share = ((L[..., 0, None] - r) ** 2 - inner * inner) / 2.0  # (n, s, r)
        out = out + np.einsum("nsr,nri->nsi", share, loads.ramps)
    if points:
        beyond = (loads.positions[:, None, :] > x3).astype(float)
        out = out + np.einsum("nsk,nki->nsi", beyond, loads.forces)
    return out


class _Packing:
    """Where a fixed-geometry link's loads sit in a row of the loads kernel's block.

    From ``at``: the span, the packed loads (q_root, q_tip, the k forces, the k moments,
    the r ramps: what its influence matrix takes), the k positions, the r ramp starts.
    """

    def __init__(self, at: int, k: int, r: int) -> None:
        self.at, self.k, self.r = at, k, r
        #: Where the packed loads start and how many there are.
        self.packed = (at + 1, 6 + 6 * k + 3 * r)
        edges = np.cumsum([at, 1, 3, 3, 3 * k, 3 * k, 3 * r, k, r]).tolist()
        names = ("length", "q_root", "q_tip", "forces", "moments", "ramps", "positions")
        shapes = {"forces": (k, 3), "moments": (k, 3), "ramps": (r, 3)}
        self.columns: dict[str, tuple[int | slice, tuple[int, ...] | None]] = {
            name: (slice(a, b), shapes.get(name))
            for name, a, b in zip((*names, "ramp_positions"), edges[:-1], edges[1:], strict=True)
        }
        self.columns["length"] = (at, None)

    def view(self, name: str, block: np.ndarray) -> np.ndarray:
        """The field ``name`` of the loads in ``block`` (n, width): a view of it."""
        columns, shape = self.columns[name]
        out = block[:, columns]
        return out if shape is None else out.reshape(block.shape[0], *shape)


class _View:
    """A field of kernel-built loads (:class:`_PackedLoads`): its view, made when first read."""

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name

    def __get__(self, obj: LinkLoads | None, owner: type | None = None) -> np.ndarray:
        if obj is None:
            return self  # type: ignore[return-value]
        packed = obj.__dict__.get("_packed")
        if packed is None:
            raise AttributeError(self.name)
        value = obj.__dict__[self.name] = packed[1].view(self.name, packed[0])
        return value


class _PackedLoads(LinkLoads):
    """A fixed-geometry link's loads as the kernel wrote them, in one block of all links.

    Its fields are views of the block, each made when first read (and kept): a solver's
    iterates, of which only the responses are read (straight from the block, see
    ``_packed``), make none. Otherwise a :class:`LinkLoads`: ``dataclasses.replace``
    gives one holding its own fields, :meth:`LinkLoads.select` a plain one.
    """

    length = _View()  # type: ignore[assignment]
    q_root = _View()  # type: ignore[assignment]
    q_tip = _View()  # type: ignore[assignment]
    forces = _View()  # type: ignore[assignment]
    moments = _View()  # type: ignore[assignment]
    positions = _View()  # type: ignore[assignment]
    ramps = _View()  # type: ignore[assignment]
    ramp_positions = _View()  # type: ignore[assignment]

    def at(self, i: int) -> CantileverLoad:
        """:meth:`LinkLoads.at` read from the block's row ``i``: the same numbers.

        No view of the whole block is made (a single pose's state reads every link's).
        """
        packed = self.__dict__.get("_packed")
        if packed is None:
            return super().at(i)
        block, packing = packed
        row = block[i]
        k, r = packing.k, packing.r
        c = packing.columns

        def field(name: str, shape: tuple[int, ...] | None) -> np.ndarray:
            part = row[c[name][0]]
            return part if shape is None else part.reshape(shape)

        positions = field("positions", None)
        return CantileverLoad.trusted(
            length=float(row[packing.at]),
            q_root=field("q_root", None),
            q_tip=field("q_tip", None),
            forces=field("forces", (k, 3)),
            force_positions=positions,
            moments=field("moments", (k, 3)),
            moment_positions=positions,
            ramps=field("ramps", (r, 3)),
            ramp_positions=field("ramp_positions", None),
        )
