# Signatures of the C extension boomkit/_targets.c (see its comments for each array).
import numpy as np

DIGEST: str

def frame(oMi: np.ndarray, joint: int, placement: np.ndarray, out: np.ndarray) -> None: ...
def pick(
    bent: np.ndarray,
    frames_d: np.ndarray,
    frames_r: np.ndarray,
    end: int,
    oD: np.ndarray,
    oMi: np.ndarray,
    frames: np.ndarray,
    placements: np.ndarray,
) -> None: ...
def task(
    frames: np.ndarray,
    end: int,
    jac: np.ndarray,
    rows: np.ndarray,
    position: np.ndarray,
    pitch: np.ndarray | None,
    length: float,
    axis: np.ndarray | None,
    up: np.ndarray,
    e: np.ndarray,
    a: np.ndarray,
    endpoint: np.ndarray,
    now: np.ndarray,
    frame: np.ndarray,
    jac_out: np.ndarray,
) -> None: ...
def lm_iteration(
    frames: np.ndarray,
    end: int,
    jac: np.ndarray,
    rows: np.ndarray,
    position: np.ndarray,
    pitch: np.ndarray | None,
    length: float,
    axis: np.ndarray | None,
    up: np.ndarray,
    q: np.ndarray,
    q_prev: np.ndarray,
    q_ref: np.ndarray,
    w: np.ndarray,
    damping: np.ndarray,
    merit: np.ndarray,
    iterations: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    settings: np.ndarray,
    next: np.ndarray,
    e: np.ndarray,
    a: np.ndarray,
    endpoint: np.ndarray,
    now: np.ndarray,
    final: np.ndarray,
    frame: np.ndarray,
    jac_out: np.ndarray,
) -> int: ...
def polish(
    e: np.ndarray,
    a: np.ndarray,
    rows: np.ndarray,
    q: np.ndarray,
    w: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    iterations: np.ndarray,
    length: float,
    settings: np.ndarray,
    near: float,
    next: np.ndarray,
) -> int: ...
def errors(
    e: np.ndarray,
    q: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    length: float,
    settings: np.ndarray,
    position: np.ndarray,
    pitch: np.ndarray,
    met: np.ndarray,
    at_limit: np.ndarray,
) -> None: ...
def lm_step(
    a: np.ndarray,
    e: np.ndarray,
    offset: np.ndarray,
    w: np.ndarray,
    held: np.ndarray,
    damping: np.ndarray,
    eta2: float,
    out: np.ndarray,
) -> None: ...
def task_step(
    a: np.ndarray, e: np.ndarray, w: np.ndarray, held: np.ndarray, out: np.ndarray
) -> None: ...
def held(
    q: np.ndarray,
    dq: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    slack: float,
    out: np.ndarray,
) -> None: ...
