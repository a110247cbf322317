"""Stiffness calibration: the luffing EI of every flexible link from measured deviations.

The endpoint deviation is linear in the links' luffing compliances cᵢ = 1/EIᵢ to first
order: d(q) = d₀(q) + Σᵢ cᵢ Bᵢ(q), where d₀ is the deviation with every link rigid in
luffing (lateral bending and axial stretch kept as the starting model has them) and
Bᵢ the deviation per unit compliance of link i alone. A handful of measured poses gives
an overdetermined linear system; non-negative least squares solves it (a link whose
best compliance is zero is rigid). The small geometric non-linearity of the deflected
chain (second order in the rotations) is then removed by a few fixed-point passes
that re-evaluate the full model at the fitted stiffnesses.
"""

from __future__ import annotations

import csv
import io
import math
import re
from dataclasses import dataclass, replace
from pathlib import Path
from xml.parsers import expat

import numpy as np

from boomkit.boom import Boom, load
from boomkit.errors import BoomkitError, JointLimitError, MeasurementError
from boomkit.files import read_text, write_atomically
from boomkit.model import Load
from boomkit.numbers import decimal
from boomkit.states import DEFAULT_THEORY, IMPLAUSIBLE_FRACTION

__all__ = ["Calibration", "MeasurementError", "Measurements", "calibrate", "read_measurements"]

#: Above this condition number of the (column-scaled) system, a warning is given.
MAX_CONDITION = 1e4
#: Scale of the compliance probe used to build the linear basis (stays in the linear regime).
PROBE = 1e-3


@dataclass(frozen=True)
class Measurements:
    """Measured endpoint deviations.

    Attributes:
        q: joint values of each measured pose [rad], (m, nv).
        deviation: measured endpoint deviation, deflected − rigid, base frame [m], (m, 3).
    """

    q: np.ndarray
    deviation: np.ndarray

    def __post_init__(self) -> None:
        m = np.shape(self.q)[0]
        if np.ndim(self.q) != 2 or np.shape(self.deviation) != (m, 3):
            raise ValueError(
                f"Measurements: q {np.shape(self.q)} and deviation {np.shape(self.deviation)} "
                "must be (m, nv) and (m, 3)"
            )


def read_measurements(
    path: str | Path, boom: Boom, allow_outside_limits: bool = False
) -> Measurements:
    """Read a measurement CSV: joint columns in degrees, then ``dx, dy, dz`` in metres.

    Joint columns are named by the boom's joint names or ``q0 … qN`` in order.

    Raises:
        MeasurementError: missing file, missing columns, non-numeric cells, wrong
            number of joints, a pose outside the joint ranges; with row and column.
    """
    path = Path(path)
    names = list(boom.joint_names)
    numbered = [f"q{k}" for k in range(len(names))]
    try:
        text = read_text(path, "the measurement CSV")
    except BoomkitError as exc:
        raise MeasurementError(str(path), str(exc).split(": ", 1)[-1]) from None
    rows = list(csv.reader(io.StringIO(text, newline="")))
    rows = [r for r in rows if any(cell.strip() for cell in r)]
    if not rows:
        raise MeasurementError(str(path), "empty file; expected a header and one row per pose")
    header = [h.strip() for h in rows[0]]
    repeated = sorted({h for h in header if header.count(h) > 1})
    if repeated:
        raise MeasurementError(
            str(path), f"column(s) {', '.join(repeated)} appear more than once; keep one of each"
        )
    expected = f"{', '.join(names)} (or {', '.join(numbered)}) and dx, dy, dz"
    joint_cols = [h for h in header if h not in ("dx", "dy", "dz")]
    if set(joint_cols) <= set(names) or set(joint_cols) <= set(numbered):
        pass
    else:
        unknown = [h for h in joint_cols if h not in names and h not in numbered]
        raise MeasurementError(
            str(path), f"unknown column(s) {', '.join(unknown)}; expected {expected}"
        )
    order = names if set(joint_cols) <= set(names) and joint_cols else numbered
    missing = [h for h in [*order, "dx", "dy", "dz"] if h not in header]
    if missing:
        if all(m in order for m in missing) and len(joint_cols) != len(names):
            raise MeasurementError(
                str(path),
                f"{len(joint_cols)} joint column(s), but the boom has {len(names)} joints "
                f"({', '.join(names)})",
            )
        raise MeasurementError(
            str(path), f"missing column(s) {', '.join(missing)}; expected {expected}"
        )
    index = {h: k for k, h in enumerate(header)}
    q_rows, d_rows = [], []
    for line, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise MeasurementError(
                str(path), f"row {line} has {len(row)} cells, the header has {len(header)}"
            )
        values = {}
        for col in [*order, "dx", "dy", "dz"]:
            cell = row[index[col]].strip()
            try:
                value = decimal(cell)
            except ValueError:
                value = math.nan
            if not math.isfinite(value):
                raise MeasurementError(
                    str(path), f"row {line}, column '{col}': '{cell}' is not a finite number"
                )
            values[col] = value
        q = np.radians([values[c] for c in order])
        try:
            boom.check_q(q, allow_outside_limits)
        except JointLimitError as exc:
            raise MeasurementError(str(path), f"row {line}: {exc}") from None
        deviation = math.sqrt(values["dx"] ** 2 + values["dy"] ** 2 + values["dz"] ** 2)
        length = sum(f.length for f in boom.flex_links)
        if length and deviation > IMPLAUSIBLE_FRACTION * length:
            raise MeasurementError(
                str(path),
                f"row {line}: a deviation of {deviation:g} m is {100 * deviation / length:.3g} % "
                f"of the boom's {length:.4g} m: millimetres where metres are meant?",
            )
        q_rows.append(q)
        d_rows.append([values["dx"], values["dy"], values["dz"]])
    if not q_rows:
        raise MeasurementError(str(path), "no measurement rows after the header")
    return Measurements(q=np.array(q_rows), deviation=np.array(d_rows))


