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

import numpy as np
import pinocchio as pin

from boomkit.beam import BeamStiffness, CantileverLoad, response_batch
from boomkit.errors import PoseError
from boomkit.kinematics import (
    Kinematics,
    PinocchioKinematics,
    VectorKinematics,
    cross3,
    exp3,
    motion_subspaces,
)
from boomkit.model import BoomModel, Load
from boomkit.statics import LinkLoads, LoadCase, beam_loads, current_spans, external_wrenches

__all__ = [
    "BatchState",
    "Engine",
    "LinkDeflection",
    "PoseState",
    "Shape",
    "section_placements",
]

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
class BatchState:
    """Rigid and deflected results of n poses under one load case.

    Attributes:
        q: joint values [rad] ([m] for prismatic joints), (n, nv).
        endpoint_rigid: rigid endpoint, base frame [m], (n, 3).
        endpoint_deflected: deflected endpoint [m], (n, 3).
        rotation_rigid: rigid endpoint frame orientation, (n, 3, 3).
        rotation_deflected: deflected endpoint frame orientation, (n, 3, 3).
        gravity_torque: g(q), the torques [N·m] (forces [N] for prismatic joints) that
            hold the boom against gravity, (n, nv).
        static_torque: the torques that hold it against gravity and the external loads
            (wind, tip force), (n, nv); equal to ``gravity_torque`` without them.
        joint_wrench: wrench each joint transmits to its subtree, in its own frame,
            (force [N], moment [N·m]), (n, njoints − 1, 6).
        oMi_rigid: rigid joint placements (universe first), (n, njoints, 4, 4).
        oMi_deflected: deflected joint placements, (n, njoints, 4, 4).
        loads: each flexible link's cantilever loads.
        spans: each flexible link's current span [m], (n, nlinks).
        tip_displacement: each flexible link's own cantilever tip displacement in its
            beam frame (axial, luffing, lateral) [m], (n, nlinks, 3).
        tip_rotation_vector: its own tip rotation vector, beam frame [rad], (n, nlinks, 3).
        tip_rotation: its own tip rotation about its joint axis [rad], (n, nlinks).
        sensor_rotation: own section rotation vectors at the requested sensor fractions
            of each span, beam frame [rad], (n, nlinks, k); its z part is the luffing
            slope v′.
        oMf_rigid: rigid placements of every frame, (n, nframes, 4, 4), or ``None``
            when not asked for.
        oMf_deflected: the same, deflected.
    """

    q: np.ndarray
    endpoint_rigid: np.ndarray
    endpoint_deflected: np.ndarray
    rotation_rigid: np.ndarray
    rotation_deflected: np.ndarray
    gravity_torque: np.ndarray
    static_torque: np.ndarray
    joint_wrench: np.ndarray
    oMi_rigid: np.ndarray
    oMi_deflected: np.ndarray
    loads: tuple[LinkLoads, ...]
    spans: np.ndarray
    tip_displacement: np.ndarray
    tip_rotation_vector: np.ndarray
    tip_rotation: np.ndarray
    sensor_rotation: np.ndarray
    oMf_rigid: np.ndarray | None = None
    oMf_deflected: np.ndarray | None = None

    def __post_init__(self) -> None:
        n, nv = np.shape(self.q)
        nl = len(self.loads)
        checks = {
            "endpoint_rigid": (n, 3),
            "endpoint_deflected": (n, 3),
            "rotation_rigid": (n, 3, 3),
            "rotation_deflected": (n, 3, 3),
            "gravity_torque": (n, nv),
            "static_torque": (n, nv),
            "spans": (n, nl),
            "tip_displacement": (n, nl, 3),
            "tip_rotation": (n, nl),
        }
        for name, shape in checks.items():
            if np.shape(getattr(self, name)) != shape:
                raise ValueError(
                    f"BatchState.{name} has shape {np.shape(getattr(self, name))}, expected {shape}"
                )

    @property
    def deviation_vector(self) -> np.ndarray:
        """Deflected − rigid endpoint, base frame [m], (n, 3)."""
        return self.endpoint_deflected - self.endpoint_rigid

    @property
    def deviation(self) -> np.ndarray:
        """|deflected − rigid| endpoint [m], (n,)."""
        return np.linalg.norm(self.endpoint_deflected - self.endpoint_rigid, axis=1)

    @property
    def slopes(self) -> np.ndarray:
        """Own luffing slopes v′ at the sensor fractions [rad], (n, nlinks, k)."""
        return self.sensor_rotation[..., 2]

    def select(self, keep: np.ndarray) -> BatchState:
        """The poses ``keep`` (indices or a mask) of this state."""
        fields = {}
        for name in self.__dataclass_fields__:
            value = getattr(self, name)
            if name == "loads":
                value = tuple(ld.select(keep) for ld in value)
            elif value is not None:
                value = value[keep]
            fields[name] = value
        return BatchState(**fields)


