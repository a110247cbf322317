"""The joints' drives in the engine: cylinders and compliant joints.

The engine (:mod:`boomkit.deflection`) models every flexible link as a cantilever
clamped at its joint. A joint driven by a ``<cylinder>`` is not clamped: its holding
torque is carried by the cylinder's axial force (:class:`~boomkit.statics.DriveForces`,
loaded onto both links by :func:`~boomkit.statics.beam_loads`), and the joint turns
until the cylinder, from its base riding on the bent parent link to its rod end riding
on the bent child link, is as long as its force leaves it: ℓ₀ − F/K (K = ∞ for a rigid
cylinder). A ``<compliance>`` turns its joint by −τ/k. :class:`Drives` holds what one
engine needs for that: where every attachment rides, the turns, what is reported.

Signs: F is compression positive (a compressed cylinder pushes its rod end away from
its base, along d = (B − A)/|B − A|); τ is the holding torque about the joint axis a
(RNEA's); a joint's turn δθ is about a (right hand), so a compliant joint holding a
positive τ turns by a negative δθ (it yields to its load).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from boomkit.errors import LoadError
from boomkit.kinematics import EYE4, cross3, dot3, rodrigues_terms
from boomkit.states import BatchState, CompliantJoint, CylinderState
from boomkit.statics import DriveForces, drive_forces, rigid_cylinders, rigid_drive_forces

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


def _relative(oD: np.ndarray, i: int, j: int) -> np.ndarray:
    """Placements of joint j's frame in joint i's, (n, 4, 4)."""
    rot = np.swapaxes(oD[:, i, :3, :3], 1, 2)
    out = np.repeat(EYE4[None], oD.shape[0], axis=0)
    out[:, :3, :3] = rot @ oD[:, j, :3, :3]
    out[:, :3, 3] = np.einsum("nij,nj->ni", rot, oD[:, j, :3, 3] - oD[:, i, :3, 3])
    return out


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
        self._stiffness = np.array([c.stiffness for c in case.cylinders])
        self._rod_points = np.array([c.child_point for c in case.cylinders]).reshape(-1, 3)
        self._base_points = np.array([c.parent_point for c in case.cylinders]).reshape(-1, 3)
        # Every attachment on a bending link, in link order (as points() gathers them):
        # its link's jRb, its point, its cylinder, rod end or base.
        flat = [
            (t.link.jRb, point, c, rod_end)
            for t in engine.tables
            for (c, rod_end), point in zip(t.drives, t.drive_points, strict=True)
        ]
        #: (indices into the attachments, cylinders) of the rod ends and of the bases.
        self._slots = tuple(
            np.array([(i, f[2]) for i, f in enumerate(flat) if f[3] == end], dtype=int)
            .reshape(-1, 2)
            .T
            for end in (True, False)
        )
        self._joint_points = np.array([f[1] for f in flat]).reshape(-1, 3)
        self._beam_points = np.array([f[0].T @ f[1] for f in flat]).reshape(-1, 3)
        self._jRb = np.array([f[0] for f in flat]).reshape(-1, 3, 3)

    def points(self, responses: Sequence[Response]) -> tuple[np.ndarray, np.ndarray]:
        """The cylinders' attachments carried by the sections they ride on, (n, m, 3) each.

        The rod ends in their driven joints' frames, the bases in their parent joints'.
        A point p on the section at s moves to p + u + (R − I)(p − s e), R = exp(r)
        (Rodrigues on the offset, in the beam frames, every attachment at once).
        """
        engine = self.engine
        m = len(self.case.cylinders)
        n = responses[0].x.shape[0] if responses else 0
        rod = np.broadcast_to(self._rod_points, (n, m, 3)).copy()
        base = np.broadcast_to(self._base_points, (n, m, 3)).copy()
        us, ws, xs = [], [], []
        for t, site, r in zip(engine.tables, engine.sites, responses, strict=True):
            if t.drives:
                first = len(site.child_joints) + len(site.frames)
                block = slice(first, first + len(t.drives))
                us.append(r.disp[:, block])
                ws.append(r.rot[:, block])
                xs.append(r.x[:, block])
        if not xs:
            return rod, base
        u, w, x = (np.concatenate(a, axis=1) for a in (us, ws, xs))
        v = np.broadcast_to(self._beam_points, u.shape).copy()
        v[..., 0] -= x  # the offset from the section, beam frame (x along the span)
        a, b = rodrigues_terms(dot3(w, w)[..., None])
        wv = cross3(w, v)
        moved = u + a * wv + b * cross3(w, wv)  # beam frame
        # jRb · moved, column by column (cheaper than einsum for 3 × 3).
        jRb = self._jRb
        carried = self._joint_points + jRb[:, :, 0] * moved[..., 0:1]
        carried += jRb[:, :, 1] * moved[..., 1:2] + jRb[:, :, 2] * moved[..., 2:3]
        rods, bases = self._slots
        if rods[0].size:
            rod[:, rods[1]] = carried[:, rods[0]]
        if bases[0].size:
            base[:, bases[1]] = carried[:, bases[0]]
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
        zero and the pose is refused, not the batch.
        """
        case = self.case
        out = {c.joint_id: -forces.torque[:, k] / c.k for k, c in enumerate(case.compliances)}
        if not case.cylinders:
            return out
        rod, base = self.points(responses)
        sites = self.engine.joint_site
        # The driven joint's frame in its parent's, on the bent parent link, (n, m, 4, 4).
        place = np.stack(
            [
                liMi[:, c.joint_id]
                if c.joint_id not in sites
                else transforms[sites[c.joint_id]] @ liMi[:, c.joint_id]
                for c in case.cylinders
            ],
            axis=1,
        )
        required = forces.rigid_length - forces.force / self._stiffness
        axis = case.cylinder_axes
        # The rod end turned by θ about the axis (Rodrigues): along + cos θ · normal +
        # sin θ · a × normal; the chord from the base is fixed + cos θ · normal + sin θ ·
        # side with normal ⊥ side and |normal| = |side|, so ℓ² = C + P cos θ + Q sin θ.
        along = dot3(rod, axis)[..., None] * axis
        parts = place[..., :3, :3] @ np.stack([rod - along, cross3(axis, rod), along], axis=-1)
        normal, side = parts[..., 0], parts[..., 1]
        fixed = parts[..., 2] + place[..., :3, 3] - base
        big_c = dot3(fixed, fixed) + dot3(normal, normal)
        p, q = 2.0 * dot3(fixed, normal), 2.0 * dot3(fixed, side)
        phi = np.arctan2(q, p)
        # Of the two roots φ ± α, the one near θ = 0 (ℓ(0) is within the bending of the
        # required length).
        alpha = np.arccos((required * required - big_c) / np.hypot(p, q))
        theta = phi - np.where(phi >= 0.0, alpha, -alpha)
        # Out of reach where all is finite: a force so large the cylinder cannot give
        # that far. Non-finite bending is refused later, as no finite deflection.
        lost = np.isnan(theta) & np.isfinite(big_c) & np.isfinite(required)
        # A cylinder at dead centre or out of reach holds nothing: its pose is refused.
        theta = np.where(lost | forces.dead, 0.0, theta)
        for k, c in enumerate(case.cylinders):
            out[c.joint_id] = theta[:, k]
            transforms[(TURN, c.joint_id)] = theta[:, k]
            transforms[(LOST, c.joint_id)] = lost[:, k]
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

        Args:
            wrench: the joint wrenches (RNEA), (n, joints, 6).
            liMi: the rigid joint placements, (n, joints, 4, 4).
            chain: on this deflected chain, composed from ``responses`` (second order:
                each cylinder from its base on the bent parent link to its rod end on the
                bent child); ``None``: on the rigid boom.
            responses: the links' responses the chain was composed from.
        """
        case = self.case
        if not (case.cylinders or case.compliances):
            return None
        if chain is None:
            return rigid_drive_forces(case, liMi, wrench)
        oD = chain[1]
        rods, bases = self.points(responses)
        direction = np.zeros(rods.shape)
        for c, cyl in enumerate(case.cylinders):
            # The base in the driven joint's frame: through the parent joint's.
            rel = _relative(oD, cyl.joint_id, cyl.parent_joint)
            local = np.einsum("nij,nj->ni", rel[:, :3, :3], bases[:, c]) + rel[:, :3, 3]
            chord = rods[:, c] - local
            direction[:, c] = chord / np.sqrt(dot3(chord, chord))[:, None]
        return drive_forces(case, wrench, direction, rods, rigid_cylinders(case, liMi)[1])

    def report(self, ev: Evaluation) -> tuple[np.ndarray, ...]:
        """Cylinder forces, deflected lengths and stroke changes (n, m), joint turns (n, nv).

        The length is ℓ₀ − F/K: the joint turned until the cylinder between the bent
        links is that long (:meth:`turns`, exactly). Then the cylinders' lever arms [m]
        and why each cannot hold its pose (:data:`HELD`, :data:`DEAD_CENTRE`,
        :data:`OUT_OF_REACH`), (n, m).
        """
        engine = self.engine
        n = ev.q.shape[0]
        m = len(self.case.cylinders)
        turns = np.zeros((n, engine.nv))
        codes = np.zeros((n, m), dtype=np.int8)
        if ev.drives is None:
            zero = np.zeros((n, m))
            return zero, zero, zero, turns, zero, codes
        transforms = ev.chain[0]
        for c, cyl in enumerate(self.case.cylinders):
            lost = transforms.get((LOST, cyl.joint_id))
            if lost is not None:
                codes[:, c] = np.where(lost, OUT_OF_REACH, HELD)
        codes[ev.drives.dead] = DEAD_CENTRE
        stroke = -ev.drives.force / self._stiffness
        length = ev.drives.rigid_length + stroke
        for c, comp in enumerate(self.case.compliances):
            turns[:, engine.column[comp.joint_id]] = -ev.drives.torque[:, c] / comp.k
        for cyl in self.case.cylinders:
            turns[:, engine.column[cyl.joint_id]] = ev.chain[0][(TURN, cyl.joint_id)]
        return ev.drives.force, length, stroke, turns, ev.drives.lever, codes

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
