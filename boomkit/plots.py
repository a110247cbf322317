"""Plots of a study CSV (matplotlib, PNG files, no display needed).

What is drawn depends on the study:

* a grid varying two joints (and optionally a third, one panel per value): filled
  contours over the first two of the endpoint deviation (the paper's Fig. 6), of the
  first flexible joint's compensation angle (Fig. 7) and, with simulated sensors, of
  method ③'s error rate on the first flexible link (Fig. 8);
* a grid varying one joint: the same quantities as lines against it;
* random poses (or any set that is no grid): the deviation against the endpoint's reach
  and height (a scatter, or a hexbin of the mean beyond 5,000 poses), a histogram of the
  deviation and one of each compensating method's residual (none for ``none``, which
  compensates nothing), with the mean, the 95th percentile and the maximum marked;
* several densities or payloads: deviation and residual against the load, mean and
  maximum, one curve per value of the other load.

Poses where a compensation was clamped at a joint limit are drawn apart (in
:data:`CLAMPED_COLOUR`, labelled :data:`CLAMPED`) wherever a residual or a compensation
is drawn: their residual says where the boom cannot go, not how well the method works,
and they often hold a random study's largest residual, so the largest among the poses
clamped nowhere is marked too.

Figures have a fixed size whatever the study, colour scales round ticks, and file names
say what they show, every load term included
(``deviation_density-7000_payload-0.png``, ``…_line-mass@boom2-29.5.png``).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from boomkit.extras import need
from boomkit.loads import column_kind
from boomkit.study import read_csv

__all__ = ["plot_study"]

#: Most distinct values per axis that still make a grid (more is a scattered set).
GRID_VALUES = 200
#: Beyond this many poses a scatter becomes a hexbin.
SCATTER_POSES = 5000
#: The legend entry and the colour of poses whose compensation was clamped at a limit.
CLAMPED = "clamped at a joint limit"
CLAMPED_COLOUR = "#d62728"


def _pyplot():
    matplotlib = need("matplotlib")

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


#: Unit suffixes of load columns, longest first, and how a title writes them.
_UNITS = (("_kg_m3", "kg/m³"), ("_kg_m", "kg/m"), ("_kg", "kg"), ("_Pa", "Pa"), ("_N", "N"))


def _load_label(names: list[str], values: tuple[float, ...]) -> str:
    """A load case from its study columns, every term that loads (scopes included).

    ``density 7000 kg/m³, payload 200 kg, line mass@boom2 29.5 kg/m``; an empty density
    cell (NaN) is ``URDF masses``; the density and payload are always named.
    """
    parts = []
    for name, value in zip(names, values, strict=True):
        kind = column_kind(name)
        if name == "density_kg_m3" and math.isnan(value):
            parts.append("URDF masses")
            continue
        absent = kind.absent(name) if kind is not None else None
        if name not in ("density_kg_m3", "payload_kg") and (
            math.isnan(value) or value == (absent if absent is not None else math.nan)
        ):
            continue
        words, unit = name, ""
        for suffix, shown in _UNITS:
            if name.endswith(suffix):
                words, unit = name[: -len(suffix)], f" {shown}"
                break
        parts.append(f"{words.replace('_', ' ')} {value:g}{unit}")
    return ", ".join(parts)


def _load_tag(label: str) -> str:
    """The label for a file name: ``density-7000_payload-200_line-mass@boom2-29.5``."""
    out = []
    for part in label.replace("URDF masses", "urdf-masses").split(", "):
        cleaned = "".join(c if c.isalnum() or c in ".-+@:" else "-" for c in part)
        cleaned = cleaned.replace("kg-m³", "").replace("kg-m", "").replace("-kg", "")
        cleaned = cleaned.replace("-Pa", "").replace("-N", "")
        out.append("-".join(w for w in cleaned.split("-") if w))
    return "_".join(out)


def _round_levels(values: np.ndarray) -> np.ndarray | int:
    """Contour levels on round numbers spanning ``values``."""
    from matplotlib.ticker import MaxNLocator

    finite = values[np.isfinite(values)]
    if not finite.size or np.ptp(finite) <= 0:
        return 15
    levels = MaxNLocator(nbins=14).tick_values(finite.min(), finite.max())
    step = levels[1] - levels[0]
    return np.where(np.abs(levels) < 1e-9 * step, 0.0, levels)


class _Study:
    """A study CSV and what it varies."""

    def __init__(self, csv_path: str | Path, joint_names: list[str]) -> None:
        self.header, self.data = read_csv(csv_path)
        self.joint_names = joint_names
        self.q_cols = [c for c in self.header if c.startswith("q") and c.endswith("_deg")]
        # URDF masses (an empty density cell) group as density −1.
        self.density = np.nan_to_num(self.column("density_kg_m3"), nan=-1.0)
        self.payload = self.column("payload_kg")
        # Every load column of the study, of any kind: a load case is a row of them.
        self.load_names = [c for c in self.header if column_kind(c) is not None]
        self.loads = self.data[:, [self.header.index(c) for c in self.load_names]]
        self.methods = [c[: -len("_residual_m")] for c in self.header if c.endswith("_residual_m")]
        # 'none' compensates nothing: its "residual" is the deviation, drawn already.
        self.compensating = [m for m in self.methods if m != "none"]

    def column(self, name: str, rows: np.ndarray | None = None) -> np.ndarray:
        values = self.data[:, self.header.index(name)]
        return values if rows is None else values[rows]

    def clamped(self, method: str, rows: np.ndarray | None = None) -> np.ndarray:
        """Where ``method`` clamped a joint at a limit, (n,) bool (all false if unknown)."""
        name = f"{method}_limited"
        if name not in self.header:
            size = self.data.shape[0] if rows is None else int(np.count_nonzero(rows))
            return np.zeros(size, dtype=bool)
        return self.column(name, rows) > 0

    def name_of(self, column: str) -> str:
        index = int(column[1:].split("_")[0])
        return self.joint_names[index] if index < len(self.joint_names) else column

    def cases(self) -> list[tuple[float, ...]]:
        """The study's load cases, as their load columns' values (NaN for an empty cell)."""
        keyed = np.nan_to_num(self.loads, nan=-math.inf)
        unique = np.unique(keyed, axis=0) if keyed.size else np.zeros((0, 0))
        return [tuple(np.where(np.isneginf(row), math.nan, row)) for row in unique]

    def rows_of(self, case: tuple[float, ...]) -> np.ndarray:
        """The rows of one load case, (n,) bool."""
        keyed = np.nan_to_num(self.loads, nan=-math.inf)
        want = np.nan_to_num(np.array(case, dtype=float), nan=-math.inf)
        return np.all(keyed == want, axis=1)

    def is_grid(self, rows: np.ndarray, varying: list[str]) -> bool:
        """Whether the poses of ``rows`` form a full grid over the ``varying`` joints."""
        counts = [np.unique(self.column(c, rows)).size for c in varying]
        return all(c <= GRID_VALUES for c in counts) and math.prod(counts) == int(rows.sum())

    def fixed(self, rows: np.ndarray, varying: list[str]) -> str:
        """The joints the rows hold fixed, for titles (``slew = 0°``)."""
        parts = []
        for c in self.q_cols:
            values = np.unique(self.column(c, rows))
            if c not in varying and values.size == 1:
                parts.append(f"{self.name_of(c)} = {values[0]:g}°")
        return ", ".join(parts)


def _contours(
    plt, study: _Study, rows, x, y, panel, value, scale, label, title, path, marked=None
) -> Path:
    xs, ys = study.column(x, rows), study.column(y, rows)
    zs = study.column(value, rows) * scale
    panels = [None] if panel is None else sorted(set(study.column(panel, rows)))
    ncols = min(3, len(panels))
    nrows = math.ceil(len(panels) / ncols)
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(4.6 * ncols, 3.9 * nrows), squeeze=False, layout="constrained"
    )
    levels = _round_levels(zs)
    image = None
    for ax, value_p in zip(axes.flat, panels, strict=False):
        mask = (
            np.ones(xs.size, dtype=bool)
            if value_p is None
            else study.column(panel, rows) == value_p
        )
        ux, uy = np.unique(xs[mask]), np.unique(ys[mask])
        grid = np.full((uy.size, ux.size), np.nan)
        grid[np.searchsorted(uy, ys[mask]), np.searchsorted(ux, xs[mask])] = zs[mask]
        image = ax.contourf(ux, uy, grid, levels=levels, cmap="viridis")
        if marked is not None and marked[mask].any():
            ax.scatter(
                xs[mask][marked[mask]], ys[mask][marked[mask]], marker="x", s=18,
                color=CLAMPED_COLOUR, label=CLAMPED,
            )  # fmt: skip
            ax.legend(fontsize=7, loc="upper right")
        ax.set_xlabel(f"{study.name_of(x)} [deg]")
        ax.set_ylabel(f"{study.name_of(y)} [deg]")
        if value_p is not None:
            ax.set_title(f"{study.name_of(panel)} = {value_p:g}°", fontsize=10)
    for ax in list(axes.flat)[len(panels) :]:
        ax.set_visible(False)
    if image is not None:
        fig.colorbar(image, ax=axes, shrink=0.85, label=label)
    fig.suptitle(title, fontsize=11)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _lines(plt, study: _Study, rows, x, series, label, title, path, marked=None) -> Path:
    fig, ax = plt.subplots(figsize=(6.4, 4.2), layout="constrained")
    order = np.argsort(study.column(x, rows))
    xs = study.column(x, rows)[order]
    for column, scale, name in series:
        ys = study.column(column, rows)[order] * scale
        ax.plot(xs, ys, "o-", ms=3, label=name)
        if marked is not None and marked.any():
            hit = marked[order]
            ax.plot(xs[hit], ys[hit], "x", ms=7, color=CLAMPED_COLOUR, label=CLAMPED)
    ax.set_xlabel(f"{study.name_of(x)} [deg]")
    ax.set_ylabel(label)
    ax.grid(alpha=0.3)
    if len(series) > 1 or (marked is not None and marked.any()):
        ax.legend()
    ax.set_title(title, fontsize=10)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _scattered(plt, study: _Study, rows, title, tag: str, out: Path) -> list[Path]:
    """Deviation over reach and height, and histograms with mean, p95 and max."""
    x = study.column("rigid_x_m", rows)
    y = study.column("rigid_y_m", rows)
    reach, height = np.hypot(x, y), study.column("rigid_z_m", rows)
    deviation = study.column("deviation_m", rows) * 1000.0
    fig, ax = plt.subplots(figsize=(6.8, 4.8), layout="constrained")
    if deviation.size > SCATTER_POSES:
        image = ax.hexbin(reach, height, C=deviation, gridsize=60, cmap="viridis")
        what = "mean endpoint deviation per cell [mm]"
    else:
        image = ax.scatter(reach, height, c=deviation, s=8, cmap="viridis")
        what = "endpoint deviation [mm]"
    fig.colorbar(image, ax=ax, label=what)
    ax.set_xlabel("reach of the endpoint (from the slewing axis) [m]")
    ax.set_ylabel("height of the endpoint [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(f"{title}: {deviation.size} poses", fontsize=10)
    path_map = out / f"deviation_map_{tag}.png"
    fig.savefig(path_map, dpi=110)
    plt.close(fig)
    written = [path_map]
    # The deviation's histogram, then one panel per compensating method's residual
    # (none for `--method none`: it has no residual of its own).
    for stem, series in (
        ("deviation_histogram", [("deviation_m", "deviation", None)]),
        (
            "residual_histogram",
            [
                (f"{m}_residual_m", f"residual after '{m}'", study.clamped(m, rows))
                for m in study.compensating
            ],
        ),
    ):
        if not series:
            continue
        fig, axes = plt.subplots(
            len(series), 1, figsize=(6.8, 2.6 * len(series) + 0.4), squeeze=False,
            layout="constrained",
        )  # fmt: skip
        for ax, (column, name, clamped) in zip(axes[:, 0], series, strict=True):
            _histogram(ax, study.column(column, rows) * 1000.0, clamped, name)
        fig.suptitle(title, fontsize=10)
        path = out / f"{stem}_{tag}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written


def _histogram(ax, values: np.ndarray, clamped: np.ndarray | None, name: str) -> None:
    """One histogram [mm], its clamped poses stacked apart, mean, p95 and maxima marked."""
    keep = np.isfinite(values)
    values = values[keep]
    clamped = np.zeros(values.size, dtype=bool) if clamped is None else clamped[keep]
    if not values.size:
        ax.set_xlabel(f"{name} [mm]: no finite value")
        return
    bins = np.histogram_bin_edges(values, bins=60)
    if clamped.any():
        ax.hist(
            [values[~clamped], values[clamped]], bins=bins, stacked=True,
            color=["0.55", CLAMPED_COLOUR],
            label=["_poses", f"{CLAMPED} ({int(clamped.sum())} poses)"],
        )  # fmt: skip
        # A tick under each: a few clamped poses in a tall bin would not show otherwise.
        ax.plot(
            values[clamped], np.zeros(int(clamped.sum())), linestyle="none", marker="|",
            ms=14, mew=1.2, color=CLAMPED_COLOUR, clip_on=False, label="_clamped poses",
        )  # fmt: skip
    else:
        ax.hist(values, bins=bins, color="0.55")
    top = int(values.argmax())
    stats = [
        (values.mean(), "-", "mean"),
        (np.percentile(values, 95), "--", "95th percentile"),
        (values[top], ":", f"maximum, {CLAMPED}" if clamped[top] else "maximum"),
    ]
    if clamped[top] and not clamped.all():
        stats.append((values[~clamped].max(), "-.", "maximum where nothing was clamped"))
    for stat, style, tag in stats:
        colour = CLAMPED_COLOUR if CLAMPED in tag else "k"
        ax.axvline(stat, color=colour, linestyle=style, label=f"{tag} {stat:.3g} mm")
    ax.set_xlabel(f"{name} [mm]")
    ax.set_ylabel("poses")
    ax.legend(fontsize=7)


def _against_load(plt, study: _Study, key: str, boom_name: str, out: Path) -> Path | None:
    values, other, other_key, unit, other_unit = (
        (study.density, study.payload, "payload", "kg/m³", "kg")
        if key == "density"
        else (study.payload, study.density, "density", "kg", "kg/m³")
    )
    levels = np.unique(values[values >= 0])
    if levels.size < 2:
        return None
    fig, ax = plt.subplots(figsize=(7.2, 4.6), layout="constrained")
    series: list[tuple[str, str, str | None]] = [("deviation_m", "deviation", None)] + [
        (f"{m}_residual_m", f"residual after '{m}'", m) for m in study.compensating
    ]
    clamped_shown = False
    for o in np.unique(other):
        given = "" if np.unique(other).size == 1 else (
            "URDF masses" if o < 0 else f"{other_key} {o:g} {other_unit}"
        )  # fmt: skip
        for column, name, method in series:
            masks = [(values == v) & (other == o) for v in levels]
            groups = [study.column(column, m) * 1000 for m in masks]
            flags = [
                study.clamped(method, m) if method else np.zeros(int(m.sum()), dtype=bool)
                for m in masks
            ]
            mean = [g.mean() if g.size else np.nan for g in groups]
            top = [g.max() if g.size else np.nan for g in groups]
            line = ax.plot(
                levels, mean, "o-", label=f"{name}, mean" + (f" ({given})" if given else "")
            )
            colour = line[0].get_color()
            ax.plot(levels, top, "^--", color=colour, alpha=0.7, label=f"{name}, max")
            # A maximum at a clamped pose is marked, and the largest clamped nowhere drawn.
            hit = [bool(g.size and f[int(g.argmax())]) for g, f in zip(groups, flags, strict=True)]
            if any(hit):
                free = [
                    g[~f].max() if (~f).any() else np.nan
                    for g, f in zip(groups, flags, strict=True)
                ]
                ax.plot(
                    levels, free, "v:", color=colour, alpha=0.7,
                    label=f"{name}, max where nothing was clamped",
                )  # fmt: skip
                ax.plot(
                    levels[hit], np.array(top)[hit], "x", ms=9, mew=2, color=CLAMPED_COLOUR,
                    label="_" if clamped_shown else f"max {CLAMPED}",
                )  # fmt: skip
                clamped_shown = True
    poses = int(((values == levels[0]) & (other == np.unique(other)[0])).sum())
    ax.legend(fontsize=7)
    ax.set_xlabel(f"{key} [{unit}]")
    ax.set_ylabel("endpoint deviation / residual [mm]")
    ax.set_title(f"{boom_name}: against {key}, over {poses} pose(s) per point", fontsize=10)
    ax.grid(alpha=0.3)
    path = out / f"against_{key}.png"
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
    study = _Study(csv_path, joint_names)
    if study.data.shape[0] == 0:
        return []
    written: list[Path] = []
    for case in study.cases():
        rows = study.rows_of(case)
        varying = [c for c in study.q_cols if np.unique(study.column(c, rows)).size > 1]
        where = _load_label(study.load_names, case)
        tag = _load_tag(where)
        fixed = study.fixed(rows, varying)
        title = f"{boom_name}, {where}" + (f"; {fixed}" if fixed else "")
        if not varying:
            continue
        if not study.is_grid(rows, varying[:3]) or len(varying) > 3:
            written += _scattered(plt, study, rows, title, tag, out)
            continue
        quantities = [("deviation_m", 1000.0, "endpoint deviation [mm]", "deviation")]
        marked: dict[str, np.ndarray] = {}
        if study.compensating and flexible:
            method = "paper" if "paper" in study.compensating else study.compensating[0]
            link, joint = flexible[0]
            column = f"{method}_dq{joint}_rad"
            marked[column] = study.clamped(method, rows)
            quantities.append(
                (
                    column,
                    180.0 / math.pi,
                    f"'{method}' compensation of {joint_names[joint]} [deg]",
                    f"compensation_{joint_names[joint]}",
                )
            )
        if flexible and f"{flexible[0][0]}_fit_error" in study.header:
            link = flexible[0][0]
            quantities.append(
                (
                    f"{link}_fit_error",
                    100.0,
                    f"sensor method ③ error rate on {link} [%]",
                    f"sensor_error_{link}",
                )
            )
        for column, scale, label, stem in quantities:
            path = out / f"{stem}_{tag}.png"
            if len(varying) == 1:
                written.append(
                    _lines(
                        plt,
                        study,
                        rows,
                        varying[0],
                        [(column, scale, label)],
                        label,
                        title,
                        path,
                        marked.get(column),
                    )  # fmt: skip
                )
            else:
                panel = varying[2] if len(varying) == 3 else None
                written.append(
                    _contours(
                        plt,
                        study,
                        rows,
                        varying[0],
                        varying[1],
                        panel,
                        column,
                        scale,
                        label,
                        title,
                        path,
                        marked.get(column),
                    )  # fmt: skip
                )
    for key in ("density", "payload"):
        figure = _against_load(plt, study, key, boom_name, out)
        if figure is not None:
            written.append(figure)
    return written


def pareto_front(mass: np.ndarray, deviation: np.ndarray) -> np.ndarray:
    """Indices of the designs no other beats in both mass and largest deviation, by mass."""
    order = np.lexsort((deviation, mass))
    front, best = [], math.inf
    for i in order:
        if deviation[i] < best:
            front.append(int(i))
            best = deviation[i]
    return np.array(front, dtype=int)


def plot_sweep(
    rows: list[dict], folder: str | Path, name: str, max_utilisation: float | None = None
) -> list[Path]:
    """The trade-off of a design sweep: total mass against largest deviation, front marked.

    With ``max_utilisation``, the designs beyond it (``over_utilisation``) are marked
    with crosses and left off the Pareto front: a design that overstresses a link is no
    trade-off.

    Args:
        rows: the sweep's rows (designs whose ``status`` is not ``ok`` are left out).
        folder: where to write the figure.
        name: the spec's name, for the title and the file.
        max_utilisation: the limit the sweep marked designs beyond, or ``None``.

    Returns:
        The figure written (none when no design was evaluated).
    """
    good = [r for r in rows if r.get("status") == "ok"]
    if not good:
        return []
    plt = _pyplot()
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    mass = np.array([r["total_mass_kg"] for r in good]) / 1000.0
    dev = np.array([r["max_deviation_m"] for r in good]) * 1000.0
    over = np.array([bool(r.get("over_utilisation", 0)) for r in good])
    within = np.flatnonzero(~over)
    front = within[pareto_front(mass[within], dev[within])] if within.size else within
    fig, ax = plt.subplots(figsize=(7.5, 5.0), dpi=120)
    ax.scatter(mass[~over], dev[~over], s=18, color="0.6", label=f"{within.size} designs")
    if over.any():
        ax.scatter(
            mass[over], dev[over], s=28, marker="x", color="#9467bd",
            label=f"{int(over.sum())} beyond utilisation {max_utilisation:g}",
        )  # fmt: skip
    if front.size:
        ax.plot(mass[front], dev[front], "-o", color="#d62728", ms=5, label="Pareto front")
    for i in front:
        ax.annotate(str(good[i]["design"]), (mass[i], dev[i]), fontsize=7,
                    xytext=(3, 3), textcoords="offset points")  # fmt: skip
    ax.set_xlabel("total mass [t]")
    ax.set_ylabel("largest endpoint deviation [mm]")
    refused = len(rows) - len(good)
    note = f"; {refused} refused" if refused else ""
    ax.set_title(f"{name}: mass against largest deviation{note}")
    ax.grid(True, alpha=0.3)
    ax.legend()
    path = out / f"{name}_sweep_mass_vs_deviation.png"
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return [path]
