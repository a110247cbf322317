"""The engine: rigid statics, beam loads, beam responses and the deflected chain.

One implementation for one pose and a million alike: every array has a leading pose
axis, and every stage's loops over the poses and joints are compiled kernels
(``boomkit/_*.c``) the Python here feeds the model's constants. :class:`Engine` takes
the rigid-body results of a kinematic backend (:mod:`boomkit.kinematics`: the compiled
evaluation of the model, or Pinocchio pose by pose, the reference), turns them into
each flexible link's cantilever loads (:mod:`boomkit.statics`), bends every link
(:mod:`boomkit.beam`) and composes the deflected chain: every joint and frame that
rides on a flexible link is carried by the section it sits at (its projection onto the
span), so each distal link is carried by the bent proximal ones, for any tree. A joint
whose drive gives (a ``<cylinder>`` that must keep its length between the bent links, a
``<compliance>``) turns about its axis on top of that (:meth:`Engine.compose`).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator, Sequence
from contextlib import AbstractContextManager, contextmanager
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import pinocchio as pin

from boomkit import _chain, _loads
from boomkit.drive_forces import DriveForces
from boomkit.drives import Drives
from boomkit.errors import PoseError
from boomkit.kernels import checked
from boomkit.kinematics import (
    EYE3,
    Kinematics,
    PinocchioKinematics,
    VectorKinematics,
    motion_subspaces,
)
from boomkit.link_loads import LinkLoads
from boomkit.model import BoomModel, Load
from boomkit.states import (
    BatchState,
    LinkDeflection,
    PoseState,
    _trusted,
    implausible_poses,
    measures,
)
from boomkit.statics import (
    LoadCase,
    beam_loads,
    current_spans,
    euler_ratios,
    external_wrenches,
    load_points,
)
from boomkit.stress import links_stress, stressed
from boomkit.theories import DEFAULT_THEORY, Chain, Evaluation, Response, Theory, theory_named
from boomkit.threads import BATCH, one_blas_thread

checked("_chain")  # built, and from this source

__all__ = ["Engine", "Shape", "section_placements"]

#: A deflected shape replacing the beam model on one link: section positions (n, s) [m]
#: → their displacements [m] and rotation vectors [rad], both (n, s, 3), beam frame.
Shape = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


def section_placements(
    axis: np.ndarray, x: np.ndarray, displacement: np.ndarray, rotation: np.ndarray
) -> np.ndarray:
    """Rigid motions, in the joint frame, of the material attached to sections of links.

    A point p attached to the section at s maps to R (p − s·e) + s·e + u, with u and
    R = exp(r) the section's displacement and rotation, e the span axis: the engine's
    section transforms (:func:`boomkit._chain.sections`, the same kernel).

    Args:
        axis: the span axis e of each section's link, in its joint frame, (s, 3).
        x: section positions [m], (n, s).
        displacement: their displacements u in the joint frame [m], (n, s, 3).
        rotation: their rotation vectors r in the joint frame [rad], (n, s, 3).

    Returns:
        Homogeneous transforms, (n, s, 4, 4).
    """
    n, s = x.shape
    out = np.empty((s, n, 4, 4))
    # Already in the joint frame: the kernel's rotation into it is the identity.
    _chain.sections(
        [(x, displacement, rotation)],
        np.zeros(s, dtype=np.int64),
        np.arange(s, dtype=np.int64),
        np.broadcast_to(EYE3, (s, 3, 3)).copy(),
        np.ascontiguousarray(np.broadcast_to(axis, (s, 3)), dtype=float),
        out,
    )
    return np.ascontiguousarray(out.transpose(1, 0, 2, 3))


def _known(value: np.ndarray) -> float | None:
    """The one value of a one-pose array, ``None`` for NaN (not known)."""
    v = float(value[0])
    return None if np.isnan(v) else v


@dataclass(frozen=True)
class _Sites:
    """Where a flexible link's response is needed: child joints, riding frames, drives.

    The cylinder attachments (:attr:`~boomkit.statics.LinkTable.drive_points`) ride on
    the link like frames, after them.
    """

    child_joints: tuple[int, ...]
    frames: tuple[int, ...]
    frame_x: np.ndarray
    drive_x: np.ndarray

    @property
    def riding(self) -> int:
        """Frames and drive attachments: the sites after the child joints."""
        return len(self.frames) + self.drive_x.size


@dataclass(frozen=True)
class _RidePlan:
    """What :meth:`Engine.compose` reads of the responses, and which frames it composes.

    Attributes:
        keys: the (link, site) of every section transform, in order.
        link, site: the same as int64 arrays, (m,).
        jRb: each transform's link's beam frame in its joint's, (m, 3, 3).
        axes: each transform's link's span axis in its joint frame, (m, 3).
        joint_at: the transform each joint rides on, -1 for none, (joints,).
        frame_joints: the composed frames' joints, (f,): every frame or the endpoint's.
        frame_placements: their placements in their joints' frames, (f, 4, 4).
        frame_at: the transform each rides on, -1 for none, (f,).
    """

    keys: tuple[tuple[int, int], ...]
    link: np.ndarray
    site: np.ndarray
    jRb: np.ndarray
    axes: np.ndarray
    joint_at: np.ndarray
    frame_joints: np.ndarray
    frame_placements: np.ndarray
    frame_at: np.ndarray


@contextmanager
def _batch_guard(poses: int) -> Iterator[None]:
    """:func:`_evaluating` of a batch: numpy's warnings off, and one BLAS thread."""
    with one_blas_thread(poses), np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        yield


