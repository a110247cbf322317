# Signatures of the C extension boomkit/_newton.c (see its comments for each array).
import numpy as np

DIGEST: str
CONDITION: float

def min_norm(
    a: np.ndarray,
    b: np.ndarray,
    tol: np.ndarray,
    x: np.ndarray,
    null: np.ndarray | None,
    full: np.ndarray,
) -> None: ...
def prioritised_step(
    jp: np.ndarray,
    jo: np.ndarray,
    e_p: np.ndarray,
    e_o: np.ndarray,
    rcond: float,
    floor: float,
    max_step: float,
    step: np.ndarray,
) -> None: ...
def bounded_step(
    jac: np.ndarray,
    e_p: np.ndarray,
    e_o: np.ndarray,
    q: np.ndarray,
    free: np.ndarray,
    limited: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    rcond: float,
    floor: float,
    max_step: float,
    out: np.ndarray,
) -> None: ...
def free_directions(jac: np.ndarray, rcond: float, floor: float, out: np.ndarray) -> None: ...
def judge(
    p_t: np.ndarray,
    r_t: np.ndarray,
    p: np.ndarray,
    r: np.ndarray,
    rows: np.ndarray,
    q: np.ndarray,
    free: np.ndarray,
    previous: np.ndarray,
    best_err: np.ndarray,
    best_q: np.ndarray,
    best_p: np.ndarray,
    best_r: np.ndarray,
    tol_p: float,
    tol_o: float,
    e_p: np.ndarray,
    err: np.ndarray,
    e_o: np.ndarray,
    norm_o: np.ndarray,
    done: np.ndarray,
) -> None: ...
