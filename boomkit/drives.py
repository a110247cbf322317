"""The joints' drives in the engine: cylinders and compliant joints.

The engine (:mod:`boomkit.deflection`) models every flexible link as a cantilever
clamped at its joint. A joint driven by a ``<cylinder>`` is not clamped: its holding
torque is carried by the cylinder's axial force (:class:`~boomkit.drive_forces.DriveForces`,
loaded onto both links by :func:`~boomkit.statics.beam_loads`), and the joint turns
until the cylinder, from its base riding on the bent parent link to its rod end riding
on the bent child link, is as long as its force leaves it: ℓ₀ − F/K (K = ∞ for a rigid
cylinder). A ``<compliance>`` turns its joint by −τ/k. :class:`Drives` holds what one
engine needs for that: where every attachment rides, the turns, what is reported. The
sums are compiled (boomkit/_drives.c), one kernel call per stage for any number of poses.

Signs: F is compression positive (a compressed cylinder pushes its rod end away from
its base, along d = (B − A)/|B − A|); τ is the holding torque about the joint axis a
(RNEA's); a joint's turn δθ is about a (right hand), so a compliant joint holding a
positive τ turns by a negative δθ (it yields to its load).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from boomkit import _drives
from boomkit.drive_forces import _DEAD_CENTRE, DriveForces, _drive_table, rigid_drive_forces
from boomkit.errors import LoadError
from boomkit.states import BatchState, CompliantJoint, CylinderState

if TYPE_CHECKING:
    from boomkit.deflection import Engine
    from boomkit.theories.base import Chain, Evaluation, Response

__all__ = ["DEAD_CENTRE", "HELD", "LOST", "OUT_OF_REACH", "TURN", "Drives"]

#: The key of a cylinder-driven joint's turn δθ [rad], (n,), in a chain's transforms:
#: (TURN, joint id).
TURN = -1
#: The key of where a cylinder cannot reach the length its force needs, (n,) bool (as
#: 0/1), in a chain's transforms: (LOST, joint id).
LOST = -2
#: Why a pose's cylinder cannot hold it (:attr:`boomkit.states.BatchState.cylinder_refusal`).
HELD, DEAD_CENTRE, OUT_OF_REACH = 0, 1, 2


class Drives:
    """The drives of one engine's boom: where the cylinders ride, the turns, the report.

    The attachments ride on their links' sections after the frames
    (:attr:`boomkit.statics.LinkTable.drive_points`), so every response has them.

    Args:
        engine: the engine (its load case, tables and sites are read once).

    Attributes:
        giving: the Pinocchio ids of the joints that turn (driven or compliant).
    """

    def __init__(self, engine: Engine) -> None:
        self.engine = engine
        case = engine.case
        self.case = case
        self.giving = (
            *(c.joint_id for c in case.cylinders),
            *(c.joint_id for c in case.compliances),
        )
        table = _drive_table(case)
        self._table = table
        self._stiffness = np.array([c.stiffness for c in case.cylinders], dtype=float)
        self._k = np.array([c.k for c in case.compliances], dtype=float)
        # Every attachment on a bending link, in link order: (its link, its site among
        # the link's sections, its cylinder, 1 for a rod end and 0 for a base), and (its
        # point in the beam frame, in the joint frame, the link's jRb) (boomkit/_drives.c).
        slots, geometry = [], []
        for k, (t, site) in enumerate(zip(engine.tables, engine.sites, strict=True)):
            first = len(site.child_joints) + len(site.frames)
            for i, ((c, rod_end), point) in enumerate(zip(t.drives, t.drive_points, strict=True)):
                slots.append((k, first + i, c, int(rod_end)))
                jRb = t.link.jRb
                geometry.append(np.concatenate([jRb.T @ point, point, jRb.ravel()]))
        self._slots = np.array(slots, dtype=np.int64).reshape(-1, 4)
        self._geometry = np.array(geometry, dtype=float).reshape(-1, 15)
        column = engine.column
        self._cylinder_column = np.array(
            [column[c.joint_id] for c in case.cylinders], dtype=np.int64
        )
        self._compliant_column = np.array(
            [column[c.joint_id] for c in case.compliances], dtype=np.int64
        )

    def points(self, responses: Sequence[Response]) -> tuple[np.ndarray, np.ndarray]:
        """The cylinders' attachments carried by the sections they ride on, (n, m, 3) each.

        The rod ends in their driven joints' frames, the bases in their parent joints'.
        A point p on the section at s moves to p + jRb (u + (R − I) v), v = jRbᵀ p − s e
        its offset from the section in the beam frame, R = exp(r) (Rodrigues), u and r the
        section's displacement and rotation: one kernel call (boomkit/_drives.c
        ``points``) for every attachment and pose.
        """
        m = len(self.case.cylinders)
        n = responses[0].x.shape[0] if responses else 0
        rod, base = np.empty((n, m, 3)), np.empty((n, m, 3))
        _drives.points(responses, self._slots, self._geometry, self._table.fixed, rod, base)
        return rod, base

    def turns(
        self,
        responses: Sequence[Response],
        liMi: np.ndarray,
        transforms: dict,
        forces: DriveForces,
    ) -> dict[int, np.ndarray]:
        """Each giving joint's turn δθ about its axis [rad] ([m] if prismatic), (n,) by joint.

        A compliant joint turns by δθ = −τ/k. A cylinder-driven joint turns until the
        cylinder between the bent links is ℓ₀ − F/K, solved in closed form (its length
        squared is a sinusoid of the turn); to first order δθ = (ℓ_required − ℓ)/(dℓ/dθ),
        dℓ/dθ = d·(a × (B − J)) the lever arm. The turns of other joints move both ends
        of a cylinder alike, so every cylinder is solved at once in its parent joint's
        frame. The cylinders' turns are also kept in ``transforms`` under (:data:`TURN`,
        joint), and where a cylinder cannot reach the length its force needs (its lever
        arm all but gone) under (:data:`LOST`, joint): that pose's turn is a placeholder
        zero and the pose is refused, not the batch. One kernel call (boomkit/_drives.c
        ``turns``) carries the attachments and solves every joint and pose; each joint's
        turns are a contiguous (n,) row.
        """
        case, table = self.case, self._table
        n, m = liMi.shape[0], table.m
        theta, lost = np.empty((m, n)), np.empty((m, n), dtype=bool)
        compliant = np.empty((table.mc, n))
        sites = self.engine.joint_site
        _drives.turns(
            responses,
            self._slots,
            self._geometry,
            table.fixed,
            np.ascontiguousarray(liMi, dtype=float),
            table.joints,
            [
                None if c.joint_id not in sites else transforms[sites[c.joint_id]]
                for c in case.cylinders
            ],
            table.axes,
            np.ascontiguousarray(forces.force, dtype=float),
            np.ascontiguousarray(forces.rigid_length, dtype=float),
            np.ascontiguousarray(forces.dead, dtype=bool),
            self._stiffness,
            np.ascontiguousarray(forces.torque, dtype=float),
            self._k,
            theta,
            lost,
            compliant,
        )
        out = {c.joint_id: compliant[k] for k, c in enumerate(case.compliances)}
        for k, c in enumerate(case.cylinders):
            out[c.joint_id] = transforms[(TURN, c.joint_id)] = theta[k]
            transforms[(LOST, c.joint_id)] = lost[k]
        return out

    def refusal(self, state: BatchState, i: int, pose: int) -> LoadError | None:
        """The one-line error of pose ``i`` of ``state`` if a cylinder cannot hold it.

        Args:
            state: the evaluated poses.
            i: the pose's index in ``state``.
            pose: its index where the caller names it.
        """
        codes = state.cylinder_refusal
        if codes is None or not codes.size or not codes[i].any():
            return None
        k = int(np.flatnonzero(codes[i])[0])
        joint = self.case.cylinders[k].joint
        lever = float(state.cylinder_lever[i, k]) if state.cylinder_lever is not None else 0.0
        if codes[i, k] == DEAD_CENTRE:
            return LoadError(
                f"the cylinder of joint '{joint}' points through its joint at pose {pose} "
                f"(lever arm {lever:.3g} m, dead centre): it cannot hold the joint there; "
                "move its attachments or the joint"
            )
        assert state.cylinder_force is not None and state.cylinder_length is not None
        return LoadError(
            f"the cylinder of joint '{joint}' cannot shorten to "
            f"{float(state.cylinder_length[i, k]):.4g} m at pose {pose} (its force "
            f"{float(state.cylinder_force[i, k]):.4g} N over its stiffness): its lever arm "
            f"{lever:.3g} m is all but gone there; move its attachments or stiffen it"
        )

    def refuse(self, state: BatchState, start: int = 0) -> None:
        """Raise :meth:`refusal` for the first pose of ``state`` a cylinder cannot hold.

        Raises:
            LoadError: naming the joint and the pose (``start`` plus its index).
        """
        codes = state.cylinder_refusal
        if codes is None or not codes.any():
            return
        i = int(np.flatnonzero(codes.any(axis=1))[0])
        error = self.refusal(state, i, start + i)
        assert error is not None
        raise error

    def forces(
        self,
        wrench: np.ndarray,
        liMi: np.ndarray,
        chain: Chain | None = None,
        responses: Sequence[Response] = (),
    ) -> DriveForces | None:
        """The drives' forces from the joint wrenches; ``None`` for a boom without drives.

        On a chain, one kernel call (boomkit/_drives.c ``bent``): the attachments carried,
        the base brought into the driven joint's frame through the deflected joints
        (oD_i⁻¹ oD_p), the direction of the chord, and the forces as
        :func:`~boomkit.drive_forces.drive_forces` with the rigid lengths.

        Args:
            wrench: the joint wrenches (RNEA), (n, joints, 6).
            liMi: the rigid joint placements, (n, joints, 4, 4).
            chain: on this deflected chain, composed from ``responses`` (second order:
                each cylinder from its base on the bent parent link to its rod end on the
                bent child); ``None``: on the rigid boom.
            responses: the links' responses the chain was composed from.
        """
        case, table = self.case, self._table
        if not (case.cylinders or case.compliances):
            return None
        if chain is None:
            return rigid_drive_forces(case, liMi, wrench)
        n, m = wrench.shape[0], table.m
        direction, rod, length = np.empty((n, m, 3)), np.empty((n, m, 3)), np.empty((n, m))
        out = table.outputs(n)
        _drives.bent(
            np.ascontiguousarray(wrench, dtype=float),
            table.axes,
            table.joints,
            table.compliant,
            table.subspaces,
            _DEAD_CENTRE,
            responses,
            self._slots,
            self._geometry,
            table.fixed,
            np.ascontiguousarray(chain[1], dtype=float),
            table.parents,
            np.ascontiguousarray(liMi, dtype=float),
            direction,
            rod,
            length,
            *out,
        )
        return table.forces(direction, rod, length, out)

    def report(self, ev: Evaluation) -> tuple[np.ndarray, ...]:
        """Cylinder forces, deflected lengths and stroke changes (n, m), joint turns (n, nv).

        The length is ℓ₀ − F/K: the joint turned until the cylinder between the bent
        links is that long (:meth:`turns`, exactly). Then the cylinders' lever arms [m]
        and why each cannot hold its pose (:data:`HELD`, :data:`DEAD_CENTRE`,
        :data:`OUT_OF_REACH`), (n, m). One kernel call (boomkit/_drives.c ``report``).
        """
        engine = self.engine
        n = ev.q.shape[0]
        m = len(self.case.cylinders)
        if ev.drives is None:
            zero = np.zeros((n, m))
            codes = np.full((n, m), HELD, dtype=np.int8)
            return zero, zero, zero, np.zeros((n, engine.nv)), zero, codes
        turns = np.empty((n, engine.nv))
        codes = np.empty((n, m), dtype=np.int8)
        drives = ev.drives
        transforms = ev.chain[0]
        length, stroke = np.empty((n, m)), np.empty((n, m))
        _drives.report(
            np.ascontiguousarray(drives.force, dtype=float),
            np.ascontiguousarray(drives.rigid_length, dtype=float),
            np.ascontiguousarray(drives.dead, dtype=bool),
            self._stiffness,
            [np.ascontiguousarray(transforms[(TURN, c.joint_id)]) for c in self.case.cylinders],
            [_flags(transforms.get((LOST, c.joint_id))) for c in self.case.cylinders],
            np.ascontiguousarray(drives.torque, dtype=float),
            self._k,
            self._cylinder_column,
            self._compliant_column,
            length,
            stroke,
            turns,
            codes,
        )
        return drives.force, length, stroke, turns, drives.lever, codes

    def unheld(self, ev: Evaluation) -> np.ndarray | None:
        """The poses of an evaluation a cylinder cannot hold, (n,) bool; ``None`` without drives.

        Where :meth:`report`'s codes are not :data:`HELD` (the same rule, in one kernel
        call: boomkit/_drives.c ``unheld``), without the rest of the report: what a
        solver's answer is judged by before any state of it is made.
        """
        if ev.drives is None:
            return None
        out = np.empty(ev.q.shape[0], dtype=bool)
        transforms = ev.chain[0]
        _drives.unheld(
            np.ascontiguousarray(ev.drives.dead, dtype=bool),
            [_flags(transforms.get((LOST, c.joint_id))) for c in self.case.cylinders],
            out,
        )
        return out

    def cylinder_states(self, state: BatchState, i: int) -> tuple[CylinderState, ...]:
        """Pose ``i``'s cylinders."""
        assert state.cylinder_force is not None and state.cylinder_length is not None
        assert state.stroke_change is not None and state.joint_turn is not None
        column = self.engine.column
        return tuple(
            CylinderState(
                joint=c.joint,
                force=float(state.cylinder_force[i, m]),
                length=float(state.cylinder_length[i, m]),
                stroke_change=float(state.stroke_change[i, m]),
                joint_turn=float(state.joint_turn[i, column[c.joint_id]]),
            )
            for m, c in enumerate(self.case.cylinders)
        )

    def compliant_joints(self, state: BatchState, i: int) -> tuple[CompliantJoint, ...]:
        """Pose ``i``'s compliant joints."""
        assert state.joint_turn is not None
        column = self.engine.column
        return tuple(
            CompliantJoint(
                joint=c.joint,
                torque=float(state.static_torque[i, column[c.joint_id]]),
                joint_turn=float(state.joint_turn[i, column[c.joint_id]]),
            )
            for c in self.case.compliances
        )


def _flags(lost: np.ndarray | None) -> np.ndarray | None:
    """Where a cylinder is out of reach, as the kernels read it (``None``: nowhere)."""
    return None if lost is None else np.ascontiguousarray(lost, dtype=bool)
