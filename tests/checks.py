"""Assertions shared by several test modules."""

from __future__ import annotations

import numpy as np

import boomkit
from boomkit.beam import root_reaction
from boomkit.statics import solve_statics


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
    case = boom.case(load).statics
    result = solve_statics(case, boom.to_pinocchio(q))
    for table, beam_load in zip(case.tables, result.beam_loads, strict=True):
        force, moment = root_reaction(beam_load)
        j = table.link.joint_id
        np.testing.assert_allclose(
            table.link.jRb @ force, result.joint_wrench[j - 1, :3], **(force_tol or {})
        )
        np.testing.assert_allclose(
            table.link.jRb @ moment, result.joint_wrench[j - 1, 3:], **(moment_tol or {})
        )
