"""The engine: rigid statics, beam loads, beam responses and the deflected chain.

One implementation for one pose and a million alike: every array has a leading pose
axis. :class:`Engine` takes the rigid-body results of a kinematic backend
(:mod:`boomkit.kinematics`: Pinocchio pose by pose, or the vectorised evaluation of the
same model), turns them into each flexible link's cantilever loads
(:mod:`boomkit.statics`), bends every link (:mod:`boomkit.beam`) and composes the
deflected chain: every joint and frame that rides on a flexible link is carried by the
section it sits at (its projection onto the span), so each distal link is carried by
the bent proximal ones, for any tree.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from boomkit.beam import response_batch
from boomkit.errors import BoomkitError, PoseError
from boomkit.kinematics import (
    EYE4,
    Kinematics,
    PinocchioKinematics,
    VectorKinematics,
    cross3,
    exp3,
    motion_subspaces,
)
from boomkit.model import BoomModel, Load
from boomkit.states import (
    DEFAULT_THEORY,
    THEORIES,
    BatchState,
    LinkDeflection,
    PoseState,
)
from boomkit.statics import LinkLoads, LoadCase, beam_loads, current_spans, external_wrenches

__all__ = ["Engine", "Shape", "section_placements"]

#: A deflected shape replacing the beam model on one link: section positions (n, s) [m]
#: → their displacements [m] and rotation vectors [rad], both (n, s, 3), beam frame.
Shape = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


def section_placements(
    axis: np.ndarray, x: np.ndarray, displacement: np.ndarray, rotation: np.ndarray
) -> np.ndarray:
    """Rigid motions, in the joint frame, of the material attached to sections of links.

    A point p attached to the section at s maps to R (p − s·e) + s·e + u, with u and
    R = exp(r) the section's displacement and rotation, e the span axis.

    Args:
        axis: the span axis e of each section's link, in its joint frame, (s, 3).
        x: section positions [m], (n, s).
        displacement: their displacements u in the joint frame [m], (n, s, 3).
        rotation: their rotation vectors r in the joint frame [rad], (n, s, 3).

    Returns:
        Homogeneous transforms, (n, s, 4, 4).
    """
    rot = exp3(rotation)
    out = np.zeros(rot.shape[:-2] + (4, 4))
    out[..., :3, :3] = rot
    turned = rot[..., 0] * axis[:, None, 0] + rot[..., 1] * axis[:, None, 1]
    turned += rot[..., 2] * axis[:, None, 2]
    out[..., :3, 3] = x[..., None] * (axis - turned) + displacement
    out[..., 3, 3] = 1.0
    return out


@dataclass(frozen=True)
class _Sites:
    """Where a flexible link's response is needed: child joints, riding frames."""

    child_joints: tuple[int, ...]
    frames: tuple[int, ...]
    frame_x: np.ndarray


#: Gauss–Legendre nodes and weights on [0, 1]: where second-order statics integrates
#: along each span.
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(8)
_GAUSS_F, _GAUSS_W = (_NODES + 1.0) / 2.0, _WEIGHTS / 2.0
#: The slope between the Gauss nodes: the polynomial of degree 7 through them, whose
#: coefficients (in powers of the span fraction) this matrix gives.
_GAUSS_FIT = np.linalg.inv(np.vander(_GAUSS_F, _GAUSS_F.size, increasing=True))
_POWERS = np.add.outer(np.arange(_GAUSS_F.size), np.arange(_GAUSS_F.size)).reshape(-1) + 1
#: Second-order iteration: stop when no link's tip and no endpoint moves by more than
#: this between two iterations [m] (each iteration shrinks the change 20- to 100-fold,
#: so what is left is a few nanometres) …
SECOND_ORDER_TOL = 1e-7
#: … within this many iterations, or refuse the pose.
SECOND_ORDER_ITERATIONS = 40


class _Response(NamedTuple):
    """One link's sections and their response: x (n, s), displacement and rotation (n, s, 3)."""

    x: np.ndarray
    disp: np.ndarray
    rot: np.ndarray


