"""The interface every theory of the engine implements, and the registry of theories.

A theory decides how the loads and the deflection of a boom meet: ``linear`` computes
the loads on the rigid geometry and stops there; ``second-order`` iterates them to
equilibrium on the bent one. The :class:`~boomkit.deflection.Engine` runs the steps
every theory shares (rigid statics, beam loads, beam responses, the deflected chain) and
asks its :class:`Theory` only what differs:

* which extra sections it needs on every link (:attr:`Theory.nodes`,
  :attr:`Theory.load_sites`),
* how it adjusts the loads before the first response (:meth:`Theory.prepare`: point
  couples at its nodes),
* the axial shortening of a bent link (:meth:`Theory.shortening`),
* what it does once the first response is known (:meth:`Theory.solve`).

A theory is registered by name (:func:`register_theory`); the engine, the ``--theory``
option and :data:`THEORIES` read the registry.
"""

from __future__ import annotations

from collections.abc import KeysView, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar, NamedTuple, TypeVar

import numpy as np

from boomkit import _second_order
from boomkit.errors import ArgumentError, BoomkitError
from boomkit.statics import DriveForces, LinkLoads

if TYPE_CHECKING:
    from boomkit.deflection import Engine

__all__ = [
    "THEORIES",
    "Chain",
    "Evaluation",
    "Response",
    "Theory",
    "register_theory",
    "theory_named",
]


class Response(NamedTuple):
    """One link's sections and their response, in its beam frame.

    Attributes:
        x: section positions [m], (n, s).
        disp: their displacements [m], (n, s, 3).
        rot: their rotation vectors [rad], (n, s, 3).
    """

    x: np.ndarray
    disp: np.ndarray
    rot: np.ndarray


#: The deflected chain: the section transforms where something rides ((link, site) →
#: (n, 4, 4); and (drives.TURN, joint) → the turn δθ [rad] (n,) of each joint a
#: cylinder drives), the deflected joint placements (n, joints, 4, 4), and the rigid and
#: deflected frame placements (n, frames, 4, 4) (only the endpoint's unless all frames).
Chain = tuple[dict[tuple[int, int], np.ndarray], np.ndarray, np.ndarray, np.ndarray]


@dataclass(frozen=True)
class Evaluation:
    """What an evaluation of the engine has computed so far, for n poses.

    Attributes:
        q: joint values [rad] or [m], (n, nv).
        liMi: rigid joint placements in their parents, (n, joints, 4, 4).
        oMi: rigid joint placements in the base frame, (n, joints, 4, 4).
        spans: current span of every flexible link [m], (n, links).
        key: the sensor fractions of the spans.
        points: how many point loads of every link the load case gives (before the
            theory's own, see :meth:`Theory.prepare`).
        all_frames: whether the chain holds every frame or the endpoint's only.
        gravity: gravity torques [N·m] or [N], (n, nv).
        static: static joint torques [N·m] or [N], (n, nv).
        wrench: joint wrenches [N, N·m], (n, joints, 6).
        loads: every link's loads.
        responses: every link's sections and response.
        chain: the deflected chain.
        iterations: the theory's iterations per pose, 0 when it does not iterate, (n,).
        refused: poses the theory refused to solve, (n,) bool, or ``None``.
        check_buckling: whether the theory is to refuse an equilibrium past buckling
            that the loads do not excite (second order's sideways probe); the
            intermediate iterates of a solver, whose final answer is checked, skip it.
        drives: the forces of the joints' drives (cylinders, compliant joints) the chain
            was composed with, ``None`` for a boom without drives.
    """

    q: np.ndarray
    liMi: np.ndarray
    oMi: np.ndarray
    spans: np.ndarray
    key: tuple[float, ...]
    points: Sequence[int]
    all_frames: bool
    gravity: np.ndarray
    static: np.ndarray
    wrench: np.ndarray
    loads: Sequence[LinkLoads]
    responses: Sequence[Response]
    chain: Chain
    iterations: np.ndarray
    refused: np.ndarray | None = None
    check_buckling: bool = True
    drives: DriveForces | None = None