@dataclass(frozen=True)
class LinkDeflection:
    """How one flexible link bends at one pose.

    Attributes:
        name: link name.
        joint: name of the joint carrying the link.
        joint_id: Pinocchio id of that joint.
        length: span length in [m].
        load: the cantilever loads on the link, in its beam frame.
        stiffness: the link's section stiffnesses.
        tip_rigid: tip point of the span in the rigid configuration, base frame [m], (3,).
        tip_deflected: the same point in the deflected configuration [m], (3,).
        elastic_tip_displacement: the link's own cantilever tip displacement (relative
            to the tangent at its joint), in base-frame axes of the rigid link [m], (3,).
        elastic_tip_rotation: the link's own tip rotation vector, base-frame axes [rad], (3,).
        tip_rotation: the link's own tip rotation about its joint axis [rad]; negative
            when the link sags below a joint that luffs up positively.
    """

    name: str
    joint: str
    joint_id: int
    length: float
    load: CantileverLoad
    stiffness: BeamStiffness
    tip_rigid: np.ndarray
    tip_deflected: np.ndarray
    elastic_tip_displacement: np.ndarray
    elastic_tip_rotation: np.ndarray
    tip_rotation: float

    def __post_init__(self) -> None:
        for name in (
            "tip_rigid",
            "tip_deflected",
            "elastic_tip_displacement",
            "elastic_tip_rotation",
        ):
            if np.shape(getattr(self, name)) != (3,):
                raise ValueError(f"LinkDeflection.{name} must have shape (3,)")

    @property
    def tip_deflection(self) -> np.ndarray:
        """Tip displacement from its rigid position, base frame, in [m], (3,)."""
        return self.tip_deflected - self.tip_rigid

    def to_dict(self) -> dict[str, object]:
        """The JSON form, SI units."""
        return {
            "name": self.name,
            "joint": self.joint,
            "length": self.length,
            "tip_deflection": self.tip_deflection.tolist(),
            "tip_rotation": self.tip_rotation,
            "elastic_tip_displacement": self.elastic_tip_displacement.tolist(),
        }


@dataclass(frozen=True)
class PoseState:
    """Rigid and deflected state of a boom at one pose and load case.

    Attributes:
        q: joint values, one per joint of ``joint_names``, in [rad] ([m] for prismatic).
        joint_names: names of the joints of q.
        frame: the endpoint frame.
        load: the load case.
        endpoint_rigid: endpoint position, rigid kinematics, base frame [m], (3,).
        endpoint_deflected: endpoint position with every link bent, base frame [m], (3,).
        gravity_torque: g(q) [N·m], (nv,).
        static_torque: holding torques against gravity and the external loads (wind,
            tip force) [N·m], (nv,); equal to ``gravity_torque`` without them.
        joint_wrench: wrench through each joint in its own frame, (force [N],
            moment [N·m]), (nv, 6).
        links: the flexible links' deflections.
        oMi_rigid: placement of every Pinocchio joint (universe first), (njoints, 4, 4).
        oMi_deflected: the same in the deflected configuration.
        oMf_rigid: placement of every Pinocchio frame, (nframes, 4, 4).
        oMf_deflected: the same in the deflected configuration.
    """

    q: np.ndarray
    joint_names: tuple[str, ...]
    frame: str
    load: Load
    endpoint_rigid: np.ndarray
    endpoint_deflected: np.ndarray
    gravity_torque: np.ndarray
    static_torque: np.ndarray
    joint_wrench: np.ndarray
    links: tuple[LinkDeflection, ...]
    oMi_rigid: np.ndarray
    oMi_deflected: np.ndarray
    oMf_rigid: np.ndarray
    oMf_deflected: np.ndarray

    def __post_init__(self) -> None:
        n = len(self.joint_names)
        checks = {
            "q": (n,),
            "endpoint_rigid": (3,),
            "endpoint_deflected": (3,),
            "gravity_torque": (n,),
            "static_torque": (n,),
            "joint_wrench": (n, 6),
            "oMi_rigid": (n + 1, 4, 4),
            "oMi_deflected": (n + 1, 4, 4),
            "oMf_deflected": np.shape(self.oMf_rigid),
        }
        for name, shape in checks.items():
            if np.shape(getattr(self, name)) != shape:
                raise ValueError(
                    f"PoseState.{name} has shape {np.shape(getattr(self, name))}, expected {shape}"
                )

    @property
    def deviation_vector(self) -> np.ndarray:
        """Endpoint displacement, deflected − rigid, base frame, in [m], (3,)."""
        return self.endpoint_deflected - self.endpoint_rigid

    @property
    def deviation(self) -> float:
        """Endpoint deviation |deflected − rigid| in [m]."""
        return float(np.linalg.norm(self.deviation_vector))

    def link(self, name: str) -> LinkDeflection:
        """The deflection of the flexible link ``name``."""
        for item in self.links:
            if item.name == name:
                return item
        raise KeyError(f"no flexible link '{name}'; flexible links: {[x.name for x in self.links]}")

    def to_dict(self) -> dict[str, object]:
        """The JSON form, SI units (m, rad, N·m)."""
        return {
            "q": self.q.tolist(),
            "joints": list(self.joint_names),
            "frame": self.frame,
            "load": {
                "density": self.load.density,
                "payload": self.load.payload,
                "line_mass": self.load.line_mass,
                "wind_pressure": self.load.wind_pressure,
                "wind_direction": list(self.load.wind_direction),
                "tip_force": list(self.load.tip_force),
            },
            "endpoint": {
                "rigid": self.endpoint_rigid.tolist(),
                "deflected": self.endpoint_deflected.tolist(),
            },
            "deviation": self.deviation,
            "deviation_vector": self.deviation_vector.tolist(),
            "gravity_torque": self.gravity_torque.tolist(),
            "static_torque": self.static_torque.tolist(),
            "links": [link.to_dict() for link in self.links],
        }


