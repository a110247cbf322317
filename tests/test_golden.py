"""Study rows are byte-identical to those written before the open-model refactor.

The files in ``tests/data/golden`` were written by ``boomkit study`` at commit e3765bb
(before load terms and the one study pipeline); ``cases.txt`` holds each file's
arguments. A change that moves a digit of any row fails here.

Studies whose load cases have wind or a tip force now also carry those terms' columns
(before, the file could not say what load it was taken under): there, the columns
added must be load columns, and with them left out the file is the golden one, byte
for byte. Every other study is byte-identical as it is.

Deliberate changes since:

* ``LINK_w_m`` of a link folded back beyond the vertical changed sign (issue 21: sag
  positive whichever way the link points); only those cells of the files were flipped.
* The exact compensation of a pose that meets a joint limit: the joint the Newton step
  meets its limit first stops, and the others' step is solved again (it had been taken
  as if that joint moved on). 1 row of ``sensors_36m`` and 14 of ``wind_52m`` changed,
  all of them clamped poses: the commands (``exact_dq*``), fewer iterations, a residual
  that was 1.35 mm now 0, the others within the 1e-7 m tolerance as before.
* ``second_24m`` (second order), issue 19: the beam-column moment integrated exactly
  along each span (it had been point couples at 8 Gauss nodes) and the iteration
  Anderson-accelerated, each pose until it has converged. The deflected endpoint moved by
  at most 1.09e-7 m (8.1e-7 of the deviation), the commands ``exact_dq*`` by at most
  2.4e-7 rad, the static torques by at most 1.2e-3 N·m; against the corotational
  OpenSees FE (32 and 64 elements per link, Richardson-extrapolated) the new deviation
  vector is the closer in 59 of the 60 rows (the other moved by 1.6e-9 m, within the
  tolerance), both 4.8e-5 of the deviation from it at the median (what is left is beyond
  second order). ``second_order_iterations`` fell from 3.42 to 3.00 on average; the
  compensation's leftover ``exact_residual_m`` (1e-10 to 1e-8 m) moves in its last digits
  (by 5e-15 m at most) with the order of the floating-point sums.
* The bundled 36 m and 52 m booms became tapered, cylinder-driven and compliant
  (issue 19): ``sensors_36m`` and ``wind_52m`` are now studies of the booms as bundled
  before (``tests/data/legacy/``, uniform and moment-driven), their files unchanged;
  ``drives_36m`` and ``second_52m`` were written by this commit's ``boomkit study`` of the
  booms bundled now, the first references of tapered sections, cylinders and compliant
  joints (their physics is judged against OpenSees in ``test_drives``,
  ``test_tapered_fe`` and ``test_bundled_fe``; these files only hold it still).
* ``second_52m`` (second order on the tapered 52 m boom), issue 19: the beam-column
  moment of tapered links and ramp loads integrated exactly too (it had been couples at
  the 8 Gauss nodes there). The deflected endpoint moved by at most 2.2e-7 m (4.2e-7 of
  the deviation), ``LINK_w_m`` by 3.3e-7 m, ``exact_dq*`` by 3.2e-9 rad, the static
  torques by 3e-3 N·m, utilisations by 5e-10; iterations unchanged. Against the
  corotational OpenSees FE (slew 0; 96 and 192 elements per link, Richardson-extrapolated,
  converged to 1e-9 m) on the 12 rows of largest deviation both are 2e-7 to 8e-7 m off
  (what is left is beyond the beam-column integration); the new rows are the closer in 7
  of the 12 and in each of the 3 that moved by more than 1e-7 m (the others moved by
  7e-9 to 5e-8 m, below what that residual resolves). The decisive check is the tapered
  column of ``test_second_order`` (1–10 % off before, 3e-5 now).
* ``second_24m`` and ``second_52m``, issue 20: a pose has converged when the error left
  (about ρ/(1 − ρ) times its last move, and at least a tenth of it) is below the
  tolerance, not its move (a boom far from buckling stops an iteration earlier), and the
  beam-column response of a uniform link sums its terms in another order.
  ``second_order_iterations`` fell from 3.00 to 2.95 and from 3.40 to 2.90 on average
  (3 and 20 rows); the deflected endpoint moved by at most 4.3e-9 m (2.5e-7 of the
  deviation) and 1.5e-8 m (3.9e-7), ``LINK_w_m`` by 3.3e-9 and 1.5e-9 m, ``exact_dq*``
  by 4.2e-10 and 4.4e-10 rad, the static torques by 5.3e-3 and 6.1e-2 N·m, utilisations
  by 4.2e-9, ``exact_residual_m`` by 1.1e-14 and 6.6e-13 m. Against the fixed point
  converged to 1e-13 m the endpoints that moved (3 and 16 rows) are 4.1e-9 m and 1.4e-8 m
  off (6.7e-10 and 9.5e-9 m before; the files' ten digits resolve 1e-9 to 1e-8 m); against
  the corotational OpenSees FE (slew 0, 32/64 and 96/192 elements per link, Richardson-
  extrapolated) they are as close as before, 1.4e-6 and 1.2e-7 m at the median (the moves
  are below what is left beyond second order).
* Every file with exact compensation, issue 20: the Newton step's 3 × 3 min-norm solve in
  closed form (adjugate over determinant) where the Gram matrix is well-conditioned,
  ``eigh``/SVD elsewhere (``boomkit/min_norm.py``). The commands move by at most 1e-14
  rad, which flips the tenth digit of 5 cells of ``exact_dq*`` (3 in ``paper_24m``, 2 in
  ``wind_52m``, by one unit: at most 1e-11 rad); the leftover ``exact_residual_m``
  (1e-10 to 1e-8 m, rounding noise of the solve) moves in its last digits in 385 cells,
  by at most 2.9e-14 m. Iterations, clamped joints and unmet flags are unchanged; no
  other column moves.
* Every file, issue 20: the engine's stages compiled (``boomkit/_*.c``: the rigid
  kinematics and statics, the loads and responses, the drives, the chain, the Newton
  steps, second order's sums), each sum in its own written order; the min-norm solves
  off the closed form by a Jacobi SVD instead of eigh. What moved is in the tenth digit
  by one unit, where a value sat on a rounding boundary: ``exact_dq*`` in 9 cells (at
  most 1e-13 rad), ``exact_residual_m`` (1e-10 to 1e-8 m, the solve's rounding noise) in
  1,442 cells by at most 3.8e-14 m (one 1e-12 m leftover became 0), ``static_tau0_Nm`` of
  ``second_52m`` in 39 cells (a slew torque of zero: ±1e-10 N·m of rounding beside torques
  of 1e6 N·m), and in ``sensors_36m`` 2 cells of ``*_fit_dtheta_rad`` (at most 1e-13 rad)
  and 5 of ``*_fit_error`` (the fit's relative error (model − fit)/model, whose
  cancellation makes a 1e-16 change of the fit a 1e-10 one: at most 1e-10). Iterations,
  clamped joints, refusals and every deflection, endpoint, torque and utilisation column
  are unchanged.
"""

