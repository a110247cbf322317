"""Assertions shared by several test modules."""

from __future__ import annotations

import numpy as np

import boomkit
from boomkit.beam import root_reaction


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