class Engine:
    """The physics of one boom under one load case, for n poses at once.

    Two theories:

    * ``linear`` (first order, the paper's): the loads are computed on the rigid geometry
      and the cantilever responses superpose.
    * ``second-order``: the loads in equilibrium on the *deflected* geometry, by
      fixed-point iteration from the linear answer. Each iteration resolves gravity and
      the external loads in the bent links' joint frames, runs RNEA on the deflected
      chain (each child's wrench through its displaced lever arm, and the displaced
      weight of every flexible link and what rides on it as an extra moment at its
      joint), and adds to each cantilever the moment ∫ₓᴸ u′(ξ) × V(ξ) dξ that its
      outboard loads V gain from the deflection u — the beam-column effect, by which a
      compressed raised link bends more — as couples at Gauss nodes along the span.

    Args:
        boom: the loaded boom model.
        load: the load case.
        frame_id: Pinocchio id of the endpoint frame (the payload and tip force act there).
        backend: ``vector`` (numpy across poses) or ``pinocchio`` (pose by pose, the
            reference) for the rigid kinematics and statics.
        theory: ``linear`` or ``second-order``.
    """

    def __init__(
        self,
        boom: BoomModel,
        load: Load,
        frame_id: int,
        backend: str = "vector",
        theory: str = DEFAULT_THEORY,
    ) -> None:
        if theory not in THEORIES:
            raise BoomkitError(f"unknown theory '{theory}'; use {' or '.join(THEORIES)}")
        self.boom = boom
        self.load = load
        self.theory = theory
        self.second_order = theory == "second-order"
        self.case = LoadCase(boom, load, frame_id)
        model = self.case.model
        self.model = model
        # The deflected chain's statics are numpy whatever the backend (they take the
        # bent placements, which no Pinocchio model holds).
        self._vector = VectorKinematics(model)
        if backend == "vector":
            self.kinematics: Kinematics = self._vector
        elif backend == "pinocchio":
            self.kinematics = PinocchioKinematics(model)
        else:
            raise ValueError(f"unknown kinematic backend '{backend}'; use vector or pinocchio")
        self.backend = backend
        self.frame_id = frame_id
        self.nj, self.nv = model.njoints, model.nv
        self.parents = [int(p) for p in model.parents]
        self.revolute, self.subspace, self.column = motion_subspaces(model)
        self.frame_placements = np.array([f.placement.homogeneous for f in model.frames])
        self.frame_joints = np.array([f.parentJoint for f in model.frames], dtype=int)
        self._frame_eyes = np.tile(EYE4, (1, len(model.frames), 1, 1))
        self.flex_index = {t.link.joint_id: k for k, t in enumerate(self.case.tables)}
        self._link_axes = np.array([t.link.axis for t in self.case.tables]).reshape(-1, 3)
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
            sites.append(_Sites(t.child_joints, frames, frame_x))
        self.sites = tuple(sites)
        # Where each joint and frame sits on its flexible parent: (link index, site index).
        self._joint_site: dict[int, tuple[int, int]] = {}
        self._frame_site: dict[int, tuple[int, int]] = {}
        for k, s in enumerate(self.sites):
            for i, c in enumerate(s.child_joints):
                self._joint_site[c] = (k, i)
            for i, f in enumerate(s.frames):
                self._frame_site[f] = (k, len(s.child_joints) + i)
        # Links whose loads act at pose-independent points (see LoadCase.tabulated)
        # respond through a constant influence matrix: the beam responses are linear
        # in the loads. In second order their loads also carry the Gauss-node couples.
        self._fixed: dict[int, np.ndarray] = {}
        for k, tab in self.case.tabulated.items():
            extra = _GAUSS_F * self.tables[k].link.length if self.second_order else []
            self._fixed[k] = np.concatenate([tab.positions, extra])
        self._influence: dict[tuple[int, tuple[float, ...]], np.ndarray] = {}
        self._section_x: dict[tuple[int, tuple[float, ...]], np.ndarray] = {}
        self._shortening_basis: dict[
            tuple[int, tuple[float, ...]], tuple[np.ndarray, np.ndarray]
        ] = {}

    @property
    def tables(self):
        """The load case's per-link tables."""
        return self.case.tables

    # -- where each link's response is wanted ----------------------------------------
    def _counts(self, k: int, fractions: tuple[float, ...], points: int) -> tuple[int, ...]:
        """Site counts of link k: children, frames, sensors, Gauss nodes, load points."""
        site = self.sites[k]
        nc = len(site.child_joints)
        second = self.second_order
        return (
            nc,
            len(site.frames),
            len(fractions),
            _GAUSS_F.size if second else 0,
            points - nc if second else 0,
        )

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
            extra = [*(_GAUSS_F * L), *tab[len(children) :]] if self.second_order else []
            x = children + list(site.frame_x) + [f * L for f in fractions] + extra + [L]
            self._section_x[key] = np.clip(np.array(x), 0.0, L)
        return self._section_x[key]

    def _site_x(
        self, k: int, liMi: np.ndarray, L: np.ndarray, fractions: np.ndarray, points: np.ndarray
    ) -> np.ndarray:
        """Sections of link k at n poses, (n, s) [m].

        Its child joints' current origins (telescopic ones move), the frames riding on
        it, the sensors, in second order the Gauss nodes and its point loads, and the
        tip, last.
        """
        n = L.shape[0]
        site = self.sites[k]
        columns = [liMi[:, c, :3, 3] @ self.tables[k].link.axis for c in site.child_joints]
        columns += [np.full(n, x) for x in site.frame_x]
        columns += [f * L for f in fractions]
        if self.second_order:
            columns += [f * L for f in _GAUSS_F]
            columns += list(points[:, len(site.child_joints) :].T)
        columns.append(L)
        return np.clip(np.stack(columns, axis=1), 0.0, L[:, None])

    def influence(self, k: int, fractions: tuple[float, ...]) -> np.ndarray:
        """Constant map from the loads of fixed-geometry link ``k`` to its responses.

        Rows: q_root (3), q_tip (3), the point forces (k × 3) and moments (k × 3), in
        the beam frame; columns: the displacements then the rotation vectors of every
        section (:meth:`_sections`), (6 + 6k, 6 × sections). Built from the closed forms
        of :func:`boomkit.beam.response_batch` under unit loads.
        """
        key = (k, fractions)
        matrix = self._influence.get(key)
        if matrix is None:
            t = self.tables[k]
            positions = self._fixed[k]
            m = positions.size
            basis = np.eye(6 + 6 * m)
            x = self._sections(k, fractions)
            nb = basis.shape[0]
            disp, rot = response_batch(
                t.stiffness,
                t.link.length,
                basis[:, 0:3],
                basis[:, 3:6],
                basis[:, 6 : 6 + 3 * m].reshape(nb, m, 3),
                np.broadcast_to(positions, (nb, m)),
                basis[:, 6 + 3 * m :].reshape(nb, m, 3),
                np.broadcast_to(positions, (nb, m)),
                np.broadcast_to(x, (nb, x.size)),
            )
            matrix = np.concatenate([disp.reshape(nb, -1), rot.reshape(nb, -1)], axis=1)
            self._influence[key] = matrix
        return matrix

    # -- the steps of an evaluation ------------------------------------------------------
    def _responses(
        self,
        loads: Sequence[LinkLoads],
        points: Sequence[int],
        spans: np.ndarray,
        liMi: np.ndarray,
        key: tuple[float, ...],
        shapes: Sequence[Shape | None] | None,
    ) -> list[_Response]:
        """Every link's sections and responses under its loads (or its given shape)."""
        n = spans.shape[0]
        fractions = np.asarray(key)
        out = []
        for k, (t, ld) in enumerate(zip(self.tables, loads, strict=True)):
            shape = None if shapes is None else shapes[k]
            L = spans[:, k]
            if shape is None and k in self._fixed:
                u = np.concatenate(
                    [ld.q_root, ld.q_tip, ld.forces.reshape(n, -1), ld.moments.reshape(n, -1)],
                    axis=1,
                )
                flat = u @ self.influence(k, key)
                half = flat.shape[1] // 2
                x = self._sections(k, key)[None].repeat(n, 0)
                disp, rot = flat[:, :half].reshape(n, -1, 3), flat[:, half:].reshape(n, -1, 3)
                if self.second_order:
                    disp[..., 0] -= self._shortening(k, key, x, L, rot, fixed=True)
                out.append(_Response(x, disp, rot))
                continue
            x = self._site_x(k, liMi, L, fractions, ld.positions[:, : points[k]])
            if shape is None:
                disp, rot = response_batch(
                    t.stiffness,
                    L[:, None],
                    ld.q_root,
                    ld.q_tip,
                    ld.forces,
                    ld.positions,
                    ld.moments,
                    ld.positions,
                    x,
                )
                if self.second_order:
                    disp[..., 0] -= self._shortening(k, key, x, L, rot, fixed=False)
            else:
                disp, rot = shape(x)
            out.append(_Response(x, disp, rot))
        return out

    def _shortening(
        self,
        k: int,
        key: tuple[float, ...],
        x: np.ndarray,
        L: np.ndarray,
        rot: np.ndarray,
        fixed: bool,
    ) -> np.ndarray:
        """How far sections move back along the span as the link bends [m], (n, s).

        An inextensible centreline that bends with slopes v′, w′ brings the section at x
        closer to the root by ½ ∫₀ˣ (v′² + w′²) dξ (second order in the slopes). The slope
        is the degree-7 polynomial through its values at the Gauss nodes, so the
        integral is exact for the polynomial slopes of distributed and end loads. Only
        the sections that carry something (children, frames) and the tip move; the
        others' shortening changes no lever arm by more than a few parts in 10⁵ of the
        second-order correction and is left out.
        """
        nc, nf, ns, ng, _ = self._counts(k, key, 0)
        g0 = nc + nf + ns
        nodes = rot[:, g0 : g0 + ng]
        slopes = np.concatenate([nodes[..., 2], -nodes[..., 1]], axis=0)  # (2n, 8)
        n = x.shape[0]
        wanted = [*range(nc + nf), x.shape[1] - 1]
        out = np.zeros(x.shape)
        if fixed:
            # Gauss quadrature on [0, f] of each wanted section, through a constant map
            # from the slopes at the span's nodes to the slopes at that section's nodes.
            cached = self._shortening_basis.get((k, key))
            if cached is None:
                f = x[0, wanted] / L[0]
                mapped = (f[:, None] * _GAUSS_F).reshape(-1)
                values = np.vander(mapped, _GAUSS_F.size, increasing=True) @ _GAUSS_FIT
                # Each section's quadrature weights in a block column: a matrix product sums.
                weights = np.zeros((mapped.size, f.size))
                for i in range(f.size):
                    weights[i * _GAUSS_F.size : (i + 1) * _GAUSS_F.size, i] = f[i] * _GAUSS_W
                cached = self._shortening_basis[(k, key)] = (values.T.copy(), weights)
            values_t, weights = cached
            at = slopes @ values_t  # the slopes at every wanted section's nodes, (2n, s × 8)
            squared = (at * at) @ weights
            out[:, wanted] = 0.5 * L[:, None] * (squared[:n] + squared[n:])
            return out
        coef = slopes @ _GAUSS_FIT.T  # powers of the span fraction
        products = coef[:n, :, None] * coef[:n, None, :] + coef[n:, :, None] * coef[n:, None, :]
        f = x[:, wanted] / L[:, None]
        basis = f[..., None] ** _POWERS / _POWERS
        out[:, wanted] = 0.5 * L[:, None] * np.einsum("nsm,nm->ns", basis, products.reshape(n, -1))
        return out

    def _compose(
        self, responses: Sequence[_Response], liMi: np.ndarray, oMi: np.ndarray, all_frames: bool
    ) -> tuple[dict[tuple[int, int], np.ndarray], np.ndarray, np.ndarray, np.ndarray]:
        """Section transforms where something rides, the deflected joints and frames."""
        n = liMi.shape[0]
        ride_x: list[np.ndarray] = []
        ride_u: list[np.ndarray] = []
        ride_r: list[np.ndarray] = []
        ride_key: list[tuple[int, int]] = []
        for k, (t, site, r) in enumerate(zip(self.tables, self.sites, responses, strict=True)):
            nc = len(site.child_joints)
            wanted = list(range(nc)) + [
                nc + i for i, f in enumerate(site.frames) if all_frames or f == self.frame_id
            ]
            if wanted:
                jRb = t.link.jRb
                m = len(wanted)
                ride_x.append(r.x[:, wanted])
                ride_u.append((r.disp[:, wanted].reshape(-1, 3) @ jRb.T).reshape(n, m, 3))
                ride_r.append((r.rot[:, wanted].reshape(-1, 3) @ jRb.T).reshape(n, m, 3))
                ride_key.extend((k, w) for w in wanted)
        placed = (
            section_placements(
                self._link_axes[[k_ for k_, _ in ride_key]],
                np.concatenate(ride_x, axis=1),
                np.concatenate(ride_u, axis=1),
                np.concatenate(ride_r, axis=1),
            )
            if ride_key
            else np.zeros((n, 0, 4, 4))
        )
        transforms = {key_: placed[:, i] for i, key_ in enumerate(ride_key)}
        oD = np.empty_like(oMi)
        oD[:, 0] = EYE4
        for i in range(1, self.nj):
            parent = self.parents[i]
            at = self._joint_site.get(i)
            if at is None:
                oD[:, i] = oD[:, parent] @ liMi[:, i]
            else:
                oD[:, i] = oD[:, parent] @ transforms[at] @ liMi[:, i]
        if all_frames:
            on = np.repeat(self._frame_eyes, n, axis=0)
            for f, at in self._frame_site.items():
                on[:, f] = transforms[at]
            placements = self.frame_placements
            oMf_r = oMi[:, self.frame_joints] @ placements
            oMf_d = oD[:, self.frame_joints] @ on @ placements
        else:
            j = self.frame_joints[self.frame_id]
            placement = self.frame_placements[self.frame_id]
            oMf_r = (oMi[:, j] @ placement)[:, None]
            at = self._frame_site.get(self.frame_id)
            carried = oD[:, j] if at is None else oD[:, j] @ transforms[at]
            oMf_d = (carried @ placement)[:, None]
        return transforms, oD, oMf_r, oMf_d

    def _with_couples(
        self, k: int, loads: LinkLoads, L: np.ndarray, couples: np.ndarray | None
    ) -> LinkLoads:
        """The loads of link k with point couples [N·m] (n, nodes, 3) at its Gauss nodes."""
        n = L.shape[0]
        nodes = _GAUSS_F.size
        if couples is None:
            couples = np.zeros((n, nodes, 3))
        return LinkLoads(
            length=loads.length,
            q_root=loads.q_root,
            q_tip=loads.q_tip,
            forces=np.concatenate([loads.forces, np.zeros((n, nodes, 3))], axis=1),
            moments=np.concatenate([loads.moments, couples], axis=1),
            positions=np.concatenate([loads.positions, L[:, None] * _GAUSS_F], axis=1),
        )

    def _second_order(
        self,
        q: np.ndarray,
        liMi: np.ndarray,
        oMi: np.ndarray,
        spans: np.ndarray,
        key: tuple[float, ...],
        points: Sequence[int],
        loads: Sequence[LinkLoads],
        responses: list[_Response],
        chain: tuple[dict[tuple[int, int], np.ndarray], np.ndarray, np.ndarray, np.ndarray],
        all_frames: bool,
        skip: np.ndarray,
    ) -> tuple:
        """Fixed-point iteration of the loads on the deflected geometry (class docstring)."""
        n = q.shape[0]
        case = self.case
        iterations = np.zeros(n, dtype=int)
        previous = self._watch(responses, chain)
        change = np.full(n, np.inf)
        growing = np.zeros(n, dtype=int)
        for iteration in range(1, SECOND_ORDER_ITERATIONS + 1):
            transforms, oD, _, _ = chain
            bent = liMi.copy()
            for i, at in self._joint_site.items():
                bent[:, i] = transforms[at] @ liMi[:, i]
            # The displaced weight (and wind, tip force) of what rides on each link,
            # as a moment at its joint; the children's displacement is in `bent`.
            extra = np.zeros((n, self.nj, 6))
            for k, (t, ld, r) in enumerate(zip(self.tables, loads, responses, strict=True)):
                nc, nf, ns, ng, npt = self._counts(k, key, points[k])
                g0 = nc + nf + ns
                L = spans[:, k]
                u_g = r.disp[:, g0 : g0 + ng]
                q_g = ld.q_root[:, None] + (ld.q_tip - ld.q_root)[:, None] * _GAUSS_F[:, None]
                weight = (_GAUSS_W * L[:, None])[..., None]
                moment = (weight * cross3(u_g, q_g)).sum(1)
                if npt:
                    u_p = r.disp[:, g0 + ng : g0 + ng + npt]
                    moment = moment + cross3(u_p, ld.forces[:, nc : points[k]]).sum(1)
                extra[:, t.link.joint_id, 3:] = moment @ t.link.jRb.T
            fext = external_wrenches(case, oD)
            fext = extra if fext is None else fext + extra
            _, static, wrench = self._vector.statics(q, bent, oD, fext)
            # Child wrenches turned by the bent sections, applied at their span points.
            mixed = bent.copy()
            mixed[..., :3, 3] = liMi[..., :3, 3]
            base = beam_loads(case, mixed, oD, wrench, spans)
            loads = [
                self._with_couples(k, ld, spans[:, k], self._couples(k, ld, r, spans[:, k], key))
                for k, (ld, r) in enumerate(zip(base, responses, strict=True))
            ]
            responses = self._responses(loads, points, spans, liMi, key, None)
            chain = self._compose(responses, liMi, oMi, all_frames)
            now = self._watch(responses, chain)
            step = np.abs(now - previous).max(axis=1)
            previous = now
            growing = np.where(step > change, growing + 1, 0)
            # Poses already refused as implausible are carried along, not waited for.
            change = np.where(skip, 0.0, step)
            growing[skip] = 0
            moving = change >= SECOND_ORDER_TOL
            iterations[~moving & (iterations == 0)] = iteration
            if not moving.any():
                return loads, responses, chain, static, wrench, iterations
            if np.any(growing >= 3) or not np.all(np.isfinite(change)):
                break
        bad = int(np.flatnonzero(change >= SECOND_ORDER_TOL)[0])
        raise BoomkitError(
            f"second-order statics do not converge at pose {bad} (the endpoint still moves "
            f"{change[bad]:.3g} m per iteration after {iteration}): the boom is too soft for "
            "its loads, or near buckling; check the EI values and the loads, or use "
            "--theory linear"
        )

    def _couples(
        self, k: int, loads: LinkLoads, response: _Response, L: np.ndarray, key: tuple
    ) -> np.ndarray:
        """Beam-column couples at the Gauss nodes: w L u′(ξ) × V(ξ), beam frame, (n, nodes, 3).

        V(ξ) is the resultant of the loads outboard of ξ: the point forces beyond it and
        the distributed load from ξ to L; u′ = (0, v′, w′) the slope of the deflection.
        """
        nc, nf, ns, ng, _ = self._counts(k, key, loads.positions.shape[1])
        g0 = nc + nf + ns
        xi = L[:, None] * _GAUSS_F  # (n, nodes)
        rot = response.rot[:, g0 : g0 + ng]
        slope = np.stack([np.zeros_like(xi), rot[..., 2], -rot[..., 1]], axis=-1)
        beyond = (loads.positions[:, None, :] > xi[..., None]).astype(float)
        outboard = np.einsum("ngk,nki->ngi", beyond, loads.forces)
        Lc = L[:, None, None]
        x3 = xi[..., None]
        dq = loads.q_tip - loads.q_root
        outboard = outboard + loads.q_root[:, None] * (Lc - x3)
        outboard = outboard + dq[:, None] * (Lc * Lc - x3 * x3) / (2.0 * Lc)
        weight = (_GAUSS_W * L[:, None])[..., None]
        return weight * cross3(slope, outboard)

    def _watch(self, responses: Sequence[_Response], chain: tuple) -> np.ndarray:
        """What convergence is judged on: every link's tip and the endpoint, (n, 3 (l + 1))."""
        frames = chain[3]
        end = frames[:, 0] if frames.shape[1] == 1 else frames[:, self.frame_id]
        return np.concatenate([*(r.disp[:, -1] for r in responses), end[:, :3, 3]], axis=1)

    def evaluate(
        self,
        q: np.ndarray,
        sensor_fractions: Sequence[float] = (),
        shapes: Sequence[Shape | None] | None = None,
        all_frames: bool = False,
        skip_implausible: bool = True,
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

        Raises:
            BoomkitError: second-order statics do not converge.
        """
        # A link absurdly soft overflows; the result is then refused as implausible
        # (not a finite deflection), so numpy's own warnings would only add noise.
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            return self._evaluate(q, sensor_fractions, shapes, all_frames, skip_implausible)

    def _evaluate(
        self,
        q: np.ndarray,
        sensor_fractions: Sequence[float],
        shapes: Sequence[Shape | None] | None,
        all_frames: bool,
        skip_implausible: bool,
    ) -> BatchState:
        if q.ndim != 2 or q.shape[1] != self.nv:
            raise PoseError(f"expected poses of {self.nv} joint values, got shape {q.shape}")
        if not np.isfinite(q).all():
            raise PoseError("joint values must be finite numbers; got NaN or infinity")
        n = q.shape[0]
        kin, case = self.kinematics, self.case
        liMi, oMi = kin.placements(q)
        fext = external_wrenches(case, oMi)
        gravity, static, wrench = kin.statics(q, liMi, oMi, fext)
        spans = current_spans(case, liMi)
        loads: Sequence[LinkLoads] = beam_loads(case, liMi, oMi, wrench, spans)
        points = [ld.positions.shape[1] for ld in loads]
        key = tuple(float(f) for f in sensor_fractions)
        second = self.second_order and shapes is None
        if self.second_order:
            loads = [self._with_couples(k, ld, spans[:, k], None) for k, ld in enumerate(loads)]
        responses = self._responses(loads, points, spans, liMi, key, shapes)
        chain = self._compose(responses, liMi, oMi, all_frames)
        iterations = np.zeros(n, dtype=int)
        refused = None
        if second:
            skip = np.zeros(n, dtype=bool)
            if skip_implausible:
                linear = self._state(
                    q, oMi, spans, loads, responses, chain, gravity, static, wrench, key,
                    all_frames, iterations, None,
                )  # fmt: skip
                skip = linear.implausible()
            loads, responses, chain, static, wrench, iterations = self._second_order(
                q, liMi, oMi, spans, key, points, loads, responses, chain, all_frames, skip
            )
            refused = skip
        return self._state(
            q, oMi, spans, loads, responses, chain, gravity, static, wrench, key, all_frames,
            iterations, refused,
        )  # fmt: skip

    def _state(
        self,
        q: np.ndarray,
        oMi: np.ndarray,
        spans: np.ndarray,
        loads: Sequence[LinkLoads],
        responses: Sequence[_Response],
        chain: tuple,
        gravity: np.ndarray,
        static: np.ndarray,
        wrench: np.ndarray,
        key: tuple[float, ...],
        all_frames: bool,
        iterations: np.ndarray,
        refused: np.ndarray | None,
    ) -> BatchState:
        """The results of an evaluation as a :class:`BatchState`."""
        n = q.shape[0]
        _, oD, oMf_r, oMf_d = chain
        ns = len(key)
        nl = len(self.tables)
        sensor_rot = np.zeros((n, nl, ns, 3))
        tip_disp = np.zeros((n, nl, 3))
        tip_rotvec = np.zeros((n, nl, 3))
        for k, r in enumerate(responses):
            nc, nf = len(self.sites[k].child_joints), len(self.sites[k].frames)
            sensor_rot[:, k] = r.rot[:, nc + nf : nc + nf + ns]
            tip_disp[:, k] = r.disp[:, -1]
            tip_rotvec[:, k] = r.rot[:, -1]
        end = self.frame_id if all_frames else 0
        # The own tip rotation about the joint axis: (jRb r) · a = r · (jRbᵀ a).
        tip_rotation = (tip_rotvec * self._axis_in_beam).sum(-1)
        return BatchState(
            q=q,
            endpoint_rigid=oMf_r[:, end, :3, 3],
            endpoint_deflected=oMf_d[:, end, :3, 3],
            rotation_rigid=oMf_r[:, end, :3, :3],
            rotation_deflected=oMf_d[:, end, :3, :3],
            gravity_torque=gravity,
            static_torque=static,
            joint_wrench=wrench[:, 1:],
            oMi_rigid=oMi,
            oMi_deflected=oD,
            loads=tuple(loads),
            spans=spans,
            tip_displacement=tip_disp,
            tip_rotation_vector=tip_rotvec,
            tip_rotation=tip_rotation,
            sensor_rotation=sensor_rot,
            oMf_rigid=oMf_r if all_frames else None,
            oMf_deflected=oMf_d if all_frames else None,
            iterations=iterations,
            theory=self.theory,
            refused=refused,
        )

    def jacobian(self, state: BatchState, deflected: bool = True) -> np.ndarray:
        """Endpoint frame Jacobian of the deflected chain, section transforms held fixed.

        Linear then angular rows, base-frame axes, (n, 6, nv). With ``deflected=False``,
        the rigid chain's.

        For 1-DoF joints this is Pinocchio's LOCAL_WORLD_ALIGNED frame Jacobian of the
        deflected model; the tests compare the two.
        """
        n = state.q.shape[0]
        jac = np.zeros((n, 6, self.nv))
        p_e = state.endpoint_deflected if deflected else state.endpoint_rigid
        oMi = state.oMi_deflected if deflected else state.oMi_rigid
        for i in range(1, self.nj):
            col = self.column[i]
            rot = oMi[:, i, :3, :3]
            if self.revolute[i]:
                axis = rot @ self.subspace[i, 3:]
                jac[:, :3, col] = cross3(axis, p_e - oMi[:, i, :3, 3])
                jac[:, 3:, col] = axis
            else:
                jac[:, :3, col] = rot @ self.subspace[i, :3]
        return jac

    def pose_state(
        self, state: BatchState, i: int, joint_names: tuple[str, ...], frame: str
    ) -> PoseState:
        """Pose ``i`` of a state evaluated with ``all_frames``, as a :class:`PoseState`."""
        if state.oMf_rigid is None or state.oMf_deflected is None:
            raise ValueError("pose_state needs a state evaluated with all_frames=True")
        oMi_r, oMi_d = state.oMi_rigid[i], state.oMi_deflected[i]
        links = []
        for k, t in enumerate(self.tables):
            link = t.link
            j = link.joint_id
            u_tip = link.jRb @ state.tip_displacement[i, k]
            r_tip = link.jRb @ state.tip_rotation_vector[i, k]
            tip_local = link.axis * state.spans[i, k]
            rot = oMi_r[j, :3, :3]
            links.append(
                LinkDeflection(
                    name=link.name,
                    joint=link.joint_name,
                    joint_id=j,
                    length=float(state.spans[i, k]),
                    load=state.loads[k].at(i),
                    stiffness=t.stiffness,
                    tip_rigid=rot @ tip_local + oMi_r[j, :3, 3],
                    tip_deflected=oMi_d[j, :3, :3] @ (tip_local + u_tip) + oMi_d[j, :3, 3],
                    elastic_tip_displacement=rot @ u_tip,
                    elastic_tip_rotation=rot @ r_tip,
                    tip_rotation=float(state.tip_rotation[i, k]),
                )
            )
        return PoseState(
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
        )
