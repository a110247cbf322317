"""What the joints' drives carry: cylinder forces and compliant joints' torques, n poses.

A joint driven by a cylinder passes its subtree's wrench partly through the cylinder,
which pushes on both links at its attachments (:class:`DriveForces`); the forces come
from the joint wrenches and the cylinders' geometry (:func:`drive_forces`), on the rigid
boom in one kernel call (:func:`rigid_drive_forces`, boomkit/_drives.c). The load case's
drive constants are worked out once (:func:`_drive_table`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from boomkit import _drives
from boomkit.kernels import checked

if TYPE_CHECKING:
    from boomkit.statics import LoadCase

checked("_drives")  # built, and from this source

__all__ = ["DriveForces", "drive_forces", "rigid_cylinders", "rigid_drive_forces"]

#: A cylinder whose lever arm about its joint is below this fraction of its length cannot
#: hold it (a thousandth: a force a hundred times a designed cylinder's).
_DEAD_CENTRE = 1e-3


@dataclass(frozen=True)
class DriveForces:
    """What the joints' drives carry at n poses: cylinder forces, compliant torques.

    A cylinder pushes its rod end B with F·d and its base A with −F·d, d the unit vector
    from A to B and F its axial force, compression positive. Holding the driven joint's
    subtree, F·d·(a × (B − J)) = τ, the joint's holding torque (a its axis, J its
    origin): F = τ / (dℓ/dθ), the lever arm dℓ/dθ = d·(a × (B − J)) being the rate at
    which the cylinder lengthens as the joint turns. The pin then carries the rest of the
    joint's wrench: forces, and moments normal to the joint axis (which a cylinder
    cannot carry), but none about it.

    Attributes:
        force: each cylinder's axial force F [N], compression positive, (n, m).
        direction: its direction d in the driven joint's frame, (n, m, 3).
        rod: its rod end B in the driven joint's frame [m], (n, m, 3) (on the bent
            link in second order).
        lever: dℓ/dθ [m], (n, m).
        wrench: its wrench on the driven joint's subtree about the joint origin, joint
            frame, (force [N], moment [N·m]), (n, m, 6).
        torque: each compliant joint's holding torque [N·m] ([N] if prismatic), (n, mc).
        rigid_length: each cylinder's length on the rigid boom [m], (n, m).
        dead: where a cylinder is at dead centre (no lever arm: it cannot hold its
            joint), (n, m) bool; its force there is a placeholder zero and its pose is
            refused (:attr:`boomkit.states.BatchState.dead_centre`).
    """

    force: np.ndarray
    direction: np.ndarray
    rod: np.ndarray
    lever: np.ndarray
    wrench: np.ndarray
    torque: np.ndarray
    rigid_length: np.ndarray
    dead: np.ndarray


def _drive_table(case: LoadCase) -> _DriveTable:
    """What the drive kernels read of ``case`` (worked out once, kept on the case)."""
    table = case.__dict__.get("_drive_table")
    if table is None:
        table = case.__dict__["_drive_table"] = _DriveTable(case)
    return table


class _DriveTable:
    """The drives' constants as the kernels (boomkit/_drives.c) read them."""

    def __init__(self, case: LoadCase) -> None:
        cylinders, compliances = case.cylinders, case.compliances
        self.m, self.mc = len(cylinders), len(compliances)
        self.axes = np.ascontiguousarray(case.cylinder_axes, dtype=float)
        self.joints = np.array([c.joint_id for c in cylinders], dtype=np.int64)
        self.parents = np.array([c.parent_joint for c in cylinders], dtype=np.int64)
        self.compliant = np.array([c.joint_id for c in compliances], dtype=np.int64)
        self.subspaces = np.ascontiguousarray(case.compliance_subspaces, dtype=float)
        #: The rod ends (in the driven joints' frames) and bases (in their parents'), (2, m, 3).
        self.fixed = np.array(
            [
                np.array([c.child_point for c in cylinders], dtype=float).reshape(-1, 3),
                np.array([c.parent_point for c in cylinders], dtype=float).reshape(-1, 3),
            ]
        )

    def outputs(self, n: int) -> tuple[np.ndarray, ...]:
        """Empty force, lever (n, m), held (n, m, 6), torque (n, mc), dead (n, m) bool."""
        m = self.m
        return (
            np.empty((n, m)),
            np.empty((n, m)),
            np.empty((n, m, 6)),
            np.empty((n, self.mc)),
            np.empty((n, m), dtype=bool),
        )

    def forces(
        self, direction: np.ndarray, rod: np.ndarray, length: np.ndarray, out: tuple
    ) -> DriveForces:
        """The :class:`DriveForces` of the geometry and the kernel's outputs ``out``."""
        force, lever, held, torque, dead = out
        drives = object.__new__(DriveForces)
        # Frozen, and shaped by construction: filled without __init__'s eight __setattr__s.
        drives.__dict__.update(
            force=force,
            direction=direction,
            rod=rod,
            lever=lever,
            wrench=held,
            torque=torque,
            rigid_length=length,
            dead=dead,
        )
        return drives


