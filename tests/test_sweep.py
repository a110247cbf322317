"""Design sweeps: varied spec keys, one studied boom and one row per design."""

from __future__ import annotations

import csv
import signal
import tomllib
from pathlib import Path

import distributed
import numpy as np
import pytest
from conftest import ROOT
from hypothesis import given, settings
from hypothesis import strategies as st

import boomkit
from boomkit.cli import main
from boomkit.errors import BoomkitError
from boomkit.plots import pareto_front
from boomkit.study import random_poses
from boomkit.sweep import parse_vary

#: The 36 m spec as bundled before issue 19 (uniform boxes: the tests vary and patch them).
SPEC = ROOT / "tests" / "data" / "legacy" / "boom_36m_4r_uniform.toml"
VARY = ["--vary", "section.1.box.height=0.9:1.0:0.1", "--vary", "section.2.box.flange=0.010|0.014"]


def _rows(path):
    return list(csv.DictReader(path.open()))


def test_parse_vary_ranges_are_inclusive_and_lists_kept():
    """START:STOP:STEP includes STOP; A|B|C keeps its order."""
    assert parse_vary("section.1.box.height=0.9:1.3:0.1").values == (0.9, 1.0, 1.1, 1.2, 1.3)
    assert parse_vary("end_hose.mass=240|0|120").values == (240.0, 0.0, 120.0)


@pytest.mark.parametrize(
    "text", ["height", "section.1.box.height=1:0:0.1", "a=1:2", "a=1:2:0", "=1|2", "a.b=x|y"]
)
def test_parse_vary_refuses_malformed_parts(text):
    """A malformed --vary says what would be valid."""
    with pytest.raises(BoomkitError, match="KEY=START:STOP:STEP"):
        parse_vary(text)


@settings(max_examples=200, deadline=None)
@given(st.text(alphabet="section.1box=height:|0.5-e", max_size=40))
def test_parse_vary_reads_or_refuses_any_text(text):
    """Any text is a key with finite values, or a BoomkitError."""
    try:
        vary = parse_vary(text)
    except BoomkitError:
        return
    assert vary.values and all(np.isfinite(vary.values))


def test_pareto_front_keeps_the_designs_nothing_beats():
    """Of (mass, deviation) points, the front is those no other point beats in both."""
    mass = np.array([1.0, 2.0, 3.0, 2.5, 4.0])
    deviation = np.array([5.0, 3.0, 1.0, 4.0, 1.0])
    assert pareto_front(mass, deviation).tolist() == [0, 1, 2]


def _design_boom(tmp_path, height, flange):
    """The design made independently: the spec edited as TOML, then `make-urdf`."""
    text = SPEC.read_text()
    data = tomllib.loads(text)
    assert data["section"][0]["box"]["height"] == 1.10
    text = text.replace("height = 1.10,", f"height = {height},", 1)
    text = text.replace("flange = 0.013 }", f"flange = {flange} }}", 1)
    spec = tmp_path / f"d_{height}_{flange}.toml"
    spec.write_text(text)
    urdf = tmp_path / f"d_{height}_{flange}.urdf"
    assert main(["make-urdf", str(spec), "-o", str(urdf)]) == 0
    return boomkit.load(urdf)


