# Signatures of the C extension boomkit/_kernels.c (see its comments for each array).
import numpy as np

DIGEST: str

def placements(
    q: np.ndarray,
    column: np.ndarray,
    revolute: np.ndarray,
    axis: np.ndarray,
    placement0: np.ndarray,
    parents: np.ndarray,
    liMi: np.ndarray,
    oMi: np.ndarray,
) -> bool: ...
def statics(
    liMi: np.ndarray,
    oMi: np.ndarray,
    gravity: np.ndarray,
    mass: np.ndarray,
    com: np.ndarray,
    subspace: np.ndarray,
    column: np.ndarray,
    parents: np.ndarray,
    fext: np.ndarray | None,
    gravity_torque: np.ndarray,
    static_torque: np.ndarray,
    wrench: np.ndarray,
) -> None: ...
def log3(rot: np.ndarray, out: np.ndarray) -> None: ...
def frame_errors(
    p_t: np.ndarray,
    r_t: np.ndarray,
    p: np.ndarray,
    r: np.ndarray,
    e_p: np.ndarray,
    e_p_norm: np.ndarray,
    e_o: np.ndarray,
    e_o_norm: np.ndarray,
) -> None: ...
def measures(
    endpoint_rigid: np.ndarray,
    endpoint_deflected: np.ndarray,
    tip_rotation_vector: np.ndarray,
    spans: np.ndarray,
    fraction: float,
    rotation_limit: float,
    deviation: np.ndarray,
    largest_rotation: np.ndarray,
    boom_length: np.ndarray,
    implausible: np.ndarray,
) -> None: ...
def exp3(r: np.ndarray, out: np.ndarray) -> None: ...