def drive_forces(
    case: LoadCase,
    wrench: np.ndarray,
    direction: np.ndarray,
    rod: np.ndarray,
    rigid_length: np.ndarray,
) -> DriveForces:
    """The drives' forces from the joint wrenches and the cylinders' geometry.

    For every cylinder (axis a, rod end B, direction d) the lever arm is
    d · (a × B) [m] and F = (a · n_j) / lever, n_j the moment of its joint's wrench; it
    pushes its joint's subtree with (F d, B × F d). A compliant joint holds S · w, S its
    motion subspace and w its joint's wrench. One kernel call (boomkit/_drives.c
    ``forces``) for every pose.

    Args:
        case: the load case.
        wrench: the wrench each joint transmits to its subtree, joint frame, (n,
            njoints, 6), from RNEA.
        direction: each cylinder's unit direction (base to rod end) in its joint's frame,
            (n, m, 3).
        rod: its rod end in that frame [m], (n, m, 3).
        rigid_length: its length on the rigid boom [m], (n, m) (carried along).

    A cylinder with no lever arm at a pose (|lever| < 1e-3 of its length, or NaN: it
    points through its joint) carries a placeholder zero force there and is flagged in
    :attr:`DriveForces.dead`: the pose is refused, not the batch.
    """
    table = _drive_table(case)
    direction = np.ascontiguousarray(direction, dtype=float)
    rod = np.ascontiguousarray(rod, dtype=float)
    rigid_length = np.ascontiguousarray(rigid_length, dtype=float)
    out = table.outputs(wrench.shape[0])
    _drives.forces(
        np.ascontiguousarray(wrench, dtype=float),
        table.axes,
        table.joints,
        table.compliant,
        table.subspaces,
        _DEAD_CENTRE,
        direction,
        rod,
        rigid_length,
        *out,
    )
    return table.forces(direction, rod, rigid_length, out)


def rigid_drive_forces(case: LoadCase, liMi: np.ndarray, wrench: np.ndarray) -> DriveForces:
    """:func:`drive_forces` with the cylinders on the rigid geometry ``liMi``.

    :func:`rigid_cylinders` and :func:`drive_forces` in one kernel call
    (boomkit/_drives.c ``rigid``).
    """
    table = _drive_table(case)
    n, m = wrench.shape[0], table.m
    direction, rod, length = np.empty((n, m, 3)), np.empty((n, m, 3)), np.empty((n, m))
    out = table.outputs(n)
    _drives.rigid(
        np.ascontiguousarray(wrench, dtype=float),
        table.axes,
        table.joints,
        table.compliant,
        table.subspaces,
        _DEAD_CENTRE,
        np.ascontiguousarray(liMi, dtype=float),
        table.fixed,
        direction,
        rod,
        length,
        *out,
    )
    return table.forces(direction, rod, length, out)


def rigid_cylinders(case: LoadCase, liMi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each cylinder's direction in its joint's frame (n, m, 3) and length [m] (n, m), rigid.

    The chord from the base A (parent joint's frame) to the rod end B placed by the
    driven joint's liMi = (R, t): c = R B + t − A, ℓ = |c|, d = Rᵀ c / ℓ (one kernel
    call, boomkit/_drives.c ``cylinders``).
    """
    table = _drive_table(case)
    n = liMi.shape[0]
    direction, length = np.empty((n, table.m, 3)), np.empty((n, table.m))
    _drives.cylinders(
        np.ascontiguousarray(liMi, dtype=float), table.joints, table.fixed, direction, length
    )
    return direction, length