def test_sweep_rows_match_each_design_made_and_studied_by_hand(tmp_path, capsys):
    """Every row's masses and p95 equal make-urdf + Boom.study's; its maxima, Boom.worst's.

    The max_* columns are searched over the joint ranges (as `boomkit worst` does) from
    the sweep's own poses: never below the study's largest values, which the row keeps
    as sample_max_deviation_m, and the value of the pose it names.
    """
    out = tmp_path / "designs.csv"
    assert main(["sweep", str(SPEC), *VARY, "--random", "300", "--seed", "2",
                 "--density", "9000", "-o", str(out)]) == 0  # fmt: skip
    rows = _rows(out)
    assert len(rows) == 4 and all(r["status"] == "ok" for r in rows)
    load = boomkit.Load(density=9000.0)
    for row in rows:
        height = float(row["section.1.box.height"])
        flange = float(row["section.2.box.flange"])
        boom = _design_boom(tmp_path, height, flange)
        assert float(row["total_mass_kg"]) == pytest.approx(boom.total_mass, rel=1e-9)
        assert float(row["boom1_mass_kg"]) == pytest.approx(boom.link_mass("boom1"), rel=1e-9)
        arrays, comps = boom.study(random_poses(boom, 300, 2), load=load, methods=("paper",))
        sampled = arrays.deviation.max()
        assert float(row["sample_max_deviation_m"]) == pytest.approx(sampled, rel=1e-9)
        assert float(row["p95_deviation_m"]) == pytest.approx(
            np.percentile(arrays.deviation, 95), rel=1e-9
        )
        # Searched: above the sample, at the top Boom.worst finds from its own sample.
        deviation = float(row["max_deviation_m"])
        assert deviation > sampled
        assert deviation == pytest.approx(boom.worst("deviation", load).value, rel=1e-6)
        at = np.radians([float(row[f"max_deviation_q{k}_deg"]) for k in range(5)])
        assert boom.pose(at, load).deviation == pytest.approx(deviation, rel=1e-9)
        residual = float(row["paper_max_residual_m"])
        assert residual >= comps["paper"].residual.max()
        torque = np.abs(arrays.static_torque).max(axis=0)
        assert float(row["max_tau1_Nm"]) >= torque[1]
        assert float(row["max_tau1_Nm"]) == pytest.approx(
            boom.worst("torque:j1", load).value, rel=1e-6
        )
    # A taller first section is heavier and sags less.
    by = {(r["section.1.box.height"], r["section.2.box.flange"]): r for r in rows}
    assert float(by["0.9", "0.01"]["max_deviation_m"]) > float(by["1", "0.01"]["max_deviation_m"])
    assert " s a design, its maxima searched) to " in capsys.readouterr().err