@dataclass(frozen=True)
class _Sites:
    """Where a flexible link's response is needed: child joints, riding frames."""

    child_joints: tuple[int, ...]
    frames: tuple[int, ...]
    frame_x: np.ndarray


class Engine:
    """The physics of one boom under one load case, for n poses at once.

    Args:
        boom: the loaded boom model.
        load: the load case.
        frame_id: Pinocchio id of the endpoint frame (the payload and tip force act there).
        backend: ``vector`` (numpy across poses) or ``pinocchio`` (pose by pose, the
            reference).
    """

    def __init__(self, boom: BoomModel, load: Load, frame_id: int, backend: str = "vector") -> None:
        self.boom = boom
        self.load = load
        self.case = LoadCase(boom, load, frame_id)
        model = self.case.model
        self.model = model
        if backend == "vector":
            self.kinematics: Kinematics = VectorKinematics(model)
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
        # in the loads.
        self._fixed = {k: tab.positions for k, tab in self.case.tabulated.items()}
        self._influence: dict[tuple[int, tuple[float, ...]], np.ndarray] = {}
        self._section_x: dict[tuple[int, tuple[float, ...]], np.ndarray] = {}

    def _sections(self, k: int, fractions: tuple[float, ...]) -> np.ndarray:
        """Section positions of a fixed-geometry link: children, frames, sensors, tip."""
        key = (k, fractions)
        if key not in self._section_x:
            self._section_x[key] = self._positions(k, fractions)
        return self._section_x[key]

    def _positions(self, k: int, fractions: tuple[float, ...]) -> np.ndarray:
        t, site = self.tables[k], self.sites[k]
        L = t.link.length
        x = [
            float(self.model.jointPlacements[c].translation @ t.link.axis)
            for c in site.child_joints
        ]
        x += list(site.frame_x) + [f * L for f in fractions] + [L]
        return np.clip(np.array(x), 0.0, L)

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

    def _respond(
        self, k: int, loads: LinkLoads, x: np.ndarray | None, fractions: tuple[float, ...]
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """Responses through the influence matrix, or ``None`` where it does not apply."""
        if k not in self._fixed or x is not None:
            return None
        n = loads.length.shape[0]
        u = np.concatenate(
            [loads.q_root, loads.q_tip, loads.forces.reshape(n, -1), loads.moments.reshape(n, -1)],
            axis=1,
        )
        out = u @ self.influence(k, fractions)
        half = out.shape[1] // 2
        return out[:, :half].reshape(n, -1, 3), out[:, half:].reshape(n, -1, 3)

    @property
    def tables(self):
        """The load case's per-link tables."""
        return self.case.tables

    def evaluate(
        self,
        q: np.ndarray,
        sensor_fractions: Sequence[float] = (),
        shapes: Sequence[Shape | None] | None = None,
        all_frames: bool = False,
    ) -> BatchState:
        """Rigid and deflected results at joint values ``q`` (n, nv).

        The shape and finiteness of ``q`` are checked (:class:`~boomkit.PoseError`); the
        joint ranges are the caller's to check (:meth:`boomkit.Boom.check_poses`).

        Args:
            q: joint values [rad] or [m], (n, nv).
            sensor_fractions: fractions of each span where the own section rotation is
                also wanted (simulated inclinometers).
            shapes: optional per-link replacements of the beam model (for instance the
                shapes estimated from inclinometers); ``None`` entries use the beam model.
            all_frames: also compose the placements of every frame.
        """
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
        loads = beam_loads(case, liMi, oMi, wrench, spans)
        key = tuple(float(f) for f in sensor_fractions)
        fractions = np.asarray(key)
        nl, ns = len(self.tables), fractions.size
        tip_disp = np.zeros((n, nl, 3))
        tip_rotvec = np.zeros((n, nl, 3))
        sensor_rot = np.zeros((n, nl, ns, 3))
        # Section transforms only where something rides: the child joints, and the
        # frames that are asked for; all links' at once.
        ride_x: list[np.ndarray] = []
        ride_u: list[np.ndarray] = []
        ride_r: list[np.ndarray] = []
        ride_key: list[tuple[int, int]] = []
        for k, (t, site, ld) in enumerate(zip(self.tables, self.sites, loads, strict=True)):
            link = t.link
            L = spans[:, k]
            shape = None if shapes is None else shapes[k]
            fast = None if shape is not None else self._respond(k, ld, None, key)
            if fast is not None:
                disp, rot = fast
                x = self._sections(k, key)[None].repeat(n, 0)
            else:
                # Sections: the child joints' current origins (telescopic ones move), the
                # frames riding on the link, the sensors, and the tip, last.
                columns = [liMi[:, c, :3, 3] @ link.axis for c in site.child_joints]
                columns += [np.full(n, x) for x in site.frame_x]
                columns += [f * L for f in fractions]
                columns.append(L)
                x = np.clip(np.stack(columns, axis=1), 0.0, L[:, None])
            if fast is not None:
                pass
            elif shape is None:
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
            else:
                disp, rot = shape(x)
            nc = len(site.child_joints)
            nsite = nc + len(site.frames)
            wanted = list(range(nc)) + [
                nc + i for i, f in enumerate(site.frames) if all_frames or f == self.frame_id
            ]
            if wanted:
                jRb = link.jRb
                m = len(wanted)
                ride_x.append(x[:, wanted])
                ride_u.append((disp[:, wanted].reshape(-1, 3) @ jRb.T).reshape(n, m, 3))
                ride_r.append((rot[:, wanted].reshape(-1, 3) @ jRb.T).reshape(n, m, 3))
                ride_key.extend((k, w) for w in wanted)
            sensor_rot[:, k] = rot[:, nsite : nsite + ns]
            tip_disp[:, k] = disp[:, -1]
            tip_rotvec[:, k] = rot[:, -1]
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
        transforms: dict[tuple[int, int], np.ndarray] = {
            key_: placed[:, i] for i, key_ in enumerate(ride_key)
        }
        oD = np.empty_like(oMi)
        oD[:, 0] = np.eye(4)
        for i in range(1, self.nj):
            parent = self.parents[i]
            at = self._joint_site.get(i)
            if at is None:
                oD[:, i] = oD[:, parent] @ liMi[:, i]
            else:
                oD[:, i] = oD[:, parent] @ transforms[at] @ liMi[:, i]
        if all_frames:
            frames = np.arange(len(self.frame_joints))
            on = np.tile(np.eye(4), (n, frames.size, 1, 1))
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
            loads=loads,
            spans=spans,
            tip_displacement=tip_disp,
            tip_rotation_vector=tip_rotvec,
            tip_rotation=tip_rotation,
            sensor_rotation=sensor_rot,
            oMf_rigid=oMf_r if all_frames else None,
            oMf_deflected=oMf_d if all_frames else None,
        )

    def jacobian(self, state: BatchState) -> np.ndarray:
        """Endpoint frame Jacobian of the deflected chain, section transforms held fixed.

        Linear then angular rows, base-frame axes, (n, 6, nv).

        For 1-DoF joints this is Pinocchio's LOCAL_WORLD_ALIGNED frame Jacobian of the
        deflected model; the tests compare the two.
        """
        n = state.q.shape[0]
        jac = np.zeros((n, 6, self.nv))
        p_e = state.endpoint_deflected
        for i in range(1, self.nj):
            col = self.column[i]
            rot = state.oMi_deflected[:, i, :3, :3]
            if self.revolute[i]:
                axis = rot @ self.subspace[i, 3:]
                jac[:, :3, col] = cross3(axis, p_e - state.oMi_deflected[:, i, :3, 3])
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
        )
