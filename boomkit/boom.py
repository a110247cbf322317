"""The Python API: load a boom, evaluate poses.

Example:
    >>> import boomkit
    >>> boom = boomkit.load("urdf/boom_24m_3r.urdf")
    >>> state = boom.pose(np.radians([0, 5, -5, 35]))
    >>> state.deviation  # [m]
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from boomkit.beam import response
from boomkit.deflection import Deflector, LinkDeflection, PoseState, Shape, section_transform
from boomkit.errors import JointLimitError, PoseError
from boomkit.model import BoomModel, FlexLink, Load, load_model
from boomkit.statics import LoadCase, solve_statics

if TYPE_CHECKING:
    from boomkit.batch import BatchCompensation, BatchKernel, BatchState

__all__ = ["Boom", "load"]

#: Slack on joint limits, so that a limit typed in degrees still passes [rad].
LIMIT_SLACK = 1e-9


@dataclass(frozen=True)
class _Case:
    statics: LoadCase
    deflector: Deflector


class Boom:
    """A boom loaded from URDF: its model and the poses it can be asked for.

    Args:
        boom_model: the loaded model (see :func:`load`).
    """

    def __init__(self, boom_model: BoomModel) -> None:
        self.boom_model = boom_model
        self._cases: dict[tuple[Load, int], _Case] = {}
        self._kernels: dict[tuple, BatchKernel] = {}

    # -- description -----------------------------------------------------------------
    @property
    def model(self) -> pin.Model:
        """The Pinocchio model as built from the URDF."""
        return self.boom_model.model

    @property
    def path(self) -> Path:
        """The URDF file."""
        return self.boom_model.path

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the joints of q, in order."""
        return self.boom_model.joint_names

    @property
    def flex_links(self) -> tuple[FlexLink, ...]:
        """The links that bend."""
        return self.boom_model.flex_links

    @property
    def default_frame(self) -> str:
        """The endpoint frame used when none is named."""
        return self.boom_model.default_frame

    @property
    def lower(self) -> np.ndarray:
        """Lower joint limits in [rad] ([m] for prismatic joints), (nv,)."""
        return self.boom_model.lower

    @property
    def upper(self) -> np.ndarray:
        """Upper joint limits, (nv,)."""
        return self.boom_model.upper

    def link_mass(self, name: str) -> float:
        """URDF mass of link ``name`` in [kg] (0 when it has no inertial)."""
        link = self.boom_model.urdf.link_map[name]
        if link.inertial is None or link.inertial.mass is None:
            return 0.0
        return float(link.inertial.mass)

    @property
    def total_mass(self) -> float:
        """Total URDF mass in [kg]."""
        return float(sum(self.link_mass(n) for n in self.boom_model.link_names))

    # -- evaluation ------------------------------------------------------------------
    def check_q(self, q: object, allow_outside_limits: bool = False) -> np.ndarray:
        """Validate joint values and return them as a float array.

        Args:
            q: one value per joint of :attr:`joint_names`, [rad] or [m].
            allow_outside_limits: accept values outside the joint ranges.

        Raises:
            PoseError: wrong count, NaN or infinite values.
            JointLimitError: a value outside its joint's range.
        """
        try:
            arr = np.asarray(q, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise PoseError(f"joint values must be numbers, got {q!r}") from None
        n = len(self.joint_names)
        if arr.shape != (n,):
            raise PoseError(
                f"expected {n} joint values ({', '.join(self.joint_names)}), got {arr.size}"
            )
        bad = [name for name, v in zip(self.joint_names, arr, strict=True) if not math.isfinite(v)]
        if bad:
            raise PoseError(
                f"joint value of {', '.join(bad)} is not a finite number; give every joint a "
                "finite angle"
            )
        if not allow_outside_limits:
            for name, v, lo, hi in zip(self.joint_names, arr, self.lower, self.upper, strict=True):
                if v < lo - LIMIT_SLACK or v > hi + LIMIT_SLACK:
                    raise JointLimitError(name, float(v), float(lo), float(hi))
        return arr

    def to_pinocchio(self, q: np.ndarray) -> np.ndarray:
        """Pinocchio configuration vector (nq,) of joint values q (nv,)."""
        return pin.integrate(self.model, pin.neutral(self.model), q)

    def case(self, load: Load | None = None, frame: str | None = None) -> _Case:
        """The (cached) load case for ``load`` with the payload hung on ``frame``."""
        load = load or Load()
        frame_id = self.boom_model.frame_id(frame or self.default_frame)
        key = (load, frame_id)
        if key not in self._cases:
            statics = LoadCase(self.boom_model, load, frame_id)
            self._cases[key] = _Case(statics=statics, deflector=Deflector(statics))
        return self._cases[key]

    def pose(
        self,
        q: object,
        load: Load | None = None,
        frame: str | None = None,
        allow_outside_limits: bool = False,
    ) -> PoseState:
        """Rigid statics and deflection at one pose.

        Args:
            q: joint values, one per joint of :attr:`joint_names`, in [rad] ([m] for
                prismatic joints).
            load: the load case; URDF masses and no payload when ``None``.
            frame: the endpoint frame; :attr:`default_frame` when ``None``.
            allow_outside_limits: evaluate poses outside the joint ranges.

        Returns:
            The pose state.
        """
        frame = frame or self.default_frame
        q = self.check_q(q, allow_outside_limits)
        case = self.case(load, frame)
        lc = case.statics
        q_pin = self.to_pinocchio(q)
        statics = solve_statics(lc, q_pin)
        pin.updateFramePlacements(lc.model, lc.data)
        oMi_rigid = np.array([m.homogeneous for m in lc.data.oMi])
        oMf_rigid = np.array([m.homogeneous for m in lc.data.oMf])
        tips = case.deflector.deflect(q_pin, statics)
        oMi_def = np.array([m.homogeneous for m in case.deflector.data.oMi])
        oMf_def = np.array([m.homogeneous for m in case.deflector.data.oMf])
        links = []
        for t, load_k, (u_tip, r_tip) in zip(lc.tables, statics.beam_loads, tips, strict=True):
            link = t.link
            j = link.joint_id
            tip_local = link.axis * load_k.length
            rot = oMi_rigid[j][:3, :3]
            links.append(
                LinkDeflection(
                    name=link.name,
                    joint=link.joint_name,
                    joint_id=j,
                    length=load_k.length,
                    load=load_k,
                    stiffness=t.stiffness,
                    tip_rigid=oMi_rigid[j][:3, :3] @ tip_local + oMi_rigid[j][:3, 3],
                    tip_deflected=oMi_def[j][:3, :3] @ (tip_local + u_tip) + oMi_def[j][:3, 3],
                    elastic_tip_displacement=rot @ u_tip,
                    elastic_tip_rotation=rot @ r_tip,
                    tip_rotation=float(np.dot(r_tip, link.joint_axis)),
                )
            )
        fid = self.boom_model.frame_id(frame)
        return PoseState(
            q=q,
            joint_names=self.joint_names,
            frame=frame,
            load=load or Load(),
            endpoint_rigid=oMf_rigid[fid][:3, 3].copy(),
            endpoint_deflected=oMf_def[fid][:3, 3].copy(),
            gravity_torque=statics.gravity_torque,
            static_torque=statics.static_torque,
            joint_wrench=statics.joint_wrench,
            links=tuple(links),
            oMi_rigid=oMi_rigid,
            oMi_deflected=oMi_def,
            oMf_rigid=oMf_rigid,
            oMf_deflected=oMf_def,
        )

    def deflected_frame(
        self,
        q: np.ndarray,
        load: Load | None = None,
        frame: str | None = None,
        shapes: Sequence[Shape | None] | None = None,
    ) -> pin.SE3:
        """Deflected placement of ``frame`` at joint values ``q`` (no checks, no state).

        The fast path of :meth:`pose` for iterative solvers: afterwards
        ``self.case(load, frame).deflector`` holds the deflected model and its data.
        """
        case = self.case(load, frame)
        q_pin = self.to_pinocchio(q)
        statics = solve_statics(case.statics, q_pin)
        case.deflector.deflect(q_pin, statics, shapes)
        return pin.SE3(case.deflector.data.oMf[case.statics.frame_id])

    def rigid_frame(self, q: np.ndarray, frame: str | None = None) -> pin.SE3:
        """Rigid placement of ``frame`` at joint values ``q``."""
        case = self.case(None, frame)
        model, data = case.statics.model, case.statics.data
        pin.framesForwardKinematics(model, data, self.to_pinocchio(q))
        return pin.SE3(data.oMf[case.statics.frame_id])

    def section_frames(
        self, state: PoseState, link: str, x: object, deflected: bool = True
    ) -> np.ndarray:
        """Placements of the sections of a flexible link at ``state``, in the base frame.

        Args:
            state: a pose state.
            link: the flexible link's name.
            x: positions along the undeformed span in [m], (n,).
            deflected: the bent sections, or the rigid ones.

        Returns:
            (n, 4, 4) placements whose origin is on the centreline and whose axes are
            the section's beam axes (x along the tangent).
        """
        item = state.link(link)
        flex = next(f for f in self.flex_links if f.name == link)
        xs = np.atleast_1d(np.asarray(x, dtype=float))
        out = np.tile(np.eye(4), (xs.size, 1, 1))
        if deflected:
            sections = response(item.stiffness, item.load, xs)
            oMj = state.oMi_deflected[item.joint_id]
            for k in range(xs.size):
                jMs = section_transform(flex, sections, k).homogeneous
                out[k, :3, :3] = jMs[:3, :3] @ flex.jRb
                out[k, :3, 3] = jMs[:3, :3] @ (xs[k] * flex.axis) + jMs[:3, 3]
        else:
            oMj = state.oMi_rigid[item.joint_id]
            out[:, :3, :3] = flex.jRb
            out[:, :3, 3] = xs[:, None] * flex.axis
        return oMj @ out

    def centreline(self, state: PoseState, link: str, x: object) -> tuple[np.ndarray, np.ndarray]:
        """Deflected centreline of a flexible link at ``state``, in the base frame.

        Args:
            state: a pose state.
            link: the flexible link's name.
            x: positions along the undeformed span in [m], (n,).

        Returns:
            Points [m] and unit tangents, both (n, 3).
        """
        frames = self.section_frames(state, link, x)
        return frames[:, :3, 3].copy(), frames[:, :3, 0].copy()

    def kernel(
        self,
        load: Load | None = None,
        frame: str | None = None,
        sensor_fractions: tuple[float, ...] = (),
    ) -> BatchKernel:
        """The (cached) batched kernel of a load case, see :mod:`boomkit.batch`."""
        from boomkit.batch import BatchKernel

        key = (load or Load(), frame, tuple(sensor_fractions))
        if key not in self._kernels:
            self._kernels[key] = BatchKernel(self, load, frame, tuple(sensor_fractions))
        return self._kernels[key]

    def study(
        self,
        q: np.ndarray,
        load: Load | None = None,
        methods: Sequence[str] = ("exact",),
        frame: str | None = None,
    ) -> tuple[BatchState, dict[str, BatchCompensation]]:
        """Many poses at once: deflection and compensation of an (n, nv) array [rad].

        Returns:
            The batched state, and each method's batched compensation.
        """
        kernel = self.kernel(load, frame)
        q = np.atleast_2d(np.asarray(q, dtype=float))
        return kernel.evaluate(q), {m: kernel.compensate(q, m) for m in methods}

    def frame_position(self, state: PoseState, name: str, deflected: bool = True) -> np.ndarray:
        """Position of frame ``name`` in the base frame at ``state`` in [m], (3,)."""
        fid = self.boom_model.frame_id(name)
        return (state.oMf_deflected if deflected else state.oMf_rigid)[fid][:3, 3].copy()

    def __repr__(self) -> str:
        return (
            f"Boom({str(self.path)!r}, joints={list(self.joint_names)}, "
            f"flexible={[f.name for f in self.flex_links]})"
        )


def load(path: str | Path, beams: str | Path | None = None) -> Boom:
    """Load a boom from a URDF file.

    Args:
        path: the URDF file; flexible links carry a ``<beam>`` element.
        beams: optional TOML side file with beam properties keyed by link name.

    Returns:
        The boom.
    """
    return Boom(load_model(path, beams))