@dataclass(frozen=True)
class Calibration:
    """Result of a stiffness calibration.

    Attributes:
        links: names of the flexible links.
        ei_start: their luffing EI in the starting model [N·m²].
        ei_fit: fitted luffing EI [N·m²]; ``inf`` for a link found rigid.
        ei_relative_std: one-sigma relative uncertainty of each fitted EI from the
            residual scatter (``nan`` when undetermined).
        residuals: measured − modelled deviation at each pose [m], (m, 3).
        condition: condition number of the column-scaled linear system.
        warnings: what the poses leave undetermined, and links found rigid.
        undetermined: the links whose stiffness the poses do not determine.
    """

    links: tuple[str, ...]
    ei_start: np.ndarray
    ei_fit: np.ndarray
    ei_relative_std: np.ndarray
    residuals: np.ndarray
    condition: float
    warnings: tuple[str, ...]
    undetermined: tuple[str, ...] = ()

    @property
    def rms(self) -> float:
        """RMS of the residual vectors' lengths [m]."""
        return float(np.sqrt(np.mean(np.sum(self.residuals**2, axis=1))))


def with_luffing_stiffness(boom: Boom, ei: np.ndarray) -> Boom:
    """A copy of ``boom`` whose flexible links have luffing stiffness ``ei`` [N·m²]."""
    flex = tuple(
        replace(f, spec=replace(f.spec, EI=float(e)))
        for f, e in zip(boom.flex_links, ei, strict=True)
    )
    return Boom(replace(boom.boom_model, flex_links=flex))


def _deviations(boom: Boom, q: np.ndarray, load: Load | None, theory: str) -> np.ndarray:
    return boom.engine(load, theory=theory).evaluate(q).deviation_vector


def calibrate(
    boom: Boom,
    measurements: Measurements,
    load: Load | None = None,
    passes: int = 6,
    theory: str = DEFAULT_THEORY,
) -> Calibration:
    """Fit every flexible link's luffing EI to measured endpoint deviations.

    Args:
        boom: the starting model (its EI values set the probe scale; lateral and axial
            stiffnesses are kept).
        measurements: measured poses and deviations.
        load: the load case the measurements were taken under.
        passes: fixed-point passes against the full (non-linear) model.
        theory: ``linear`` or ``second-order``: the model the deviations are fitted with.

    Returns:
        The calibration.
    """
    from scipy.optimize import nnls  # only calibration needs SciPy: keep it off `pose`

    names = tuple(f.name for f in boom.flex_links)
    if not names:
        raise BoomkitError("the boom has no flexible link to calibrate; add <beam> elements")
    ei0 = np.array([f.spec.EI for f in boom.flex_links])
    n = len(names)
    q, d = measurements.q, measurements.deviation
    base = _deviations(with_luffing_stiffness(boom, np.full(n, math.inf)), q, load, theory)
    basis = np.empty((q.shape[0] * 3, n))
    for i in range(n):
        ei = np.full(n, math.inf)
        ei[i] = ei0[i] / PROBE
        probe = _deviations(with_luffing_stiffness(boom, ei), q, load, theory)
        basis[:, i] = ((probe - base) / (PROBE / ei0[i])).reshape(-1)
    scale = np.linalg.norm(basis, axis=0)
    scale[scale == 0] = 1.0
    scaled = basis / scale
    singular = np.linalg.svd(scaled, compute_uv=False)
    condition = float(singular[0] / singular[-1]) if singular[-1] > 0 else math.inf
    target = (d - base).reshape(-1)
    c, _ = nnls(basis, target)
    nonlinear = np.zeros_like(target)
    for _ in range(passes):
        ei_fit = np.where(c > 0, 1.0 / np.where(c > 0, c, 1.0), math.inf)
        model = _deviations(with_luffing_stiffness(boom, ei_fit), q, load, theory).reshape(-1)
        nonlinear = model - base.reshape(-1) - basis @ c
        c_new, _ = nnls(basis, target - nonlinear)
        done = np.allclose(c_new, c, rtol=1e-10, atol=0)
        c = c_new
        if done:
            break
    ei_fit = np.where(c > 0, 1.0 / np.where(c > 0, c, 1.0), math.inf)
    model = _deviations(with_luffing_stiffness(boom, ei_fit), q, load, theory)
    residuals = d - model
    dof = target.size - n
    warnings = []
    rel_std = np.full(n, math.nan)
    weak: list[str] = []
    if condition > MAX_CONDITION or dof <= 0:
        _, _, vt = np.linalg.svd(scaled)
        weak = sorted({names[k] for k in np.flatnonzero(np.abs(vt[-1]) > 0.3)})
        warnings.append(
            f"the {q.shape[0]} measured pose(s) do not determine the stiffness of "
            f"{', '.join(weak)} (condition number {condition:.3g}); measure more poses "
            "that bend the links differently (links extended, folded, at several θ1)"
        )
    if dof > 0 and math.isfinite(condition):
        sigma2 = float(residuals.reshape(-1) @ residuals.reshape(-1)) / dof
        cov = sigma2 * np.linalg.pinv(basis.T @ basis)
        with np.errstate(divide="ignore", invalid="ignore"):
            rel_std = np.sqrt(np.clip(np.diag(cov), 0, None)) / c
    for name, ck in zip(names, c, strict=True):
        if ck == 0:
            warnings.append(f"link '{name}' fits best as rigid in luffing (EI = inf)")
    # An undetermined stiffness has no uncertainty to give, least of all zero.
    known = np.array([name not in weak for name in names]) & (c > 0)
    return Calibration(
        links=names,
        ei_start=ei0,
        ei_fit=ei_fit,
        ei_relative_std=np.where(known, rel_std, math.nan),
        residuals=residuals,
        condition=condition,
        warnings=tuple(warnings),
        undetermined=tuple(weak),
    )