def _evaluating(q: np.ndarray, numpy: bool = True) -> AbstractContextManager[object]:
    """What every evaluation of poses ``q`` runs under.

    A link absurdly soft overflows; the result is then refused as implausible (not a
    finite deflection), so numpy's own warnings would only add noise. A batch's small
    products run on one BLAS thread (:mod:`boomkit.threads`); a few poses never need
    that, and take numpy's guard alone (a control loop's cycle, cheaper by microseconds),
    or nothing where the evaluation does no arithmetic in numpy at all (``numpy``
    false: :attr:`Engine.compiled`).
    """
    poses = q.shape[0] if q.ndim else 0
    if poses < BATCH:
        if not numpy:
            return _NOTHING
        return np.errstate(over="ignore", invalid="ignore", divide="ignore")
    return _batch_guard(poses)


#: No guard (a context that does nothing, made once).
_NOTHING = contextlib.nullcontext()


class Engine:
    """The physics of one boom under one load case, for n poses at once.

    The engine runs the steps every theory shares; a :class:`~boomkit.theories.Theory`
    (registered by name, see :mod:`boomkit.theories`) says what differs. Two are built
    in:

    * ``linear`` (first order, the paper's): the loads are computed on the rigid geometry
      and the cantilever responses superpose (:mod:`boomkit.theories.linear`).
    * ``second-order``: the loads in equilibrium on the *deflected* geometry, by
      Anderson-accelerated fixed-point iteration from the linear answer, with the
      beam-column effect (:mod:`boomkit.theories.second_order`).

    Args:
        boom: the loaded boom model.
        load: the load case.
        frame_id: Pinocchio id of the endpoint frame (the payload and tip force act there).
        backend: ``vector`` (compiled, across poses) or ``pinocchio`` (pose by pose, the
            reference) for the rigid kinematics and statics.
        theory: the name of a registered theory: ``linear`` or ``second-order``.

    Attributes:
        theory: the theory's name.
        physics: the theory itself, this engine's own instance.
    """

    def __init__(
        self,
        boom: BoomModel,
        load: Load,
        frame_id: int,
        backend: str = "vector",
        theory: str = DEFAULT_THEORY,
    ) -> None:
        self.physics: Theory = theory_named(theory)
        self.boom = boom
        self.load = load
        self.theory = theory
        self.case = LoadCase(boom, load, frame_id)
        model = self.case.model
        self.model = model
        # The deflected chain's statics are numpy whatever the backend (they take the
        # bent placements, which no Pinocchio model holds).
        self.vector = VectorKinematics(model)
        if backend == "vector":
            self.kinematics: Kinematics = self.vector
        elif backend == "pinocchio":
            self.kinematics = PinocchioKinematics(model)
        else:
            raise ValueError(f"unknown kinematic backend '{backend}'; use vector or pinocchio")
        self.backend = backend
        self.frame_id = frame_id
        self.nj, self.nv = model.njoints, model.nv
        self.parents = [int(p) for p in model.parents]
        self.revolute, self.subspace, self.column = motion_subspaces(model)
        # What the chain kernels read (boomkit/_chain.c): int64 indices, C-contiguous.
        moving = np.arange(1, self.nj)
        self._parents = np.array(self.parents, dtype=np.int64)
        self._subspace = np.ascontiguousarray(self.subspace, dtype=float)
        #: The moving joints for :meth:`chain_jacobian`: ids, columns in q, 1 where
        #: revolute, and their axes (angular for a revolute joint, linear else), (k, 3).
        self._jacobian_plan = (
            moving.astype(np.int64),
            self.column[moving].astype(np.int64),
            self.revolute[moving].astype(np.int64),
            np.ascontiguousarray(
                np.where(
                    self.revolute[moving, None],
                    self.subspace[moving, 3:],
                    self.subspace[moving, :3],
                )
            ),
        )
        self.frame_placements = np.array([f.placement.homogeneous for f in model.frames])
        self.frame_joints = np.array([f.parentJoint for f in model.frames], dtype=int)
        self.flex_index = {t.link.joint_id: k for k, t in enumerate(self.case.tables)}
        self._link_axes = np.array([t.link.axis for t in self.case.tables]).reshape(-1, 3)
        self._link_jRb = np.array([t.link.jRb for t in self.case.tables]).reshape(-1, 3, 3)
        self._link_joints = np.array([t.link.joint_id for t in self.case.tables], dtype=int)
        self._link_joints_i64 = self._link_joints.astype(np.int64)
        self._axis_in_beam = np.array(
            [t.link.jRb.T @ t.link.joint_axis for t in self.case.tables]
        ).reshape(-1, 3)
        sites = []
        for t in self.case.tables:
            j = t.link.joint_id
            frames = tuple(
                i for i, f in enumerate(model.frames) if f.parentJoint == j and f.type != pin.JOINT
            )
            frame_x = self.frame_placements[list(frames), :3, 3].reshape(-1, 3) @ t.link.axis
            sites.append(_Sites(t.child_joints, frames, frame_x, t.drive_points @ t.link.axis))
        self.sites = tuple(sites)
        # Where each joint and frame sits on its flexible parent: (link index, site index).
        self.joint_site: dict[int, tuple[int, int]] = {}
        self._frame_site: dict[int, tuple[int, int]] = {}
        for k, s in enumerate(self.sites):
            for i, c in enumerate(s.child_joints):
                self.joint_site[c] = (k, i)
            for i, f in enumerate(s.frames):
                self._frame_site[f] = (k, len(s.child_joints) + i)
        #: The joints' drives: where the cylinders ride, how the joints turn.
        self.drive = Drives(self)
        # Each joint's column in the turns compose passes the chain kernel (-1: none).
        self._turn_of = np.full(self.nj, -1, dtype=np.int64)
        self._turn_of[list(self.drive.giving)] = np.arange(len(self.drive.giving))
        # For bent_placements: the section each riding joint is on, and who turns.
        self._bent_keys = tuple(self.joint_site.values())
        self._riding = np.full(self.nj, -1, dtype=np.int64)
        self._riding[list(self.joint_site)] = np.arange(len(self.joint_site))
        self._giving = np.isin(np.arange(self.nj), list(self.drive.giving)).astype(np.int64)
        # Links whose loads act at pose-independent points (see LoadCase.tabulated)
        # respond through a constant influence matrix: the beam responses are linear
        # in the loads. Their loads also carry the theory's couples at its nodes.
        self._fixed: dict[int, np.ndarray] = {}
        for k, tab in self.case.tabulated.items():
            extra = self.physics.nodes * self.tables[k].link.length
            self._fixed[k] = np.concatenate([tab.positions, extra])
        self._fixed_links = tuple(self._fixed)
        # A theory that keeps the base's shortening hook shortens nothing (None).
        self._shortens = type(self.physics).shortening is not Theory.shortening
        hooks = ("prepare", "shortening", "solve")
        #: Whether an evaluation is the compiled kernels' alone, with no arithmetic in
        #: numpy: every link of fixed geometry (its responses the influence matrices')
        #: and a theory that keeps the base's hooks (the linear one). There numpy's error
        #: guard has nothing to guard (tests/test_engine_evaluation.py holds that).
        self.compiled = len(self._fixed_links) == len(self.tables) and all(
            getattr(type(self.physics), h) is getattr(Theory, h) for h in hooks
        )
        self._influence: dict[tuple[int, tuple[float, ...]], np.ndarray] = {}
        self._response_plans: dict[tuple[tuple[float, ...], tuple[int, ...]], tuple] = {}
        self._section_x: dict[tuple[int, tuple[float, ...]], np.ndarray] = {}
        self._plans: dict[bool, _RidePlan] = {}
        self._counts: dict[tuple[int, tuple[float, ...], int], tuple[int, int, int, int, int]] = {}
        # Where each link's sensor sections start: after its child joints and riders.
        self._sensor_at = [len(s.child_joints) + s.riding for s in self.sites]
        self._sensor_at_array = np.array(self._sensor_at, dtype=np.int64)
        self._link_names = tuple(t.link.name for t in self.tables)

    @property
    def tables(self):
        """The load case's per-link tables."""
        return self.case.tables

    # -- where each link's response is wanted ----------------------------------------
    def counts(
        self, k: int, fractions: tuple[float, ...], points: int
    ) -> tuple[int, int, int, int, int]:
        """Section counts of link k: children, riders, sensors, theory nodes, load points.

        Riders: the frames, then the cylinder attachments.

        In this order along the sections (:meth:`responses`), the tip last.
        """
        key = (k, fractions, points)
        counts = self._counts.get(key)
        if counts is None:
            site = self.sites[k]
            nc = len(site.child_joints)
            counts = (nc, site.riding, len(fractions), *self.physics.counts(nc, points))
            self._counts[key] = counts
        return counts

    def _sections(self, k: int, fractions: tuple[float, ...]) -> np.ndarray:
        """Section positions of a fixed-geometry link (see :meth:`_site_x`)."""
        key = (k, fractions)
        if key not in self._section_x:
            t, site = self.tables[k], self.sites[k]
            L = t.link.length
            children = [
                float(self.model.jointPlacements[c].translation @ t.link.axis)
                for c in site.child_joints
            ]
            tab = self.case.tabulated[k].positions
            theory = self.physics
            extra = [*(theory.nodes * L), *(tab[len(children) :] if theory.load_sites else [])]
            x = [*children, *site.frame_x, *site.drive_x, *(f * L for f in fractions), *extra, L]
            self._section_x[key] = np.clip(np.array(x), 0.0, L)
        return self._section_x[key]

    def _site_x(
        self, k: int, liMi: np.ndarray, L: np.ndarray, fractions: np.ndarray, points: np.ndarray
    ) -> np.ndarray:
        """Sections of link k at n poses, (n, s) [m].

        Its child joints' current origins (telescopic ones move), the frames and cylinder
        attachments riding on it, the sensors, the theory's nodes and (if it wants them)
        its point loads, and the tip, last.
        """
        n = L.shape[0]
        site = self.sites[k]
        columns = [liMi[:, c, :3, 3] @ self.tables[k].link.axis for c in site.child_joints]
        columns += [np.full(n, x) for x in (*site.frame_x, *site.drive_x)]
        columns += [f * L for f in fractions]
        columns += [f * L for f in self.physics.nodes]
        if self.physics.load_sites:
            columns += list(points[:, len(site.child_joints) :].T)
        columns.append(L)
        return np.clip(np.stack(columns, axis=1), 0.0, L[:, None])

    def influence(self, k: int, fractions: tuple[float, ...]) -> np.ndarray:
        """Constant map from the loads of fixed-geometry link ``k`` to its responses.

        Rows: q_root (3), q_tip (3), the point forces (k × 3) and moments (k × 3), then
        the own weight's ramps (r × 3) of a tapered area, in the beam frame; columns: the
        displacements then the rotation vectors of every section (:meth:`_sections`),
        (6 + 6k + 3r, 6 × sections). Built from the link's section model
        (:mod:`boomkit.sections`; the closed forms of :func:`boomkit.beam.response_batch`
        for a uniform link) under unit loads.
        """
        key = (k, fractions)
        matrix = self._influence.get(key)
        if matrix is None:
            t = self.tables[k]
            positions = self._fixed[k]
            m = positions.size
            ramp_at = self.case.tabulated[k].ramp_positions
            r = ramp_at.size
            basis = np.eye(6 + 6 * m + 3 * r)
            x = self._sections(k, fractions)
            nb = basis.shape[0]
            end = 6 + 6 * m
            # Through the link's section model (uniform: the closed forms).
            disp, rot = t.stiffness.response_batch(
                t.link.length,
                basis[:, 0:3],
                basis[:, 3:6],
                basis[:, 6 : 6 + 3 * m].reshape(nb, m, 3),
                np.broadcast_to(positions, (nb, m)),
                basis[:, 6 + 3 * m : end].reshape(nb, m, 3),
                np.broadcast_to(positions, (nb, m)),
                np.broadcast_to(x, (nb, x.size)),
                basis[:, end:].reshape(nb, r, 3),
                np.broadcast_to(ramp_at, (nb, r)),
            )
            matrix = np.concatenate([disp.reshape(nb, -1), rot.reshape(nb, -1)], axis=1)
            self._influence[key] = matrix
        return matrix

    # -- the steps of an evaluation ------------------------------------------------------
    def _response_plan(self, key: tuple[float, ...], links: tuple[int, ...]) -> tuple:
        """What the responses kernel reads for fixed-geometry ``links``, built once.

        Returns:
            the kernel's plan (links, 6) int64 with the packed loads' columns of the
            loads kernel's block (``responses`` in boomkit/_loads.c); its values, the
            influence matrices then the section positions, flat; the sections in all;
            per link the index of its sections among them; and whether the block holds
            every link's packed loads as its matrix takes them.
        """
        plan = self._response_plans.get((key, links))
        if plan is None:
            rows: list[list[int]] = []
            matrices: list[np.ndarray] = []
            where: list[tuple[slice, slice]] = []
            at = 0
            packings = self.case.kernel.packings
            xs = [self._sections(k, key) for k in links]
            # The section positions follow every matrix in the values.
            x_at = sum(self.influence(k, key).size for k in links)
            for k, x in zip(links, xs, strict=True):
                matrix = self.influence(k, key)
                # Where the loads kernel's block holds what the matrix takes (a theory's
                # couples at its nodes are not in it).
                packing = packings[k]
                direct = packing is not None and packing.packed[1] == matrix.shape[0]
                u_at = packing.packed[0] if packing is not None and direct else -1
                sizes = sum(m.size for m in matrices)
                rows.append([u_at, matrix.shape[0], sizes, at, x.size, x_at + at])
                matrices.append(matrix.ravel())
                where.append((slice(None), slice(at, at + x.size)))
                at += x.size
            table = np.array(rows, dtype=np.int64).reshape(-1, 6)
            plan = (
                table,
                np.concatenate([np.zeros(0), *matrices, *xs]),
                at,
                where,
                bool(np.all(table[:, 0] >= 0)),
            )
            self._response_plans[(key, links)] = plan
        return plan

    def _fixed_responses(
        self, loads: Sequence[LinkLoads], links: tuple[int, ...], key: tuple[float, ...]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[tuple[slice, slice]]]:
        """The sections and responses of fixed-geometry ``links``: one kernel call.

        Each link's packed loads (q_root, q_tip, forces, moments, ramps) times its
        influence matrix (:meth:`influence`), taken straight from the loads kernel's
        block where all of them are the load case's (:func:`~boomkit.statics.beam_loads`),
        else packed here.

        Returns:
            The section positions (n, S) [m], displacements (n, S, 3) [m] and rotation
            vectors (n, S, 3) [rad] of every link's sections, and per link the index of
            its sections.
        """
        plan, values, count, where, direct = self._response_plan(key, links)
        # The loads kernel's block, when every link's packed loads are in it (the
        # engine's own loads; a theory's or a caller's are packed below).
        block = None
        if direct:
            for k in links:
                packed = loads[k].__dict__.get("_packed")
                if packed is None or (block is not None and packed[0] is not block):
                    block = None
                    break
                block = packed[0]
        if block is not None:
            u = block
        else:
            parts: list[np.ndarray] = []
            columns: list[int] = []
            width = 0  # the columns of the parts so far
            for k, row in zip(links, plan, strict=True):
                ld = loads[k]
                n = ld.q_root.shape[0]
                pieces = [ld.q_root, ld.q_tip, ld.forces.reshape(n, -1)]
                pieces += [ld.moments.reshape(n, -1), ld.ramps.reshape(n, -1)]
                size = 6 + pieces[2].shape[1] + pieces[3].shape[1] + pieces[4].shape[1]
                if size != row[1]:
                    raise ValueError(
                        f"the loads of link '{self.tables[k].link.name}' have {size} packed "
                        f"values; its influence matrix takes {row[1]}"
                    )
                columns.append(width)
                width += size
                parts += pieces
            u = np.concatenate(parts, axis=1)
            plan = plan.copy()
            plan[:, 0] = columns
        n = u.shape[0]
        x = np.empty((n, count))
        disp = np.empty((n, count, 3))
        rot = np.empty((n, count, 3))
        _loads.responses(u, plan, values, disp, rot, x)
        return x, disp, rot, where

    def responses(
        self,
        loads: Sequence[LinkLoads],
        points: Sequence[int],
        spans: np.ndarray,
        liMi: np.ndarray,
        key: tuple[float, ...],
        shapes: Sequence[Shape | None] | None,
    ) -> list[Response]:
        """Every link's sections and responses under its loads (or its given shape).

        The links of fixed geometry respond through their influence matrices, all in one
        kernel call (:meth:`_fixed_responses`); their responses are views of its arrays.

        Args:
            loads: every link's loads (the theory's couples included).
            points: how many point loads of every link the load case gives.
            spans: the current spans [m], (n, links).
            liMi: rigid joint placements in their parents, (n, joints, 4, 4).
            key: the sensor fractions.
            shapes: optional per-link replacements of the beam model.
        """
        links = self._fixed_links
        if shapes is not None:
            links = tuple(k for k in links if shapes[k] is None)
        fixed = {}
        if links:
            x_all, disp_all, rot_all, where = self._fixed_responses(loads, links, key)
            shortens = self._shortens
            if len(links) == len(self.tables) and not shortens:
                # Every link of fixed geometry: their views are the answer.
                return [Response(x_all[at], disp_all[at], rot_all[at]) for at in where]
            fixed = dict(zip(links, where, strict=True))
        fractions = np.asarray(key)
        out = []
        for k, (t, ld) in enumerate(zip(self.tables, loads, strict=True)):
            at = fixed.get(k)
            if at is not None:
                x, disp, rot = x_all[at], disp_all[at], rot_all[at]
                if self._shortens:
                    L = spans[:, k]
                    shortening = self.physics.shortening(self, k, key, x, L, rot, fixed=True)
                    if shortening is not None:
                        disp[..., 0] -= shortening
                out.append(Response(x, disp, rot))
                continue
            L = spans[:, k]
            shape = None if shapes is None else shapes[k]
            x = self._site_x(k, liMi, L, fractions, ld.positions[:, : points[k]])
            if shape is None:
                disp, rot = t.stiffness.response_batch(
                    L[:, None],
                    ld.q_root,
                    ld.q_tip,
                    ld.forces,
                    ld.positions,
                    ld.moments,
                    ld.positions,
                    x,
                    ld.ramps,
                    ld.ramp_positions,
                )
                shortening = self.physics.shortening(self, k, key, x, L, rot, fixed=False)
                if shortening is not None:
                    disp[..., 0] -= shortening
            else:
                # A caller's shape as float arrays, which the chain's kernels read.
                disp, rot = (np.asarray(a, dtype=float) for a in shape(x))
            out.append(Response(x, disp, rot))
        return out

    def _ride_plan(self, all_frames: bool) -> _RidePlan:
        """What :meth:`compose` takes from the responses, worked out once per engine."""
        plan = self._plans.get(all_frames)
        if plan is None:
            keys: list[tuple[int, int]] = []
            for k, site in enumerate(self.sites):
                nc = len(site.child_joints)
                keys.extend((k, i) for i in range(nc))
                keys.extend(
                    (k, nc + i)
                    for i, f in enumerate(site.frames)
                    if all_frames or f == self.frame_id
                )
            index = {key: i for i, key in enumerate(keys)}
            links = [k for k, _ in keys]
            frames = np.arange(len(self.model.frames)) if all_frames else np.array([self.frame_id])
            joint_at = np.full(self.nj, -1, dtype=np.int64)
            for i, at in self.joint_site.items():
                joint_at[i] = index[at]
            plan = self._plans[all_frames] = _RidePlan(
                keys=tuple(keys),
                link=np.array(links, dtype=np.int64),
                site=np.array([i for _, i in keys], dtype=np.int64),
                jRb=np.ascontiguousarray(self._link_jRb[links].reshape(-1, 3, 3)),
                axes=np.ascontiguousarray(self._link_axes[links].reshape(-1, 3)),
                joint_at=joint_at,
                frame_joints=self.frame_joints[frames].astype(np.int64),
                frame_placements=np.ascontiguousarray(self.frame_placements[frames]),
                frame_at=np.array(
                    [index.get(self._frame_site.get(int(f), (-1, -1)), -1) for f in frames],
                    dtype=np.int64,
                ),
            )
        return plan

    def compose(
        self,
        responses: Sequence[Response],
        liMi: np.ndarray,
        oMi: np.ndarray,
        all_frames: bool,
        drives: DriveForces | None = None,
    ) -> Chain:
        """Section transforms where something rides, the deflected joints and frames.

        Every link is a cantilever clamped at its joint; a joint that gives turns on top
        of that (:meth:`boomkit.drives.Drives.turns`): oD[i] = oD[parent] · section ·
        liMi[i] · turn(δθ). Two kernels (:mod:`boomkit._chain`): the section transforms
        (``sections``), which the drives' turns read, then the chain and its frames
        (``chain``).

        Args:
            responses: every link's sections and response.
            liMi: rigid joint placements in their parents, (n, joints, 4, 4).
            oMi: rigid joint placements in the base frame, (n, joints, 4, 4).
            all_frames: compose every frame, not only the endpoint's.
            drives: the drives' forces (cylinders, compliant joints); ``None``: no joint
                turns.
        """
        n = liMi.shape[0]
        plan = self._ride_plan(all_frames)
        # Transform by transform, (m, n, 4, 4): each one's poses a C-contiguous view.
        placed = np.empty((plan.link.size, n, 4, 4))
        _chain.sections(responses, plan.link, plan.site, plan.jRb, plan.axes, placed)
        # Without zip's strict check, which costs more than the rest for one pose: the
        # keys and the transforms come from one plan.
        transforms = {key: view for key, view in zip(plan.keys, placed)}  # noqa: B905
        turns = None
        if drives is not None:
            turned = self.drive.turns(responses, liMi, transforms, drives)
            turns = [turned[i] for i in self.drive.giving]
        frames = plan.frame_at.size
        oD = np.empty((n, self.nj, 4, 4))
        oMf_r = np.empty((n, frames, 4, 4))
        oMf_d = np.empty((n, frames, 4, 4))
        _chain.chain(
            liMi,
            oMi,
            placed,
            self._parents,
            plan.joint_at,
            self._turn_of,
            turns,
            self._subspace,
            plan.frame_joints,
            plan.frame_placements,
            plan.frame_at,
            oD,
            oMf_r,
            oMf_d,
        )
        return transforms, oD, oMf_r, oMf_d

    def bent_placements(self, chain: Chain, liMi: np.ndarray) -> np.ndarray:
        """Each joint's deflected placement in its parent's, (n, joints, 4, 4).

        The section it rides on times its rigid placement, and its turn where it gives
        (:func:`boomkit._chain.bent`).
        """
        transforms, oD = chain[0], chain[1]
        bent = np.empty(liMi.shape)
        riding = [transforms[at] for at in self._bent_keys]
        _chain.bent(liMi, oD, self._parents, self._riding, self._giving, riding, bent)
        return bent

    def drives(
        self,
        wrench: np.ndarray,
        liMi: np.ndarray,
        chain: Chain | None = None,
        responses: Sequence[Response] = (),
    ) -> DriveForces | None:
        """The drives' forces (:meth:`boomkit.drives.Drives.forces`); ``None`` without drives."""
        return self.drive.forces(wrench, liMi, chain, responses)

    def evaluate(
        self,
        q: np.ndarray,
        sensor_fractions: Sequence[float] = (),
        shapes: Sequence[Shape | None] | None = None,
        all_frames: bool = False,
        skip_implausible: bool = True,
        check_buckling: bool = True,
        ratios: bool = True,
    ) -> BatchState:
        """Rigid and deflected results at joint values ``q`` (n, nv).

        The shape and finiteness of ``q`` are checked (:class:`~boomkit.PoseError`); the
        joint ranges are the caller's to check (:meth:`boomkit.Boom.check_poses`).

        Args:
            q: joint values [rad] or [m], (n, nv).
            sensor_fractions: fractions of each span where the own section rotation is
                also wanted (simulated inclinometers).
            shapes: optional per-link replacements of the beam model (for instance the
                shapes estimated from inclinometers); ``None`` entries use the beam model,
                and given shapes are used as they are, in either theory.
            all_frames: also compose the placements of every frame.
            skip_implausible: in second order, poses whose linear answer is implausible
                (:meth:`BatchState.implausible`) are not iterated but flagged as refused;
                ``False`` iterates them too (they may then fail to converge).
            check_buckling: in second order, probe every converged pose for buckling
                its loads do not excite (:meth:`~boomkit.theories.SecondOrder.solve`);
                a solver's intermediate iterates may skip it when its answer is checked.
            ratios: also compute each link's compression over its Euler load
                (:attr:`BatchState.euler_ratio`, which the accuracy warnings read); a
                solver's intermediate iterates, whose ratios nobody reads, may leave
                them out (``None``: unknown).

        Raises:
            BoomkitError: second-order statics do not converge.
        """
        with _evaluating(q, not self.compiled or shapes is not None):
            done = self._evaluation(
                q, sensor_fractions, shapes, all_frames, skip_implausible, check_buckling
            )
            return self.batch_state(done, ratios)

    def evaluation(
        self,
        q: np.ndarray,
        shapes: Sequence[Shape | None] | None = None,
        check_buckling: bool = True,
        skip_implausible: bool = True,
    ) -> Evaluation:
        """:meth:`evaluate` of the endpoint's chain, before it becomes a :class:`BatchState`.

        For a solver's iterates, of which only the deflected chain is read
        (:meth:`deflected_endpoint`: the endpoint frames and the joint placements);
        :meth:`batch_state` makes the state of the one it keeps. Arguments as
        :meth:`evaluate`'s.
        """
        with _evaluating(q, not self.compiled or shapes is not None):
            return self._evaluation(q, (), shapes, False, skip_implausible, check_buckling)

    def deflected_endpoint(self, ev: Evaluation) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """What a solver reads of an :meth:`evaluation`: its deflected chain's arrays.

        Returns:
            The deflected endpoints [m] (n, 3) and their rotations (n, 3, 3) (those of
            :meth:`batch_state`), and the deflected joint placements (n, joints, 4, 4).
        """
        _, oD, _, oMf_d = ev.chain
        end = self.frame_id if ev.all_frames else 0
        return oMf_d[:, end, :3, 3], oMf_d[:, end, :3, :3], oD

    def _evaluation(
        self,
        q: np.ndarray,
        sensor_fractions: Sequence[float],
        shapes: Sequence[Shape | None] | None,
        all_frames: bool,
        skip_implausible: bool,
        check_buckling: bool,
    ) -> Evaluation:
        if q.ndim != 2 or q.shape[1] != self.nv:
            raise PoseError(f"expected poses of {self.nv} joint values, got shape {q.shape}")
        n = q.shape[0]
        kin, case = self.kinematics, self.case
        # Refused (PoseError) where a joint value is not a finite number.
        liMi, oMi = kin.placements(q, check=True)
        fext = external_wrenches(case, oMi)
        gravity, static, wrench = kin.statics(q, liMi, oMi, fext)
        spans = current_spans(case, liMi)
        drives = self.drives(wrench, liMi)
        loads: Sequence[LinkLoads] = beam_loads(case, liMi, oMi, wrench, spans, drives)
        # The point loads the load case gives: the cylinders' forces come after them.
        points = load_points(case, loads)
        key = tuple(map(float, sensor_fractions)) if sensor_fractions else ()
        loads = self.physics.prepare(loads, spans)
        responses = self.responses(loads, points, spans, liMi, key, shapes)
        # Built as the engine's own results are (unchecked: the arrays have their shapes
        # by construction), for the frozen dataclass's constructor costs a control loop's
        # cycle more than several kernels.
        first: Evaluation = _trusted(
            Evaluation,
            {
                "q": q,
                "liMi": liMi,
                "oMi": oMi,
                "spans": spans,
                "key": key,
                "points": points,
                "all_frames": all_frames,
                "gravity": gravity,
                "static": static,
                "wrench": wrench,
                "loads": loads,
                "responses": responses,
                "chain": self.compose(responses, liMi, oMi, all_frames, drives),
                "iterations": np.zeros(n, dtype=int),
                "check_buckling": check_buckling,
                "drives": drives,
                "refused": None,
            },
        )  # type: ignore[assignment]
        # Given shapes are the answer in any theory.
        return first if shapes is not None else self.physics.solve(self, first, skip_implausible)

    def batch_state(self, ev: Evaluation, ratios: bool = True) -> BatchState:
        """The results of an evaluation as a :class:`BatchState`.

        Args:
            ev: the evaluation.
            ratios: also the links' Euler ratios (``None`` without).
        """
        q = ev.q
        n = q.shape[0]
        _, oD, oMf_r, oMf_d = ev.chain
        ns = len(ev.key)
        nl = len(self.tables)
        sensor_rot = np.empty((n, nl, ns, 3))
        tip_disp = np.empty((n, nl, 3))
        tip_rotvec = np.empty((n, nl, 3))
        # The tips (the last sections), the sensors' sections, and the own tip rotation
        # about the joint axis, (jRb r) · a = r · (jRbᵀ a): one kernel call.
        tip_rotation = np.empty((n, nl))
        _loads.tips(
            ev.responses, self._sensor_at_array, self._axis_in_beam, tip_disp, tip_rotvec,
            tip_rotation, sensor_rot,
        )  # fmt: skip
        end = self.frame_id if ev.all_frames else 0
        force, length, stroke, turns, lever, codes = self.drive.report(ev)
        euler = None
        if ratios:
            euler = euler_ratios(self.tables, ev.loads) if self.tables else np.zeros((n, 0))
        return BatchState.trusted(
            q=q,
            endpoint_rigid=oMf_r[:, end, :3, 3],
            endpoint_deflected=oMf_d[:, end, :3, 3],
            rotation_rigid=oMf_r[:, end, :3, :3],
            rotation_deflected=oMf_d[:, end, :3, :3],
            gravity_torque=ev.gravity,
            static_torque=ev.static,
            joint_wrench=ev.wrench[:, 1:],
            oMi_rigid=ev.oMi,
            oMi_deflected=oD,
            loads=tuple(ev.loads),
            spans=ev.spans,
            tip_displacement=tip_disp,
            tip_rotation_vector=tip_rotvec,
            tip_rotation=tip_rotation,
            sensor_rotation=sensor_rot,
            oMf_rigid=oMf_r if ev.all_frames else None,
            oMf_deflected=oMf_d if ev.all_frames else None,
            iterations=ev.iterations,
            theory=self.theory,
            refused=ev.refused,
            cylinder_force=force,
            cylinder_length=length,
            stroke_change=stroke,
            joint_turn=turns,
            cylinder_lever=lever,
            cylinder_refusal=codes,
            euler_ratio=euler,
            link_names=self._link_names,
        )

    def implausible(self, ev: Evaluation) -> np.ndarray:
        """:meth:`BatchState.implausible` of an evaluation, without making its state.

        For a solver's answer that is checked before (or instead of) becoming a state:
        the same measures (one kernel call, as a state's) and the same rule
        (:func:`boomkit.states.implausible_poses`), from the evaluation's own arrays.
        """
        n = ev.q.shape[0]
        nl = len(self.tables)
        _, _, oMf_r, oMf_d = ev.chain
        end = self.frame_id if ev.all_frames else 0
        # The tips' rotation vectors, as batch_state's (its sensors' sections: none).
        tip_disp, tip_rotvec, tip_rotation = (
            np.empty((n, nl, 3)), np.empty((n, nl, 3)), np.empty((n, nl))
        )  # fmt: skip
        _loads.tips(
            ev.responses, self._sensor_at_array, self._axis_in_beam, tip_disp, tip_rotvec,
            tip_rotation, np.empty((n, nl, len(ev.key), 3)),
        )  # fmt: skip
        beyond = measures(oMf_r[:, end, :3, 3], oMf_d[:, end, :3, 3], tip_rotvec, ev.spans)[3]
        # A cylinder at dead centre or out of its reach (the report's codes, as a state's;
        # none without drives).
        return implausible_poses(beyond, self.drive.unheld(ev), ev.refused)

    def jacobian(self, state: BatchState, deflected: bool = True) -> np.ndarray:
        """Endpoint frame Jacobian of the deflected chain, section transforms held fixed.

        Linear then angular rows, base-frame axes, (n, 6, nv). With ``deflected=False``,
        the rigid chain's.

        For 1-DoF joints this is Pinocchio's LOCAL_WORLD_ALIGNED frame Jacobian of the
        deflected model; the tests compare the two.
        """
        if deflected:
            return self.chain_jacobian(state.endpoint_deflected, state.oMi_deflected)
        return self.chain_jacobian(state.endpoint_rigid, state.oMi_rigid)

    def chain_jacobian(self, p_e: np.ndarray, oMi: np.ndarray) -> np.ndarray:
        """The endpoint frame Jacobian (n, 6, nv) of a chain of joint placements.

        :meth:`jacobian` of a state's arrays, for a solver that keeps only those of its
        poses still iterating rather than a whole state of them.

        Args:
            p_e: the endpoints [m], (n, 3).
            oMi: the joint placements, (n, njoints, 4, 4).
        """
        jac = np.empty((p_e.shape[0], 6, self.nv))
        _chain.jacobian(p_e, oMi, *self._jacobian_plan, jac)
        return jac

    @cached_property
    def _stressed_links(self) -> list[int]:
        """The links whose stresses are known (their sections' W given), in order."""
        return [k for k, t in enumerate(self.tables) if stressed(t.link.spec)]

    def pose_state(
        self, state: BatchState, i: int, joint_names: tuple[str, ...], frame: str
    ) -> PoseState:
        """Pose ``i`` of a state evaluated with ``all_frames``, as a :class:`PoseState`."""
        if state.oMf_rigid is None or state.oMf_deflected is None:
            raise ValueError("pose_state needs a state evaluated with all_frames=True")
        oMi_r, oMi_d = state.oMi_rigid[i], state.oMi_deflected[i]
        # One pose evaluated alone: its loads are the state's, not a selection of them.
        keep = None if state.q.shape[0] == 1 else np.array([i])
        spans, tip_rotation = state.spans[i].tolist(), state.tip_rotation[i].tolist()
        # Every link's tip, rigid and deflected, and its elastic displacement and rotation
        # in base axes: one kernel call (the products written out in boomkit/_chain.c).
        nl = len(self.tables)
        tip_rigid, tip_bent = np.empty((nl, 3)), np.empty((nl, 3))
        elastic_u, elastic_r = np.empty((nl, 3)), np.empty((nl, 3))
        _chain.link_tips(
            np.ascontiguousarray(oMi_r), np.ascontiguousarray(oMi_d), self._link_joints_i64,
            self._link_jRb, self._link_axes, np.ascontiguousarray(state.spans[i]),
            np.ascontiguousarray(state.tip_displacement[i]),
            np.ascontiguousarray(state.tip_rotation_vector[i]),
            tip_rigid, tip_bent, elastic_u, elastic_r,
        )  # fmt: skip
        links = []
        # Every link's stress at once: their spans searched together (the same bits).
        known_ids = self._stressed_links
        stresses = {}
        if known_ids:
            chosen = [
                state.loads[k] if keep is None else state.loads[k].select(keep) for k in known_ids
            ]
            found = links_stress([self.tables[k].link for k in known_ids], chosen)
            stresses = dict(zip(known_ids, found, strict=True))
        for k, t in enumerate(self.tables):
            link = t.link
            loads = state.loads[k]
            known: tuple[float | None, ...] = (None, None, None)  # no W: no stress
            stress = stresses.get(k)
            if stress is not None:
                known = tuple(
                    _known(v) for v in (stress.max_stress, stress.max_stress_at, stress.utilisation)
                )
            links.append(
                LinkDeflection.of_pose(
                    loads,
                    i,
                    name=link.name,
                    joint=link.joint_name,
                    joint_id=link.joint_id,
                    length=spans[k],
                    stiffness=t.stiffness,
                    tip_rigid=tip_rigid[k],
                    tip_deflected=tip_bent[k],
                    elastic_tip_displacement=elastic_u[k],
                    elastic_tip_rotation=elastic_r[k],
                    tip_rotation=tip_rotation[k],
                    max_stress=known[0],
                    max_stress_at=known[1],
                    utilisation=known[2],
                )
            )
        return PoseState.trusted(
            q=state.q[i].copy(),
            joint_names=joint_names,
            frame=frame,
            load=self.load,
            endpoint_rigid=state.endpoint_rigid[i].copy(),
            endpoint_deflected=state.endpoint_deflected[i].copy(),
            gravity_torque=state.gravity_torque[i],
            static_torque=state.static_torque[i],
            joint_wrench=state.joint_wrench[i],
            links=tuple(links),
            oMi_rigid=oMi_r,
            oMi_deflected=oMi_d,
            oMf_rigid=state.oMf_rigid[i],
            oMf_deflected=state.oMf_deflected[i],
            theory=self.theory,
            iterations=int(state.iterations[i]) if state.iterations is not None else 0,
            warnings=state.warnings(i),
            cylinders=self.drive.cylinder_states(state, i),
            compliances=self.drive.compliant_joints(state, i),
        )
