# Signatures of the C extension boomkit/_loads.c (see its comments for each array).
from collections.abc import Sequence

import numpy as np

DIGEST: str

def external(oMi: np.ndarray, index: np.ndarray, values: np.ndarray, fext: np.ndarray) -> None: ...
def loads(
    liMi: np.ndarray,
    oMi: np.ndarray,
    wrench: np.ndarray,
    spans: np.ndarray,
    force: np.ndarray | None,
    direction: np.ndarray | None,
    held: np.ndarray | None,
    index: np.ndarray,
    values: np.ndarray,
    inputs: np.ndarray,
    block: np.ndarray,
) -> None: ...
def responses(
    u: np.ndarray,
    plan: np.ndarray,
    values: np.ndarray,
    disp: np.ndarray,
    rot: np.ndarray,
    x: np.ndarray,
) -> None: ...
def euler(
    ei: np.ndarray,
    critical: float,
    loads: Sequence[tuple[np.ndarray, ...]],
    out: np.ndarray,
) -> None: ...
def euler_block(
    ei: np.ndarray, critical: float, block: np.ndarray, table: np.ndarray, out: np.ndarray
) -> None: ...
def tips(
    responses: Sequence[tuple[np.ndarray, np.ndarray, np.ndarray]],
    sensor_at: np.ndarray,
    axis: np.ndarray,
    tip_disp: np.ndarray,
    tip_rotvec: np.ndarray,
    tip_rotation: np.ndarray,
    sensor_rot: np.ndarray,
) -> None: ...
