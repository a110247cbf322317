"""The second-order iteration's bookkeeping: a pose's answer is its own, in any batch."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import ROOT

import boomkit


def _fields(state, k):
    """Pose ``k``'s answer: every link's loads and responses, the joint wrenches."""
    out = [state.wrench[k], state.static[k], state.chain[1][k], state.chain[3][k]]
    for ld, r in zip(state.loads, state.responses, strict=True):
        out += [ld.q_root[k], ld.q_tip[k], ld.forces[k], ld.moments[k], ld.positions[k]]
        out += [r.x[k], r.disp[k], r.rot[k]]
    return out


@pytest.mark.parametrize("name", ["boom_24m_3r", "boom_36m_4r", "boom_52m_5rz"])
@pytest.mark.parametrize("n", [3, 12])
def test_each_pose_of_a_batch_is_the_single_pose_bit_for_bit(name, n):
    """Alone or in a batch, the same bits, whichever poses converge first.

    Three poses and their disturbances are mapped in one call, twelve in two; in both
    the poses converge at different iterations (the answer gathered from parts), and
    a pose whose cylinder cannot hold it would be skipped.
    """
    boom = boomkit.load(ROOT / "urdf" / f"{name}.urdf")
    rng = np.random.default_rng(4)
    q = rng.uniform(
        np.maximum(boom.lower, -np.pi), np.minimum(boom.upper, np.pi), (n, boom.lower.size)
    )
    engine = boom.engine(boomkit.Load(line_mass=29.5, payload=300), theory="second-order")
    state = engine.evaluation(q)
    assert len(set(state.iterations.tolist())) > 1
    for k in range(n):
        one = engine.evaluation(q[k : k + 1])
        assert one.iterations[0] == state.iterations[k]
        for a, b in zip(_fields(state, k), _fields(one, 0), strict=True):
            np.testing.assert_array_equal(a, b)
