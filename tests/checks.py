"""Assertions and test doubles shared by several test modules."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

import boomkit
from boomkit.beam import response, root_reaction


def compose_sums(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """compose44 of boomkit/_kernels.h: placements a b (..., 4, 4), sums left to right."""
    out = np.zeros(np.broadcast_shapes(a.shape, b.shape))
    for r in range(3):
        for c in range(4):
            out[..., r, c] = (a[..., r, 0] * b[..., 0, c] + a[..., r, 1] * b[..., 1, c]) + a[
                ..., r, 2
            ] * b[..., 2, c]
        out[..., r, 3] += a[..., r, 3]
    out[..., 3, 3] = 1.0
    return out


def cross_sums(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """cross3 of boomkit/_kernels.h: a × b of 3-vectors (..., 3), each entry's two products."""
    return np.stack(
        [
            a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
            a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
            a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
        ],
        axis=-1,
    )


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    """``boomkit ARGV`` in this process: its exit status, stdout and stderr."""
    from boomkit.cli import main

    try:
        code = main(list(argv))
    except SystemExit as exc:  # argparse's usage errors
        code = int(exc.code or 0)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


class FillsUp:
    """A text file that takes ``room`` characters, then fails as a full disk does."""

    def __init__(self, path, room: int) -> None:
        self.file = path.open("w")
        self.room = room
        self.name = str(path)

    def write(self, text: str) -> int:
        """Write ``text``, or as much of it as there is room for and fail."""
        if len(text) > self.room:
            self.file.write(text[: self.room])  # half a row reaches the disk
            self.file.flush()
            self.room = 0
            raise OSError(28, "No space left on device")
        self.room -= len(text)
        return self.file.write(text)

    def __getattr__(self, name):
        return getattr(self.file, name)


def assert_beam_loads_balance(
    boom: boomkit.Boom,
    q: np.ndarray,
    load: boomkit.Load | None = None,
    force_tol: dict | None = None,
    moment_tol: dict | None = None,
) -> None:
    """Each flexible link's cantilever loads balance the wrench its joint transmits (RNEA).

    ``force_tol`` and ``moment_tol`` are the ``assert_allclose`` tolerances (atol, rtol).
    """
    state = boom.pose(q, load=load, allow_outside_limits=True)
    for item in state.links:
        force, moment = root_reaction(item.load)
        flex = next(f for f in boom.flex_links if f.name == item.name)
        j = item.joint_id
        np.testing.assert_allclose(
            flex.jRb @ force, state.joint_wrench[j - 1, :3], **(force_tol or {})
        )
        np.testing.assert_allclose(
            flex.jRb @ moment, state.joint_wrench[j - 1, 3:], **(moment_tol or {})
        )


def deflected_model(boom: boomkit.Boom, state: boomkit.PoseState) -> tuple[pin.Model, pin.Data]:
    """Pinocchio's own forward kinematics of the bent boom: an independent composition.

    Every joint and frame riding on a flexible link gets the section transform of the
    point it sits at (from :func:`boomkit.beam.response` of the link's loads) written
    into a copy of the model's placements; Pinocchio then composes the chain. Returns
    the model and its data at ``state.q`` (frames updated).
    """
    engine = boom.engine(state.load, state.frame, "pinocchio")
    base = engine.model
    model = base.copy()
    for item in state.links:
        flex = next(f for f in boom.flex_links if f.name == item.name)
        j = item.joint_id
        children = [c for c in range(1, base.njoints) if base.parents[c] == j]
        oMj = state.oMi_rigid[j]
        for c in children:
            # The child's current origin on the span (a prismatic child moves along it).
            origin = oMj[:3, :3].T @ (state.oMi_rigid[c][:3, 3] - oMj[:3, 3])
            x = min(max(float(origin @ flex.axis), 0.0), item.length)
            model.jointPlacements[c] = _section(flex, item, x) * base.jointPlacements[c]
        for i, frame in enumerate(base.frames):
            if frame.parentJoint == j and frame.type != pin.JOINT:
                x = float(np.asarray(frame.placement.translation) @ flex.axis)
                x = min(max(x, 0.0), item.length)
                model.frames[i].placement = _section(flex, item, x) * base.frames[i].placement
    data = model.createData()
    q_pin = pin.integrate(model, pin.neutral(model), state.q)
    pin.forwardKinematics(model, data, q_pin)
    pin.updateFramePlacements(model, data)
    return model, data


def _section(flex: boomkit.FlexLink, item: boomkit.LinkDeflection, x: float) -> pin.SE3:
    """The rigid motion of the section at x, in the joint frame, with Pinocchio's exp3."""
    sections = response(item.stiffness, item.load, x)
    rot = pin.exp3(flex.jRb @ sections.rotation[0])
    centre = x * flex.axis
    return pin.SE3(rot, centre + flex.jRb @ sections.displacement[0] - rot @ centre)