def test_a_refused_design_is_reported_in_its_row(tmp_path, capsys):
    """A design the generator refuses keeps its row, with the reason; the others are studied."""
    out = tmp_path / "designs.csv"
    argv = ["sweep", str(SPEC), "--vary", "section.1.box.web=0.01|0.4", "--random", "50"]
    assert main([*argv, "-o", str(out), "--plots", str(tmp_path / "figs")]) == 0
    rows = _rows(out)
    assert rows[0]["status"] == "ok"
    assert "section[1]" in rows[1]["status"] and rows[1]["total_mass_kg"] == ""
    assert "1 refused" in capsys.readouterr().err
    assert list((tmp_path / "figs").glob("*_sweep_mass_vs_deviation.png"))


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--vary", "section.9.box.height=1|2"], "4 section(s)"),
        (["--vary", "a=1:2"], "KEY=START:STOP:STEP"),
        (["--vary", "slew.turret_mass=1|2", "--vary", "slew.turret_mass=3"], "more than once"),
    ],
)
def test_sweep_bad_input_is_one_line_and_writes_nothing(tmp_path, capsys, argv, message):
    """A bad --vary: one line, status 2, no output file."""
    out = tmp_path / "designs.csv"
    code = main(["sweep", str(SPEC), *argv, "--random", "10", "-o", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_sweep_on_a_cluster_writes_the_rows_of_one_process(tmp_path, capsys):
    """`sweep --scheduler` gives the same bytes as the sweep run here."""
    local, remote = tmp_path / "local.csv", tmp_path / "remote.csv"
    argv = ["sweep", str(SPEC), *VARY, "--random", "200", "--density", "9000", "19646"]
    assert main([*argv, "-o", str(local)]) == 0
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=":0",
        silence_logs=50,
    ) as cluster:  # fmt: skip
        assert main([*argv, "-o", str(remote), "--scheduler", cluster.scheduler_address]) == 0
    assert remote.read_bytes() == local.read_bytes()
    capsys.readouterr()


def test_a_bad_grid_is_refused_before_any_design(tmp_path, capsys):
    """A grid naming no joint of the designs: one line, status 2, nothing written."""
    out = tmp_path / "designs.csv"
    code = main(["sweep", str(SPEC), "--vary", "end_hose.mass=0|120", "--grid", "jj=0:10:5",
                 "-o", str(out)])  # fmt: skip
    assert code == 2 and "unknown joint 'jj'" in capsys.readouterr().err
    assert not out.exists()


def test_plots_read_a_parquet_study(tmp_path, capsys):
    """`--plots` works on a Parquet study as on a CSV one."""
    out = tmp_path / "s.parquet"
    argv = ["study", str(ROOT / "urdf" / "boom_24m_3r.urdf"), "--grid", "paper"]
    assert main([*argv, "-o", str(out), "--plots", str(tmp_path / "figs")]) == 0
    assert list((tmp_path / "figs").glob("deviation_*.png"))
    capsys.readouterr()


def test_sweep_takes_the_wind_and_tip_force_of_a_study(tmp_path, capsys):
    """`sweep --wind-pressure --tip-force` studies every design under that load, as study does."""
    out, urdf = tmp_path / "designs.csv", tmp_path / "base.urdf"
    loads = ["--wind-pressure", "250", "--tip-force", "0", "0", "-1e3"]
    argv = ["sweep", str(SPEC), "--vary", "end_hose.mass=120|240", "--random", "50", "--seed", "3"]
    assert main([*argv, *loads, "-o", str(out)]) == 0
    assert main(["make-urdf", str(SPEC), "-o", str(urdf)]) == 0  # the spec's own end hose
    boom = boomkit.load(urdf)
    arrays, _ = boom.study(
        random_poses(boom, 50, 3),
        load=boomkit.Load(wind_pressure=250.0, tip_force=(0.0, 0.0, -1e3)),
        methods=("paper",),
    )
    row = _rows(out)[0]
    assert float(row["sample_max_deviation_m"]) == pytest.approx(arrays.deviation.max(), rel=1e-9)
    assert float(row["max_deviation_m"]) == pytest.approx(
        boom.worst(
            "deviation", boomkit.Load(wind_pressure=250.0, tip_force=(0.0, 0.0, -1e3))
        ).value,
        rel=1e-6,
    )
    assert "wind 250 Pa, tip force (0, 0, -1000) N" in row["max_deviation_load"]
    capsys.readouterr()


def test_a_design_beyond_any_boom_is_refused_in_its_row_not_ok(tmp_path, capsys):
    """A design beyond the spec bounds is refused in its row, with the bounds and the slip.

    `section.1.box.height=1e-9|1e9` made a 1e9 m box "ok"; the check is make-urdf's; the
    sound design is studied.
    """
    out = tmp_path / "designs.csv"
    argv = ["sweep", str(SPEC), "--vary", "section.1.box.height=1e-9|1e9|1.1", "--random", "20"]
    assert main([*argv, "-o", str(out)]) == 0
    rows = _rows(out)
    assert [r["status"] == "ok" for r in rows] == [False, False, True]
    assert "box height 1e+09 m is beyond any boom's: millimetres where metres" in rows[1]["status"]
    assert "give 0.01–10 m" in rows[0]["status"] and rows[0]["total_mass_kg"] == ""
    assert "2 refused" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("vary", "words"),
    [
        ("section.5.box.heigth=1|2", "names no number of this spec (4 section(s)"),
        ("section.1.box.heigth=1|2", "did you mean section.1.box.height"),
        ("section.1.properties.A=1|2", "section.N.box.height"),
        ("section.1.material.density=7000|8000", "section.N.material.equivalent_density"),
        ("section.1.range_deg=1|2", "valid keys: slew.turret_mass"),
        ("slew.range_deg=1", "(N = 1 … 4)"),
    ],
)
def test_a_varied_key_that_names_no_number_is_refused_up_front(tmp_path, capsys, vary, words):
    """A --vary key naming no number of the spec is refused before any design.

    A typo ran every design to "refused" and exited 0; now one line, status 2, the keys
    near it and every valid key, and no file.
    """
    out = tmp_path / "designs.csv"
    code = main(["sweep", str(SPEC), "--vary", vary, "--random", "10", "-o", str(out)])
    captured = capsys.readouterr()
    assert code == 2 and captured.out == "" and not out.exists()
    assert len(captured.err.strip().splitlines()) == 1 and words in captured.err, captured.err


