# Signatures of the C extension boomkit/_second_order.c (see its comments for each array).
import numpy as np

DIGEST: str

def shortening(
    rot: np.ndarray,
    g0: int,
    L: np.ndarray,
    x: np.ndarray,
    fit: np.ndarray,
    wanted: np.ndarray,
    values: np.ndarray,
    weights: np.ndarray,
    out: np.ndarray,
) -> None: ...
def bend(
    rot_d: np.ndarray,
    g0: int | None,
    L: np.ndarray,
    q_root: np.ndarray,
    q_tip: np.ndarray,
    forces: np.ndarray,
    loaded: int,
    ramps: np.ndarray,
    where: np.ndarray,
    stiff: np.ndarray,
    fit: np.ndarray,
    base_disp: np.ndarray,
    base_rot: np.ndarray,
    x: np.ndarray,
    wanted: np.ndarray,
    values: np.ndarray,
    weights: np.ndarray,
    disp: np.ndarray,
    rot: np.ndarray,
) -> None: ...
def displaced(
    disp: np.ndarray,
    g0: int,
    L: np.ndarray,
    q_root: np.ndarray,
    q_tip: np.ndarray,
    ramps: np.ndarray,
    ramp_positions: np.ndarray,
    forces: np.ndarray,
    first: int,
    points: int,
    nodes: np.ndarray,
    weights: np.ndarray,
    jRb: np.ndarray,
    joint: int,
    extra: np.ndarray,
) -> None: ...
def couples(
    rot: np.ndarray,
    g0: int,
    L: np.ndarray,
    length: np.ndarray,
    q_root: np.ndarray,
    q_tip: np.ndarray,
    ramps: np.ndarray,
    ramp_positions: np.ndarray,
    forces: np.ndarray,
    positions: np.ndarray,
    nodes: np.ndarray,
    weights: np.ndarray,
    moments: np.ndarray,
) -> None: ...
def nodes(
    forces: np.ndarray,
    moments: np.ndarray,
    couples: np.ndarray | None,
    positions: np.ndarray,
    L: np.ndarray,
    fractions: np.ndarray,
    out_forces: np.ndarray,
    out_moments: np.ndarray,
    out_positions: np.ndarray,
) -> None: ...
def anderson(
    mapped: np.ndarray,
    residual: np.ndarray,
    d_mapped: np.ndarray,
    d_residual: np.ndarray,
    history: np.ndarray,
    out: np.ndarray,
) -> None: ...