def _format_ei(value: float) -> str:
    return "inf" if math.isinf(value) else f"{value:.6g}"


def _element_offsets(data: bytes) -> tuple[dict[str, int], dict[str, int]]:
    """Byte offsets of each real ``<link>``'s ``<beam>`` start tag and ``</link>`` end tag.

    expat reports elements only, never what a comment holds, so a commented-out copy of
    a link cannot be mistaken for the link.
    """
    parser = expat.ParserCreate()
    beams: dict[str, int] = {}
    ends: dict[str, int] = {}
    stack: list[str] = []

    def start(tag: str, attrs: dict[str, str]) -> None:
        if tag == "link":
            stack.append(attrs.get("name", ""))
        elif tag == "beam" and stack:
            beams.setdefault(stack[-1], parser.CurrentByteIndex)

    def end(tag: str) -> None:
        if tag == "link" and stack:
            ends[stack.pop()] = parser.CurrentByteIndex

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.Parse(data, True)
    return beams, ends


def write_calibrated_urdf(boom: Boom, result: Calibration, out: str | Path) -> Path:
    """Write a copy of the boom's URDF with only the ``<beam>`` EI values changed.

    The elements are found by parsing the XML, not by searching its text: a
    commented-out copy of a link is left alone, and every other byte of the file stays
    as it was. A link whose beam came from a side file gets a ``<beam>`` element with
    all of its properties. The file is written whole or not at all, then loaded back to
    check it.
    """
    data = read_text(boom.urdf_path, "the URDF").encode("utf-8")
    try:
        beams, ends = _element_offsets(data)
    except expat.ExpatError as exc:
        raise BoomkitError(f"{boom.urdf_path}: malformed XML ({exc})") from None
    edits: list[tuple[int, int, bytes]] = []  # (start, end, replacement), byte offsets
    for flex, ei in zip(boom.flex_links, result.ei_fit, strict=True):
        if flex.name in beams:
            begin = beams[flex.name]
            close = data.index(b">", begin) + 1
            tag = data[begin:close].decode("utf-8")
            new = re.sub(
                r"(\bEI\s*=\s*)([\"'])[^\"']*\2", rf'\g<1>"{_format_ei(ei)}"', tag, count=1
            )
            edits.append((begin, close, new.encode("utf-8")))
        elif flex.name in ends:
            spec = flex.spec
            attrs = {
                "EI": ei,
                "EI_lateral": spec.EI_lateral,
                "EA": spec.EA,
                "GJ": spec.GJ,
                "A": spec.A,
            }
            parts = [
                f'{k}="{_format_ei(v)}"'
                for k, v in attrs.items()
                if v is not None and not (k in ("EA", "GJ") and math.isinf(v))
            ]
            if spec.tip:
                parts.append(f'tip="{spec.tip}"')
            at = ends[flex.name]
            edits.append((at, at, ("  <beam " + " ".join(parts) + "/>\n  ").encode("utf-8")))
        else:
            raise BoomkitError(f'cannot find <link name="{flex.name}"> in {boom.urdf_path}')
    for begin, close, replacement in sorted(edits, reverse=True):
        data = data[:begin] + replacement + data[close:]
    out = Path(out)
    write_atomically(out, data.decode("utf-8"), "the calibrated URDF")
    load(out)
    return out