@settings(max_examples=100, deadline=None)
@given(
    st.one_of(st.text(max_size=40), st.sampled_from(["section.1.box.height", "end_hose.mass"])),
    st.text(alphabet="0123456789.:|-+eE infa", max_size=20),
)
def test_any_vary_text_is_a_sweep_or_one_refusal(key, values):
    """Any --vary text (any key, any values) gives designs of valid keys, or a BoomkitError."""
    from boomkit.generator import numeric_keys, read_spec_data
    from boomkit.sweep import designs

    base = read_spec_data(SPEC)
    try:
        vary = parse_vary(f"{key}={values}")
        items = designs(base, [vary])
    except BoomkitError as exc:
        assert str(exc)
        return
    assert vary.key in numeric_keys(base) and len(items) == len(vary.values)


def test_sweep_beyond_the_pose_cap_is_refused_before_any_pose_is_made(tmp_path, capsys):
    """`--random 20000000` over 2 designs: one line, status 2, nothing written or allocated."""
    import tracemalloc

    out = tmp_path / "designs.csv"
    argv = ["sweep", str(SPEC), "--vary", "end_hose.mass=0|120", "--random", "20000000"]
    tracemalloc.start()
    try:
        code = main([*argv, "-o", str(out)])
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert "2 designs × 1 load cases = 4e+07 evaluations" in err and "--max-poses" in err
    assert not out.exists()
    assert peak < 100e6, peak  # 2e7 poses would be 800 MB: none was made


def test_sweep_max_poses_counts_poses_designs_and_load_cases(tmp_path, capsys):
    """30 poses × 2 designs × 2 load cases = 120: refused at --max-poses 119, run at 120."""
    out = tmp_path / "designs.csv"
    argv = ["sweep", str(SPEC), "--vary", "end_hose.mass=0|120", "--random", "30"]
    argv += ["--density", "7000", "9000", "-o", str(out)]
    assert main([*argv, "--max-poses", "119"]) == 2
    assert "= 120 evaluations, more than the 119" in capsys.readouterr().err
    assert not out.exists()
    assert main([*argv, "--max-poses", "120"]) == 0
    assert len(_rows(out)) == 2
    capsys.readouterr()


def test_a_design_is_studied_block_by_block_with_the_same_row(tmp_path, capsys, monkeypatch):
    """Blocks of poses (bounded memory) give the row of one whole study."""
    import boomkit.sweep as sweep_module

    argv = ["sweep", str(SPEC), *VARY, "--random", "3000", "--density", "7000", "19646"]
    whole, blocks = tmp_path / "whole.csv", tmp_path / "blocks.csv"
    assert main([*argv, "-o", str(whole)]) == 0
    monkeypatch.setattr(sweep_module, "BLOCK", 1024)
    assert main([*argv, "-o", str(blocks)]) == 0
    assert blocks.read_bytes() == whole.read_bytes()
    capsys.readouterr()


def test_a_sweep_on_a_full_disk_keeps_whole_rows_and_says_how_many(tmp_path, capsys, monkeypatch):
    """The disk fills mid-row: the CSV is cut back to whole rows, and the one line counts them."""
    from checks import FillsUp

    import boomkit.sweep

    argv = ["sweep", str(SPEC), *VARY, "--random", "20", "-o"]
    whole = tmp_path / "whole.csv"
    assert main([*argv, str(whole)]) == 0
    lines = whole.read_text().splitlines(keepends=True)
    assert len(lines) == 5  # the header and four designs
    room = sum(map(len, lines[:3])) + len(lines[3]) // 2  # the third row is cut halfway
    real = boomkit.sweep.write_sweep

    def on_a_full_disk(items, varies, cols, poses, loads, output, *rest, **options):
        stream = FillsUp(Path(output), room)
        try:
            return real(items, varies, cols, poses, loads, stream, *rest, **options)
        finally:
            stream.file.close()

    monkeypatch.setattr(boomkit.sweep, "write_sweep", on_a_full_disk)
    capsys.readouterr()
    out = tmp_path / "s.csv"
    code = main([*argv, str(out)])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1, err
    assert "No space left on device" in err and "it holds the header and 2 whole row(s)" in err
    assert out.read_text() == "".join(lines[:3])


