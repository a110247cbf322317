# Signatures of the C extension boomkit/_drives.c (see its comments for each array).
from collections.abc import Sequence

import numpy as np

DIGEST: str

_Response = Sequence[np.ndarray]

def cylinders(
    liMi: np.ndarray,
    joints: np.ndarray,
    fixed: np.ndarray,
    direction: np.ndarray,
    length: np.ndarray,
) -> None: ...
def forces(
    wrench: np.ndarray,
    axes: np.ndarray,
    joints: np.ndarray,
    compliant: np.ndarray,
    subspaces: np.ndarray,
    dead: float,
    direction: np.ndarray,
    rod: np.ndarray,
    length: np.ndarray,
    force: np.ndarray,
    lever: np.ndarray,
    held: np.ndarray,
    torque: np.ndarray,
    dead_flags: np.ndarray,
) -> None: ...
def rigid(
    wrench: np.ndarray,
    axes: np.ndarray,
    joints: np.ndarray,
    compliant: np.ndarray,
    subspaces: np.ndarray,
    dead: float,
    liMi: np.ndarray,
    fixed: np.ndarray,
    direction: np.ndarray,
    rod: np.ndarray,
    length: np.ndarray,
    force: np.ndarray,
    lever: np.ndarray,
    held: np.ndarray,
    torque: np.ndarray,
    dead_flags: np.ndarray,
) -> None: ...
def points(
    responses: Sequence[_Response],
    slots: np.ndarray,
    geometry: np.ndarray,
    fixed: np.ndarray,
    rod: np.ndarray,
    base: np.ndarray,
) -> None: ...
def turns(
    responses: Sequence[_Response],
    slots: np.ndarray,
    geometry: np.ndarray,
    fixed: np.ndarray,
    liMi: np.ndarray,
    joints: np.ndarray,
    sections: Sequence[np.ndarray | None],
    axes: np.ndarray,
    force: np.ndarray,
    length: np.ndarray,
    dead: np.ndarray,
    stiffness: np.ndarray,
    torque: np.ndarray,
    k: np.ndarray,
    theta: np.ndarray,
    lost: np.ndarray,
    compliant: np.ndarray,
) -> None: ...
def bent(
    wrench: np.ndarray,
    axes: np.ndarray,
    joints: np.ndarray,
    compliant: np.ndarray,
    subspaces: np.ndarray,
    dead: float,
    responses: Sequence[_Response],
    slots: np.ndarray,
    geometry: np.ndarray,
    fixed: np.ndarray,
    oD: np.ndarray,
    parents: np.ndarray,
    liMi: np.ndarray,
    direction: np.ndarray,
    rod: np.ndarray,
    length: np.ndarray,
    force: np.ndarray,
    lever: np.ndarray,
    held: np.ndarray,
    torque: np.ndarray,
    dead_flags: np.ndarray,
) -> None: ...
def report(
    force: np.ndarray,
    length: np.ndarray,
    dead: np.ndarray,
    stiffness: np.ndarray,
    turn: Sequence[np.ndarray],
    lost: Sequence[np.ndarray | None],
    torque: np.ndarray,
    k: np.ndarray,
    cylinder_column: np.ndarray,
    compliant_column: np.ndarray,
    deflected: np.ndarray,
    stroke: np.ndarray,
    turns: np.ndarray,
    codes: np.ndarray,
) -> None: ...
def unheld(dead: np.ndarray, lost: Sequence[np.ndarray | None], out: np.ndarray) -> None: ...