class Theory:
    """How loads and deflection meet; the base is the linear theory's behaviour.

    One instance serves one engine (it may cache what depends on that engine's links).
    A subclass sets :attr:`name` and overrides what differs, then is registered with
    :func:`register_theory` to be known by name.
    """

    #: The name users give (``--theory NAME``, ``theory="NAME"``).
    name: ClassVar[str] = ""
    #: Span fractions of every link where the theory wants the response and puts point
    #: couples (starting at zero, see :meth:`prepare`); none by default.
    nodes: ClassVar[np.ndarray] = np.zeros(0)
    #: Whether the theory also wants the response at every point load of a link that is
    #: not one of its child joints (those are sections already).
    load_sites: ClassVar[bool] = False

    def counts(self, children: int, points: int) -> tuple[int, int]:
        """How many extra sections a link has: at the nodes, at its own point loads.

        Args:
            children: the link's child joints.
            points: its point loads given by the load case (the child joints first).
        """
        return self.nodes.size, points - children if self.load_sites else 0

    def with_couples(
        self, loads: LinkLoads, L: np.ndarray, couples: np.ndarray | None = None
    ) -> LinkLoads:
        """A link's loads with point couples [N·m] at the nodes, zero when ``None``.

        Args:
            loads: the link's loads.
            L: its current span [m], (n,).
            couples: the couples, beam frame, (n, nodes, 3).
        """
        n, m = L.shape[0], self.nodes.size
        source = loads.forces
        k = source.shape[1]
        forces, moments = np.empty((n, k + m, 3)), np.empty((n, k + m, 3))
        positions = np.empty((n, k + m))
        # One kernel call: the loads then the nodes (second order builds these every
        # iteration). The engine's own arrays, shaped by construction: no checks.
        _second_order.nodes(
            source, loads.moments, couples, loads.positions, L, self.nodes,
            forces, moments, positions,
        )  # fmt: skip
        return LinkLoads.trusted(
            length=loads.length,
            q_root=loads.q_root,
            q_tip=loads.q_tip,
            forces=forces,
            moments=moments,
            positions=positions,
            ramps=loads.ramps,
            ramp_positions=loads.ramp_positions,
        )

    def prepare(self, loads: Sequence[LinkLoads], spans: np.ndarray) -> Sequence[LinkLoads]:
        """The loads of the first response: the load case's, plus zero couples at the nodes.

        Args:
            loads: every link's loads from the load case.
            spans: the current spans [m], (n, links).
        """
        if not self.nodes.size:
            return loads
        return [self.with_couples(ld, spans[:, k]) for k, ld in enumerate(loads)]

    def shortening(
        self,
        engine: Engine,
        k: int,
        key: tuple[float, ...],
        x: np.ndarray,
        L: np.ndarray,
        rot: np.ndarray,
        fixed: bool,
    ) -> np.ndarray | None:
        """How far the sections of link ``k`` move back along its span [m], (n, s).

        ``None`` (the default) leaves the beam's responses as they are.

        Args:
            engine: the engine.
            k: the link's index.
            key: the sensor fractions.
            x: the section positions [m], (n, s).
            L: the current span [m], (n,).
            rot: the sections' rotation vectors [rad], (n, s, 3).
            fixed: whether the link's geometry is fixed (its sections the same in every
                pose).
        """
        return None

    def solve(self, engine: Engine, first: Evaluation, skip_implausible: bool) -> Evaluation:
        """The theory's answer from the first response (the default: that response).

        Not called when the caller gives the links' shapes.

        Args:
            engine: the engine, whose steps (:meth:`~boomkit.deflection.Engine.responses`,
                :meth:`~boomkit.deflection.Engine.compose`, ...) the theory may rerun.
            first: the evaluation with the loads from the rigid geometry.
            skip_implausible: refuse, rather than solve, poses whose first answer is
                implausible (:meth:`boomkit.states.BatchState.implausible`).

        Raises:
            BoomkitError: the theory finds no answer.
        """
        return first


_REGISTRY: dict[str, type[Theory]] = {}
#: The names of the registered theories, a live view of the registry.
THEORIES: KeysView[str] = _REGISTRY.keys()

_T = TypeVar("_T", bound=type[Theory])


def register_theory(cls: _T) -> _T:
    """Make a theory known by its name (usable as a class decorator).

    Raises:
        BoomkitError: the class has no name, or another theory has it.
    """
    if not (isinstance(cls, type) and issubclass(cls, Theory)):
        raise ArgumentError("cls", cls, "a Theory subclass with a name", "register_theory")
    name = cls.name
    if not isinstance(name, str) or not name:
        raise BoomkitError(f"theory {cls.__name__} has no name")
    if _REGISTRY.get(name, cls) is not cls:
        raise BoomkitError(f"a theory named '{name}' is already registered")
    _REGISTRY[name] = cls
    return cls


def theory_named(name: str) -> Theory:
    """A new instance of the theory registered as ``name``.

    Raises:
        BoomkitError: no theory has that name.
    """
    cls = _REGISTRY.get(name)
    if cls is None:
        raise BoomkitError(f"unknown theory '{name}'; use {' or '.join(THEORIES)}")
    return cls()