def test_sigterm_ends_a_sweep_as_ctrl_c_does_and_leaves_no_scratch(tmp_path, monkeypatch):
    """SIGTERM mid-sweep: status 130, whole rows, and no design's scratch folder left."""
    from processes import BOOMKIT, Command, said

    scratch = tmp_path / "tmp"
    scratch.mkdir()
    monkeypatch.setenv("TMPDIR", str(scratch))  # where each design's URDF is made
    out = tmp_path / "s.csv"
    vary = ["--vary", "section.1.box.height=0.9:1.3:0.001"]  # 401 designs: minutes
    argv = [*BOOMKIT, "sweep", str(SPEC), *vary, "--random", "200", "-o", str(out)]
    with Command(argv) as process:
        process.wait_until(lambda: out.exists() and len(_rows(out)) > 0, "a first design's row")
        process.send(signal.SIGTERM)
        code = process.finish()
        err = process.text()
    rows = _rows(out)
    assert code == 130 and said(err) == [
        f"boomkit: interrupted: {len(rows)} of 401 designs written to {out} (whole rows)"
    ], err
    assert out.read_text().endswith("\n") and all(r["status"] == "ok" for r in rows)
    assert list(scratch.iterdir()) == []


def _with_yield_strength(tmp_path):
    """The 36 m spec with a yield strength given to every section's material (S700MC)."""
    text = SPEC.read_text()
    if "yield_strength" not in text:
        text = text.replace(
            "equivalent_density = 9000 }", "equivalent_density = 9000, yield_strength = 7e8 }"
        )
    spec = tmp_path / "spec.toml"
    spec.write_text(text)
    return spec


def test_sweep_reports_the_largest_utilisation_and_marks_designs_beyond(tmp_path, capsys):
    """`max_utilisation`: the largest of Boom.worst's utilisation:LINK; over_utilisation past U."""
    import boomkit.sweep as sweep_module

    out = tmp_path / "designs.csv"
    vary = ["--vary", "section.1.box.height=0.9|1.2"]
    argv = [
        "sweep",
        str(_with_yield_strength(tmp_path)),
        *vary,
        "--random",
        "200",
        "--seed",
        "1",
        "--density",
        "9000",
    ]
    plots = tmp_path / "figs"
    assert main([*argv, "-o", str(out), "--max-utilisation", "0.05", "--plots", str(plots)]) == 0
    rows = _rows(out)
    assert list(rows[0])[-2:] == ["max_utilisation", "over_utilisation"]
    load = boomkit.Load(density=9000.0)
    base = tomllib.loads(_with_yield_strength(tmp_path).read_text())
    for row, design in zip(rows, sweep_module.designs(base, [parse_vary(vary[1])]), strict=True):
        _, boom = sweep_module.design_boom(design.data, "test")
        top = max(boom.worst(f"utilisation:{f.name}", load).value for f in boom.flex_links)
        assert float(row["max_utilisation"]) == pytest.approx(top, rel=1e-6)
        assert row["over_utilisation"] == str(int(top > 0.05))
    assert list(plots.glob("*_sweep_mass_vs_deviation.png"))
    # Without --max-utilisation the largest is reported, no design marked.
    assert main([*argv, "-o", str(out)]) == 0
    assert list(_rows(out)[0])[-1] == "max_utilisation"


@pytest.mark.parametrize("value", ["0", "-0.5", "nan", "x"])
def test_a_max_utilisation_that_is_not_positive_is_one_line(tmp_path, capsys, value):
    """--max-utilisation 0, negative or not a number: one line, status 2, nothing written."""
    from checks import run_cli

    out = tmp_path / "designs.csv"
    code, _, err = run_cli(capsys, "sweep", str(SPEC), *VARY, "--random", "10", "-o", str(out),
                           "--max-utilisation", value)  # fmt: skip
    assert code == 2 and len(err.strip().splitlines()) == 1 and "--max-utilisation" in err
    assert not out.exists()


def test_max_utilisation_on_booms_without_moduli_is_one_line(tmp_path, capsys):
    """The bundled spec's booms give no W and f_y: --max-utilisation says so; no column else."""
    out = tmp_path / "designs.csv"
    argv = ["sweep", str(SPEC), "--vary", "section.1.box.height=0.9", "--random", "10"]
    code = main([*argv, "-o", str(out), "--max-utilisation", "0.5"])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "needs links that give a section modulus W and a yield strength f_y" in err
    assert main([*argv, "-o", str(out)]) == 0
    assert "max_utilisation" not in _rows(out)[0]