from __future__ import annotations

import shlex
from pathlib import Path

import pytest

from boomkit.cli import main
from boomkit.loads import column_kind

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "data" / "golden"
CASES = [
    line.split("|", 1) for line in (GOLDEN / "cases.txt").read_text().splitlines() if line.strip()
]


@pytest.mark.parametrize(("name", "args"), CASES, ids=[c[0] for c in CASES])
def test_study_rows_match_the_golden_file(
    name: str, args: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Today's options give the very bytes written before the refactor."""
    monkeypatch.chdir(ROOT)
    out = tmp_path / f"{name}.csv"
    assert main(["study", *shlex.split(args), "-o", str(out)]) == 0
    expected = (GOLDEN / f"{name}.csv").read_bytes()
    got = out.read_bytes()
    old = expected.split(b"\n", 1)[0].decode().split(",")
    new = got.split(b"\n", 1)[0].decode().split(",")
    added = [c for c in new if c not in old]
    assert [c for c in new if c in old] == old, f"{name}: the golden columns moved"
    assert all(column_kind(c) is not None for c in added), f"{name}: {added} are no load columns"
    if added:
        keep = [new.index(c) for c in old]
        got = b"".join(
            (",".join(line.split(",")[k] for k in keep) + "\n").encode()
            for line in got.decode().splitlines()
        )
        assert name == "wind_52m"  # the one golden study with wind and a tip force
    if got != expected:
        want_lines, got_lines = expected.splitlines(), got.splitlines()
        first = next(
            (i for i, (a, b) in enumerate(zip(want_lines, got_lines, strict=False)) if a != b),
            min(len(want_lines), len(got_lines)),
        )
        pytest.fail(
            f"{name}: {len(got_lines)} lines against {len(want_lines)}; first difference at "
            f"line {first + 1}"
        )
