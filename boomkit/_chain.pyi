# Signatures of the C extension boomkit/_chain.c (see its comments for each array).
from collections.abc import Sequence

import numpy as np

DIGEST: str

def sections(
    responses: Sequence[Sequence[np.ndarray]],
    link: np.ndarray,
    site: np.ndarray,
    jRb: np.ndarray,
    axis: np.ndarray,
    out: np.ndarray,
) -> None: ...
def chain(
    liMi: np.ndarray,
    oMi: np.ndarray,
    placed: np.ndarray,
    parents: np.ndarray,
    joint_at: np.ndarray,
    turn_of: np.ndarray,
    turns: np.ndarray | Sequence[np.ndarray] | None,
    subspace: np.ndarray,
    frame_joints: np.ndarray,
    frame_placements: np.ndarray,
    frame_at: np.ndarray,
    oD: np.ndarray,
    oMf_r: np.ndarray,
    oMf_d: np.ndarray,
) -> None: ...
def bent(
    liMi: np.ndarray,
    oD: np.ndarray,
    parents: np.ndarray,
    riding: np.ndarray,
    giving: np.ndarray,
    transforms: Sequence[np.ndarray],
    out: np.ndarray,
) -> None: ...
def jacobian(
    p_e: np.ndarray,
    oMi: np.ndarray,
    joints: np.ndarray,
    columns: np.ndarray,
    revolute: np.ndarray,
    axes: np.ndarray,
    out: np.ndarray,
) -> None: ...
def turn_joint(place: np.ndarray, subspace: np.ndarray, turn: np.ndarray) -> None: ...
def link_tips(
    oMi_r: np.ndarray,
    oMi_d: np.ndarray,
    joints: np.ndarray,
    jRb: np.ndarray,
    axes: np.ndarray,
    spans: np.ndarray,
    tip_disp: np.ndarray,
    tip_rotvec: np.ndarray,
    tip_rigid: np.ndarray,
    tip_deflected: np.ndarray,
    elastic_u: np.ndarray,
    elastic_r: np.ndarray,
) -> None: ...
