"""What inclinometers buy: EI accuracy by poses and sensors (the manual's calibration table).

Run inside the venv: ``.venv/bin/python scripts/calibration_table.py``. The truth is the
bundled 24 m boom; the fit starts from deliberately wrong stiffnesses and sees readings
with 0.01° Gaussian noise on every sensor (the reference at each joint too). For each
layout and pose count it prints, per link, the median relative error of the fitted EI
over 200 noise draws and the median reported 1σ (a dash where the fit cannot give one),
and the RMS error of the calibrated model's endpoint deviation at 20 other poses.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

import boomkit
from boomkit.calibration import Readings, calibrate, with_luffing_stiffness
from boomkit.sensors import inclinations

ROOT = Path(__file__).resolve().parents[1]
DRAWS = 200
NOISE_DEG = 0.01
LAYOUTS = ((1.0,), (0.5, 1.0), (1 / 3, 2 / 3, 1.0))
POSE_COUNTS = (1, 2, 4, 8, 16)


def _poses(boom: boomkit.Boom, count: int, seed: int) -> np.ndarray:
    """Random poses with the first link raised off the ground."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(boom.lower, boom.upper, size=(count, len(boom.joint_names)))
    q[:, 1] = rng.uniform(math.radians(5), math.radians(85), size=count)
    return q


def _sigma(values: np.ndarray) -> str:
    """The median reported 1σ, or a dash where the fit leaves it undetermined."""
    known = values[np.isfinite(values)]
    return "—" if known.size < values.size / 2 else f"{100 * float(np.median(known)):.2g} %"


def main() -> int:
    """Print the table."""
    boom = boomkit.load(ROOT / "urdf" / "boom_24m_3r.urdf")
    truth = np.array([f.spec.EI for f in boom.flex_links])
    wrong = with_luffing_stiffness(boom, truth * np.array([0.7, 1.6, 2.0]))
    engine = boom.engine()
    check = _poses(boom, 20, seed=99)
    true_dev = engine.evaluate(check).deviation_vector
    names = [f.name for f in boom.flex_links]
    print(
        "| sensors per link | poses | "
        + " | ".join(f"{n} EI error (1σ reported)" for n in names)
        + " | deviation error at 20 other poses |"
    )
    print("|---|---|" + "---|" * len(names) + "---|")
    for layout in LAYOUTS:
        for count in POSE_COUNTS:
            q = _poses(boom, count, seed=count)
            state = engine.evaluate(q, sensor_fractions=layout)
            errors, sigmas, dev_errors = [], [], []
            for draw in range(DRAWS):
                rng = np.random.default_rng([count, len(layout), draw])
                noise = rng.normal(
                    0.0, math.radians(NOISE_DEG), (count, len(names), len(layout) + 2)
                )
                reference, angles, _ = inclinations(engine, state, noise)
                readings = Readings(q, layout, angles - reference[..., None])
                result = calibrate(wrong, None, readings=readings)
                errors.append(result.ei_fit / truth - 1)
                sigmas.append(result.ei_relative_std)
                fitted = with_luffing_stiffness(boom, result.ei_fit).engine()
                dev = fitted.evaluate(check).deviation_vector
                dev_errors.append(np.linalg.norm(dev - true_dev, axis=1))
            typical = np.median(np.abs(errors), axis=0)
            sigma = np.array(sigmas)
            cells = " | ".join(
                f"{100 * e:.2g} % ({_sigma(sigma[:, k])})" for k, e in enumerate(typical)
            )
            finite = np.where(np.isfinite(dev_errors), dev_errors, np.nan)
            dev_rms = float(np.sqrt(np.nanmean(np.square(finite))))
            fractions = ", ".join(f"{f:.2g}" for f in layout)
            print(f"| {len(layout)} ({fractions}) | {count} | {cells} | {1000 * dev_rms:.2g} mm |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
