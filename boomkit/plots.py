"""Plots of a study CSV (matplotlib, PNG files, no display needed).

For a grid that varies two joints (and optionally a third): filled contours over the
first two of the endpoint deviation (the paper's Fig. 6), of the first flexible
joint's compensation angle (Fig. 7) and, with simulated sensors, of method ③'s error
rate on the first flexible link (Fig. 8), one panel per value of the third joint and
one colour scale per figure. For several densities or payloads: deviation and
residual against the load (the paper's load study).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from boomkit.study import read_csv

__all__ = ["plot_study"]


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _load_label(density: float, payload: float) -> str:
    dens = "URDF masses" if density < 0 else f"density {density:g} kg/m³"
    return f"{dens}, payload {payload:g} kg"


def _contours(
    plt, data, header, rows, x, y, panel, value, scale, label, title, path, joint_names
) -> Path:
    col = header.index(value)
    xs, ys = data[rows, header.index(x)], data[rows, header.index(y)]
    zs = data[rows, col] * scale
    panels = [None] if panel is None else sorted(set(data[rows, header.index(panel)]))
    ncols = min(3, len(panels))
    nrows = math.ceil(len(panels) / ncols)
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(4.6 * ncols, 3.9 * nrows), squeeze=False, layout="constrained"
    )
    finite = zs[np.isfinite(zs)]
    levels = (
        np.linspace(finite.min(), finite.max(), 15) if finite.size and np.ptp(finite) > 0 else 15
    )
    image = None
    for ax, value_p in zip(axes.flat, panels, strict=False):
        mask = (
            np.ones(rows.sum(), dtype=bool)
            if value_p is None
            else data[rows, header.index(panel)] == value_p
        )
        ux, uy = np.unique(xs[mask]), np.unique(ys[mask])
        grid = np.full((uy.size, ux.size), np.nan)
        grid[np.searchsorted(uy, ys[mask]), np.searchsorted(ux, xs[mask])] = zs[mask]
        if ux.size > 1 and uy.size > 1:
            image = ax.contourf(ux, uy, grid, levels=levels, cmap="viridis")
        else:
            ax.text(0.5, 0.5, "needs two values per axis", ha="center", transform=ax.transAxes)
        ax.set_xlabel(f"{joint_names(x)} [deg]")
        ax.set_ylabel(f"{joint_names(y)} [deg]")
        if value_p is not None:
            ax.set_title(f"{joint_names(panel)} = {value_p:g}°", fontsize=10)
    for ax in list(axes.flat)[len(panels) :]:
        ax.set_visible(False)
    if image is not None:
        fig.colorbar(image, ax=axes, shrink=0.85, label=label)
    fig.suptitle(title, fontsize=11)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_study(
    csv_path: str | Path,
    out_dir: str | Path,
    boom_name: str,
    joint_names: list[str],
    flexible: list[tuple[str, int]],
) -> list[Path]:
    """Write the study's figures as PNG files into ``out_dir``.

    Args:
        csv_path: the study CSV.
        out_dir: folder for the PNG files (created).
        boom_name: the boom's name, for titles.
        joint_names: the boom's joint names, in q order (for axis labels).
        flexible: (link name, index in q of its joint) of every flexible link.

    Returns:
        The files written.
    """
    plt = _pyplot()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    header, data = read_csv(csv_path)
    if data.shape[0] == 0:
        return []
    q_cols = [c for c in header if c.startswith("q") and c.endswith("_deg")]
    varying = [c for c in q_cols if np.unique(data[:, header.index(c)]).size > 1]

    def name_of(column: str) -> str:
        index = int(column[1:].split("_")[0])
        return joint_names[index] if index < len(joint_names) else column

    methods = [c[: -len("_residual_m")] for c in header if c.endswith("_residual_m")]
    # URDF masses (an empty density cell) group as density −1.
    density = np.nan_to_num(data[:, header.index("density_kg_m3")], nan=-1.0)
    payload = data[:, header.index("payload_kg")]
    cases = sorted({(float(d), float(p)) for d, p in zip(density, payload, strict=True)})
    written = []
    if len(varying) >= 2:
        x, y = varying[0], varying[1]
        panel = varying[2] if len(varying) >= 3 else None
        for n_case, (d, p) in enumerate(cases):
            rows = (density == d) & (payload == p)
            tag = f"case{n_case}"
            where = _load_label(d, p)
            written.append(
                _contours(
                    plt,
                    data,
                    header,
                    rows,
                    x,
                    y,
                    panel,
                    "deviation_m",
                    1000.0,
                    "endpoint deviation [mm]",
                    f"{boom_name}: endpoint deviation, {where}",
                    out / f"deviation_{tag}.png",
                    name_of,
                )
            )
            if methods and flexible:
                method = "paper" if "paper" in methods else methods[0]
                link, joint = flexible[0]
                written.append(
                    _contours(
                        plt,
                        data,
                        header,
                        rows,
                        x,
                        y,
                        panel,
                        f"{method}_dq{joint}_rad",
                        180.0 / math.pi,
                        f"Δ{joint_names[joint]} [deg]",
                        f"{boom_name}: '{method}' compensation of {joint_names[joint]}, {where}",
                        out / f"compensation_{tag}.png",
                        name_of,
                    )
                )
            if flexible and f"{flexible[0][0]}_fit_error" in header:
                link = flexible[0][0]
                written.append(
                    _contours(
                        plt,
                        data,
                        header,
                        rows,
                        x,
                        y,
                        panel,
                        f"{link}_fit_error",
                        100.0,
                        "error rate (actual − calculated)/actual [%]",
                        f"{boom_name}: sensor method ③ error on {link}, {where}",
                        out / f"sensor_error_{tag}.png",
                        name_of,
                    )
                )
    for key, values, unit in (("density", density, "kg/m³"), ("payload", payload, "kg")):
        levels = np.unique(values[values >= 0])
        if levels.size < 2:
            continue
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        groups = [data[values == v] for v in levels]
        poses = groups[0].shape[0]
        what = "" if poses == 1 else f" (mean of {poses} poses)"
        series = [("deviation_m", "deviation")] + [
            (f"{m}_residual_m", f"residual after '{m}'") for m in methods
        ]
        for column, label in series:
            mean = [g[:, header.index(column)].mean() * 1000 for g in groups]
            ax.plot(levels, mean, "o-", label=label + what)
        ax.legend()
        ax.set_xlabel(f"{key} [{unit}]")
        ax.set_ylabel("endpoint deviation / residual [mm]")
        ax.set_title(f"{boom_name}: deviation and residual against {key}", fontsize=11)
        ax.grid(alpha=0.3)
        path = out / f"load_{key}.png"
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written
