"""Batched evaluation: deflection and compensation of many poses at once.

The same model as :meth:`boomkit.Boom.pose` and :func:`boomkit.compensation.compensate`
for an (n, nv) array of poses. Pinocchio still does the rigid-body work pose by pose
(RNEA gives the joint placements, the gravity torques and the wrench of every
subtree); what follows — beam loads, beam responses, section transforms, composing the
deflected chain, Jacobians and Newton steps — runs in numpy across all poses at once.
Profiling the per-pose path showed its time in Python: building load objects, calling
the beam module link by link, and writing section transforms into a Pinocchio model
before its forward kinematics. The tests check that both paths agree to 1e-9.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from boomkit.beam import response_batch
from boomkit.boom import Boom
from boomkit.compensation import (
    MAX_ITERATIONS,
    ORIENTATION_TOL,
    POSITION_TOL,
    prioritised_step,
    slewing_joints,
)
from boomkit.errors import BoomkitError
from boomkit.model import Load
from boomkit.statics import external_forces

__all__ = ["BatchCompensation", "BatchKernel", "BatchState"]


def _skew_exp(r: np.ndarray) -> np.ndarray:
    """Rotation matrices exp([r]×) of rotation vectors r (..., 3) (Rodrigues)."""
    theta = np.linalg.norm(r, axis=-1)[..., None, None]
    k = np.zeros(r.shape[:-1] + (3, 3))
    k[..., 0, 1], k[..., 0, 2], k[..., 1, 2] = -r[..., 2], r[..., 1], -r[..., 0]
    k[..., 1, 0], k[..., 2, 0], k[..., 2, 1] = r[..., 2], -r[..., 1], r[..., 0]
    small = theta < 1e-8
    safe = np.where(small, 1.0, theta)
    a = np.where(small, 1.0 - theta**2 / 6.0, np.sin(safe) / safe)
    b = np.where(small, 0.5 - theta**2 / 24.0, (1.0 - np.cos(safe)) / (safe * safe))
    return np.eye(3) + a * k + b * (k @ k)


def _log3(rot: np.ndarray) -> np.ndarray:
    """Rotation vectors of rotation matrices (..., 3, 3), angles below π."""
    cos = np.clip((np.trace(rot, axis1=-2, axis2=-1) - 1.0) / 2.0, -1.0, 1.0)
    theta = np.arccos(cos)
    vee = np.stack(
        [
            rot[..., 2, 1] - rot[..., 1, 2],
            rot[..., 0, 2] - rot[..., 2, 0],
            rot[..., 1, 0] - rot[..., 0, 1],
        ],
        axis=-1,
    )
    small = theta < 1e-8
    factor = np.where(
        small, 0.5 + theta**2 / 12.0, theta / (2.0 * np.sin(np.where(small, 1.0, theta)))
    )
    return factor[..., None] * vee


@dataclass(frozen=True)
class BatchState:
    """Rigid and deflected results of n poses.

    Attributes:
        q: joint values [rad], (n, nv).
        endpoint_rigid: rigid endpoint, base frame [m], (n, 3).
        endpoint_deflected: deflected endpoint [m], (n, 3).
        rotation_rigid: rigid endpoint frame orientation, (n, 3, 3).
        rotation_deflected: deflected endpoint frame orientation, (n, 3, 3).
        gravity_torque: the holding torques [N·m], (n, nv): g(q), plus the external
            loads' share when the load case has wind or a tip force.
        oMi_deflected: deflected joint placements, (n, njoints, 4, 4).
        tip_displacement: each flexible link's own cantilever tip displacement in its
            beam frame (axial, luffing, lateral) [m], (n, nlinks, 3).
        tip_rotation: each flexible link's own tip rotation about its joint axis [rad],
            (n, nlinks).
        slopes: own luffing slopes v′ at the requested sensor fractions [rad],
            (n, nlinks, k).
        spans: each flexible link's current span [m], (n, nlinks).
    """

    q: np.ndarray
    endpoint_rigid: np.ndarray
    endpoint_deflected: np.ndarray
    rotation_rigid: np.ndarray
    rotation_deflected: np.ndarray
    gravity_torque: np.ndarray
    oMi_deflected: np.ndarray
    tip_displacement: np.ndarray
    tip_rotation: np.ndarray
    slopes: np.ndarray
    spans: np.ndarray

    def __post_init__(self) -> None:
        n = np.shape(self.q)[0]
        for name in ("endpoint_rigid", "endpoint_deflected", "gravity_torque", "tip_rotation"):
            if np.shape(getattr(self, name))[0] != n:
                raise ValueError(f"BatchState.{name} must have {n} rows")

    @property
    def deviation(self) -> np.ndarray:
        """|deflected − rigid| endpoint [m], (n,)."""
        return np.linalg.norm(self.endpoint_deflected - self.endpoint_rigid, axis=1)


@dataclass(frozen=True)
class BatchCompensation:
    """Compensated commands of n poses (see :class:`boomkit.compensation.Compensation`).

    Attributes:
        method: ``exact``, ``paper`` or ``none``.
        q_target: target joint values [rad], (n, nv).
        q_command: commanded joint values [rad], (n, nv).
        endpoint_target: rigid endpoint at the target [m], (n, 3).
        endpoint_compensated: deflected endpoint at the command [m], (n, 3).
        orientation_residual: endpoint frame orientation error [rad], (n,).
        iterations: Newton iterations per pose, (n,).
        limited: joints clamped to their range, (n, nv) bool.
        unmet_position: the position could not be met, (n,) bool.
        unmet_orientation: the orientation could not be met, (n,) bool.
    """

    method: str
    q_target: np.ndarray
    q_command: np.ndarray
    endpoint_target: np.ndarray
    endpoint_compensated: np.ndarray
    orientation_residual: np.ndarray
    iterations: np.ndarray
    limited: np.ndarray
    unmet_position: np.ndarray
    unmet_orientation: np.ndarray

    @property
    def dq(self) -> np.ndarray:
        """Commanded − target [rad], (n, nv)."""
        return self.q_command - self.q_target

    @property
    def residual(self) -> np.ndarray:
        """|compensated − target| [m], (n,)."""
        return np.linalg.norm(self.endpoint_compensated - self.endpoint_target, axis=1)


class BatchKernel:
    """Vectorised deflection of one boom under one load case.

    Args:
        boom: the boom.
        load: the load case.
        frame: the endpoint frame; the boom's default when ``None``.
        sensor_fractions: positions (fractions of each span) where the own luffing
            slope is also wanted, e.g. for simulated inclinometers.
    """

    def __init__(
        self,
        boom: Boom,
        load: Load | None = None,
        frame: str | None = None,
        sensor_fractions: tuple[float, ...] = (),
    ) -> None:
        self.boom = boom
        self.load = load or Load()
        case = boom.case(self.load, frame).statics
        model = case.model
        self.model = model
        self.data = model.createData()
        self.nj = model.njoints
        self.nv = model.nv
        self.parents = list(model.parents)
        self.gravity = case.gravity
        self.lower, self.upper = boom.lower, boom.upper
        self.joint_axes = boom.boom_model.joint_axes
        joint_map = boom.boom_model.urdf.joint_map
        self.prismatic = np.array([joint_map[n].type == "prismatic" for n in boom.joint_names])
        self.case = case
        self.tables = case.tables
        self.flex_index = {t.link.joint_id: k for k, t in enumerate(case.tables)}
        frame_obj = model.frames[case.frame_id]
        self.frame_joint = frame_obj.parentJoint
        self.frame_placement = frame_obj.placement.homogeneous
        self.sensor_fractions = np.asarray(sensor_fractions, dtype=float)
        self._zero = np.zeros(model.nv)
        self._children = sorted({c for t in case.tables for c in t.child_joints})
        self._continuous = model.nq != model.nv
        self.slewing = slewing_joints(boom)

    # -- rigid part: Pinocchio, pose by pose ---------------------------------------------
    def _rigid(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict[int, np.ndarray]]:
        n = q.shape[0]
        model, data, zero = self.model, self.data, self._zero
        liM = np.empty((n, self.nj, 4, 4))
        liM[:, 0] = np.eye(4)
        tau = np.empty((n, self.nv))
        wrench = {c: np.empty((n, 6)) for c in self._children}
        neutral = pin.neutral(model)
        external = self.load.external
        for k in range(n):
            qk = pin.integrate(model, neutral, q[k]) if self._continuous else q[k]
            if external:
                pin.forwardKinematics(model, data, qk)
                rotations = [data.oMi[j].rotation for j in range(self.nj)]
                fext = external_forces(self.case, rotations)
                tau[k] = pin.rnea(model, data, qk, zero, zero, fext)
            else:
                tau[k] = pin.rnea(model, data, qk, zero, zero)
            for i in range(1, self.nj):
                liM[k, i] = data.liMi[i].homogeneous
            for c, arr in wrench.items():
                arr[k] = data.f[c].vector
        return liM, tau, wrench

    # -- everything else: numpy, all poses at once ---------------------------------------
    def evaluate(self, q: np.ndarray) -> BatchState:
        """Rigid and deflected results at the joint values ``q`` (n, nv) [rad]."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        if q.shape[1] != self.nv:
            raise BoomkitError(f"expected poses of {self.nv} joint values, got shape {q.shape}")
        n = q.shape[0]
        liM, tau, wrench = self._rigid(q)
        oM = np.empty_like(liM)
        oM[:, 0] = np.eye(4)
        for i in range(1, self.nj):
            oM[:, i] = oM[:, self.parents[i]] @ liM[:, i]
        sections: dict[int, dict[str, np.ndarray]] = {}
        nl = len(self.tables)
        tip_disp = np.zeros((n, nl, 3))
        tip_rot = np.zeros((n, nl))
        slopes = np.zeros((n, nl, self.sensor_fractions.size))
        spans = np.zeros((n, nl))
        for k, t in enumerate(self.tables):
            link = t.link
            j, axis, jRb = link.joint_id, link.axis, link.jRb
            if link.telescopic is None:
                L = np.full(n, link.length)
            else:
                L = liM[:, link.telescopic, :3, 3] @ axis
                if np.any(L <= 1e-6):
                    raise BoomkitError(
                        f"the span of link '{link.name}' collapses at some pose; extend the "
                        "telescopic joint"
                    )
            Lc = L[:, None]
            g_j = np.einsum("nki,k->ni", oM[:, j, :3, :3], self.gravity)
            forces, points, moments = [], [], []
            for c in t.child_joints:
                rot = liM[:, c, :3, :3]
                forces.append(-np.einsum("nij,nj->ni", rot, wrench[c][:, :3]))
                moments.append(-np.einsum("nij,nj->ni", rot, wrench[c][:, 3:]))
                points.append(liM[:, c, :3, 3])
            for mass, p in zip(t.point_masses, t.point_positions, strict=True):
                forces.append(mass * g_j)
                points.append(np.broadcast_to(p, (n, 3)))
                moments.append(np.zeros((n, 3)))
            q_root = np.zeros((n, 3))
            q_tip = np.zeros((n, 3))
            weight = t.spread_mass * g_j
            sc = t.spread_com
            if t.spread_mass > 0:
                # Linear where the centre of mass is in the span's middle third, else lumped.
                spread = ((L / 3.0 <= sc) & (sc <= 2.0 * L / 3.0))[:, None]
                q_root = q_root + np.where(spread, (4.0 - 6.0 * sc / Lc) * weight / Lc, 0.0)
                q_tip = q_tip + np.where(spread, (6.0 * sc / Lc - 2.0) * weight / Lc, 0.0)
                forces.append(np.where(spread, 0.0, weight))
                points.append(np.broadcast_to(sc * axis + t.spread_offset, (n, 3)))
                moments.append(np.zeros((n, 3)))
                if np.any(t.spread_offset):
                    forces.append(np.zeros((n, 3)))
                    points.append(np.broadcast_to(sc * axis, (n, 3)))
                    moments.append(np.where(spread, np.cross(t.spread_offset, weight), 0.0))
            if t.line_mass > 0:
                q_root = q_root + t.line_mass * g_j
                q_tip = q_tip + t.line_mass * g_j
            wind = self.case.wind
            if wind.any():
                rot = oM[:, j, :3, :3]
                axis_w = rot @ axis
                normal = wind - (axis_w @ wind)[:, None] * axis_w
                per_length = np.einsum("nki,nk->ni", rot, normal) * (link.side_area / link.length)
                q_root = q_root + per_length
                q_tip = q_tip + per_length
            if self.case.tip_force.any() and self.frame_joint == j:
                forces.append(np.einsum("nki,k->ni", oM[:, j, :3, :3], self.case.tip_force))
                points.append(np.broadcast_to(self.case.frame_point, (n, 3)))
                moments.append(np.zeros((n, 3)))
            if forces:
                f = np.stack(forces, axis=1)
                p = np.stack(points, axis=1)
                m = np.stack(moments, axis=1)
                s = np.clip(p @ axis, 0.0, Lc)
                m = m + np.cross(p - s[..., None] * axis, f)
            else:
                f = p = m = np.zeros((n, 0, 3))
                s = np.zeros((n, 0))
            # Sites: child joints, the endpoint frame if it rides here, sensors, the tip.
            site_names = [f"joint{c}" for c in t.child_joints]
            site_x = [np.clip(liM[:, c, :3, 3] @ axis, 0.0, L) for c in t.child_joints]
            if self.frame_joint == j:
                site_names.append("frame")
                site_x.append(np.clip(self.frame_placement[:3, 3] @ axis, 0.0, L))
            site_x.extend(fr * L for fr in self.sensor_fractions)
            site_x.append(L)
            x = np.stack(site_x, axis=1)
            disp, rot = response_batch(
                t.stiffness, Lc, q_root @ jRb, q_tip @ jRb, f @ jRb, s, m @ jRb, s, x
            )
            # Section transforms in the joint frame: p ↦ R (p − s·e) + s·e + u.
            d_rot = _skew_exp(rot @ jRb.T)
            centre = x[..., None] * axis
            shift = centre + disp @ jRb.T - np.einsum("nsij,nsj->nsi", d_rot, centre)
            transform = np.zeros(d_rot.shape[:-2] + (4, 4))
            transform[..., :3, :3] = d_rot
            transform[..., :3, 3] = shift
            transform[..., 3, 3] = 1.0
            sections[j] = {name: transform[:, i] for i, name in enumerate(site_names)}
            ns = self.sensor_fractions.size
            if ns:
                slopes[:, k] = rot[:, len(site_names) : len(site_names) + ns, 2]
            tip_disp[:, k] = disp[:, -1]
            spans[:, k] = L
            tip_rot[:, k] = (rot[:, -1] @ jRb.T) @ link.joint_axis
        oD = np.empty_like(oM)
        oD[:, 0] = np.eye(4)
        for i in range(1, self.nj):
            parent = self.parents[i]
            if parent in sections:
                oD[:, i] = oD[:, parent] @ sections[parent][f"joint{i}"] @ liM[:, i]
            else:
                oD[:, i] = oD[:, parent] @ liM[:, i]
        jf = self.frame_joint
        rigid = oM[:, jf] @ self.frame_placement
        if jf in sections:
            deflected = oD[:, jf] @ sections[jf]["frame"] @ self.frame_placement
        else:
            deflected = oD[:, jf] @ self.frame_placement
        return BatchState(
            q=q,
            endpoint_rigid=rigid[:, :3, 3],
            endpoint_deflected=deflected[:, :3, 3],
            rotation_rigid=rigid[:, :3, :3],
            rotation_deflected=deflected[:, :3, :3],
            gravity_torque=tau,
            oMi_deflected=oD,
            tip_displacement=tip_disp,
            tip_rotation=tip_rot,
            slopes=slopes,
            spans=spans,
        )

    # -- compensation --------------------------------------------------------------------
    def jacobian(self, state: BatchState) -> np.ndarray:
        """Frame Jacobian (linear; angular) of the deflected chain, deflection frozen, (n, 6, nv).

        For 1-DoF joints this is Pinocchio's LOCAL_WORLD_ALIGNED frame Jacobian of the
        deflected model; the tests compare the two.
        """
        n = state.q.shape[0]
        jac = np.zeros((n, 6, self.nv))
        p_e = state.endpoint_deflected
        for i in range(1, self.nj):
            col = i - 1
            axis = state.oMi_deflected[:, i, :3, :3] @ self.joint_axes[col]
            if self.prismatic[col]:
                jac[:, :3, col] = axis
            else:
                jac[:, :3, col] = np.cross(axis, p_e - state.oMi_deflected[:, i, :3, 3])
                jac[:, 3:, col] = axis
        return jac

    def compensate(self, q: np.ndarray, method: str = "exact") -> BatchCompensation:
        """Compensated commands for the target joint values ``q`` (n, nv) [rad]."""
        q_t = np.atleast_2d(np.asarray(q, dtype=float))
        n = q_t.shape[0]
        target = self.evaluate(q_t)
        p_t, r_t = target.endpoint_rigid, target.rotation_rigid
        free = np.ones((n, self.nv), dtype=bool)
        limited = np.zeros((n, self.nv), dtype=bool)
        iterations = np.zeros(n, dtype=int)
        if method == "none":
            q_c = q_t.copy()
            final = target
        elif method == "paper":
            dq = np.zeros_like(q_t)
            for k, t in enumerate(self.tables):
                col = t.link.joint_id - 1
                if not self.prismatic[col]:
                    dq[:, col] += -target.tip_displacement[:, k, 1] / target.spans[:, k]
            dev = target.endpoint_deflected - target.endpoint_rigid
            for col in np.flatnonzero(self.slewing):
                oMi = target.oMi_deflected[:, col + 1]
                axis = oMi[:, :3, :3] @ self.joint_axes[col]
                t = np.cross(axis, target.endpoint_rigid - oMi[:, :3, 3])
                tt = np.einsum("ni,ni->n", t, t)
                dq[:, col] += np.where(
                    tt > 1e-12, -np.einsum("ni,ni->n", dev, t) / np.where(tt > 1e-12, tt, 1.0), 0.0
                )
            q_c = self._clamp(q_t + dq, free, limited)
            iterations[:] = 1
            final = self.evaluate(q_c)
        elif method == "exact":
            q_c, iterations = self._exact(q_t, p_t, r_t, target, free, limited)
            final = self.evaluate(q_c)
        else:
            raise BoomkitError(f"unknown compensation method '{method}'; use exact, paper or none")
        orientation = np.linalg.norm(
            _log3(r_t @ np.swapaxes(final.rotation_deflected, 1, 2)), axis=1
        )
        position = np.linalg.norm(final.endpoint_deflected - p_t, axis=1)
        exact = method == "exact"
        return BatchCompensation(
            method=method,
            q_target=q_t,
            q_command=q_c,
            endpoint_target=p_t,
            endpoint_compensated=final.endpoint_deflected,
            orientation_residual=orientation,
            iterations=iterations,
            limited=limited,
            unmet_position=exact & (position > 10 * POSITION_TOL),
            unmet_orientation=exact & (orientation > 1e-6),
        )

    def _clamp(self, q: np.ndarray, free: np.ndarray, limited: np.ndarray) -> np.ndarray:
        out = np.clip(q, self.lower, self.upper)
        hit = (out != q) & free
        free[hit] = False
        limited[hit] = True
        return out

    def _exact(
        self,
        q_t: np.ndarray,
        p_t: np.ndarray,
        r_t: np.ndarray,
        first: BatchState,
        free: np.ndarray,
        limited: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        n = q_t.shape[0]
        q = q_t.copy()
        iterations = np.zeros(n, dtype=int)
        previous = np.full(n, np.inf)
        active = np.arange(n)
        state = first
        for iteration in range(1, MAX_ITERATIONS + 1):
            e_p = p_t[active] - state.endpoint_deflected
            e_o = _log3(r_t[active] @ np.swapaxes(state.rotation_deflected, 1, 2))
            norm_o = np.linalg.norm(e_o, axis=1)
            done = (np.linalg.norm(e_p, axis=1) < POSITION_TOL) & (
                (norm_o < ORIENTATION_TOL) | (np.abs(previous[active] - norm_o) < 1e-12)
            )
            done |= ~free[active].any(axis=1)
            iterations[active[done]] = iteration - 1
            keep = ~done
            if not keep.any():
                return q, iterations
            active, e_p, e_o = active[keep], e_p[keep], e_o[keep]
            previous[active] = norm_o[keep]
            sub = _select(state, keep)
            mask = free[active][:, None, :]
            jac = self.jacobian(sub) * mask
            dq = prioritised_step(jac[:, :3], jac[:, 3:], e_p, e_o) * free[active]
            stepped = q[active] + dq
            clipped = np.clip(stepped, self.lower, self.upper)
            hit = (clipped != stepped) & free[active]
            rows, cols = np.nonzero(hit)
            free[active[rows], cols] = False
            limited[active[rows], cols] = True
            q[active] = clipped
            state = self.evaluate(q[active])
        iterations[active] = MAX_ITERATIONS
        return q, iterations


def _select(state: BatchState, keep: np.ndarray) -> BatchState:
    return BatchState(
        q=state.q[keep],
        endpoint_rigid=state.endpoint_rigid[keep],
        endpoint_deflected=state.endpoint_deflected[keep],
        rotation_rigid=state.rotation_rigid[keep],
        rotation_deflected=state.rotation_deflected[keep],
        gravity_torque=state.gravity_torque[keep],
        oMi_deflected=state.oMi_deflected[keep],
        tip_displacement=state.tip_displacement[keep],
        tip_rotation=state.tip_rotation[keep],
        slopes=state.slopes[keep],
        spans=state.spans[keep],
    )
