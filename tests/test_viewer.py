"""The meshcat viewer, in a real headless Chromium driven by Playwright."""

from __future__ import annotations

import contextlib
import io
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import BOOM_URDF
from processes import BOOMKIT, PATIENCE, Command, said

import boomkit
from boomkit.cli import main
from boomkit.compensation import compensate
from boomkit.scene import COLORS, MIN_SPAN_SHOWN, build_scene, span_shown
from boomkit.snapshot import CHROMIUM_ARGS
from boomkit.viewer import Viewer

CHROMIUM = Path("/usr/bin/chromium")
TIMEOUT_MS = 20_000
POSE = (0.0, 5.0, -5.0, 35.0)
K = 20.0

#: Walks meshcat's scene tree: a path of group names under the "meshcat" root.
FIND = """
(path) => {
  let node = viewer.scene.getObjectByName("meshcat");
  for (const name of path.split("/")) {
    node = node && node.children.find((c) => c.name === name);
  }
  return node;
}
"""

INSPECT = f"""
(path) => {{
  const find = {FIND};
  const node = find(path);
  if (!node) return null;
  const root = viewer.scene.getObjectByName("meshcat");
  const world = node.getWorldPosition(node.position.clone());
  const local = root.worldToLocal(world.clone());
  const ndc = world.clone().project(viewer.camera);
  const rect = viewer.renderer.domElement.getBoundingClientRect();
  let mesh = null;
  node.traverse((o) => {{ if (!mesh && o.material) mesh = o; }});
  const material = mesh ? (Array.isArray(mesh.material) ? mesh.material[0] : mesh.material) : null;
  return {{
    local: local.toArray(),
    pixel: [rect.left + (ndc.x + 1) / 2 * rect.width, rect.top + (1 - ndc.y) / 2 * rect.height],
    color: material && material.color ? material.color.getHex() : null,
    opacity: material ? material.opacity : null,
    visible: node.visible,
    children: node.children.length,
  }};
}}
"""


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    """A headless Debian Chromium with a fresh profile (skipped without it, except in CI)."""
    if not CHROMIUM.exists():
        message = (
            f"{CHROMIUM} not found: the viewer tests drive Debian's chromium "
            "(apt-get install chromium); .ci/run installs it"
        )
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        context = p.chromium.launch_persistent_context(
            str(tmp_path_factory.mktemp("chromium-profile")),
            executable_path=str(CHROMIUM),
            headless=True,
            args=CHROMIUM_ARGS,
            viewport={"width": 1280, "height": 800},
        )
        context.set_default_timeout(TIMEOUT_MS)
        yield context
        context.close()


def open_scene(browser, url: str, expect: str = "markers/deflected"):
    """Open a viewer page, wait until ``expect`` exists and a frame has rendered."""
    page = browser.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    # Failed loads are judged by their address below (a missing favicon is no error).
    page.on(
        "console",
        lambda msg: (
            errors.append(msg.text)
            if msg.type == "error" and not msg.text.startswith("Failed to load resource")
            else None
        ),
    )
    page.on(
        "response",
        lambda r: (
            errors.append(f"{r.status} {r.url}")
            if r.status >= 400 and not r.url.endswith("/favicon.ico")
            else None
        ),
    )
    page.goto(url, timeout=TIMEOUT_MS)
    page.wait_for_function(
        f"() => window.viewer && ({FIND})({expect!r}) !== undefined", timeout=TIMEOUT_MS
    )
    page.wait_for_function("() => viewer.needs_render === false", timeout=TIMEOUT_MS)
    page.wait_for_timeout(300)
    return page, errors


@pytest.fixture(scope="module")
def html_file(tmp_path_factory) -> Path:
    """`boomkit view --html` of the 24m-3R at (5°, −5°, 35°)."""
    path = tmp_path_factory.mktemp("view") / "boom.html"
    q = [str(v) for v in POSE]
    assert main(["view", str(BOOM_URDF), "--q", *q, "--html", str(path)]) == 0
    return path


@pytest.fixture(scope="module")
def expected(boom):
    """The core's numbers for the pose: target and display positions of the endpoints."""
    q = np.radians(POSE)
    state = boom.pose(q)
    comp = compensate(boom, q, "exact")
    target = state.endpoint_rigid
    return {
        "target": target,
        "deflected": target + K * (state.endpoint_deflected - target),
        "compensated": target + K * (comp.endpoint_compensated - target),
    }


def test_html_file_has_the_three_overlays_and_markers(browser, html_file):
    """The HTML export opens from disk: grey rigid, red bent, green bent, markers, no JS error."""
    page, errors = open_scene(browser, html_file.as_uri())
    inspect = lambda path: page.evaluate(INSPECT, path)  # noqa: E731
    rigid = inspect("rigid/visuals/boom1_0")
    assert rigid["color"] == COLORS["rigid"] and rigid["opacity"] == pytest.approx(0.4)
    for overlay in ("deflected", "compensated"):
        for link in ("boom1", "boom2", "boom3"):
            bent = inspect(f"{overlay}/bent/{link}")
            assert bent["children"] == 24  # drawn bent, as a chain of segments
            assert inspect(f"{overlay}/bent/{link}/0")["color"] == COLORS[overlay]
        # The straight URDF box of a flexible link is hidden in the bent overlays.
        assert inspect(f"{overlay}/visuals/boom1_0")["visible"] is False
    assert inspect("markers/target")["color"] == COLORS["target"]
    assert inspect("markers/deflected")["color"] == COLORS["deflected"]
    assert inspect("markers/compensated")["color"] == COLORS["compensated"]
    assert inspect("markers/deviation_line") is not None
    assert inspect("label") is not None
    assert errors == []
    page.close()


def test_markers_sit_where_the_core_says(browser, html_file, expected):
    """Endpoint markers sit at target + K·(endpoint − target) within 1 mm of display units."""
    page, errors = open_scene(browser, html_file.as_uri())
    for name in ("target", "deflected", "compensated"):
        local = np.array(page.evaluate(INSPECT, f"markers/{name}")["local"])
        np.testing.assert_allclose(local, expected[name], atol=1e-3)
    # The deflected endpoint is drawn K times as far below the target as it really is.
    assert expected["target"][2] - expected["deflected"][2] > 3.0
    assert errors == []
    page.close()


def test_screenshot_shows_each_overlay_colour_at_its_endpoint(browser, html_file):
    """The rendered pixels at the projected endpoint markers are red and green."""
    from PIL import Image

    page, errors = open_scene(browser, html_file.as_uri())
    png = page.screenshot()
    if os.environ.get("BOOMKIT_SCREENSHOT"):
        Path(os.environ["BOOMKIT_SCREENSHOT"]).write_bytes(png)
    image = Image.open(io.BytesIO(png)).convert("RGB")
    for name, channel in (("deflected", 0), ("compensated", 1)):
        x, y = page.evaluate(INSPECT, f"markers/{name}")["pixel"]
        patch = np.array(
            [
                image.getpixel((int(round(x)) + dx, int(round(y)) + dy))
                for dx in (-1, 0, 1)
                for dy in (-1, 0, 1)
            ]
        )
        colour = np.median(patch, axis=0)
        others = [c for c in range(3) if c != channel]
        assert all(colour[channel] > colour[c] + 40 for c in others), (name, colour)
    # The target's ring (blue) around the compensated endpoint: look along its radius.
    ring = page.evaluate(
        """() => {
          const root = viewer.scene.getObjectByName("meshcat");
          const node = root.children.find((c) => c.name === "markers")
            .children.find((c) => c.name === "target");
          let line = null;
          node.traverse((o) => { if (!line && o.geometry) line = o; });
          const p = line.geometry.attributes.position;
          const rect = viewer.renderer.domElement.getBoundingClientRect();
          const out = [];
          for (const k of [0, 12, 24, 36]) {
            const v = line.position.clone().set(p.getX(k), p.getY(k), p.getZ(k));
            line.localToWorld(v).project(viewer.camera);
            const x = rect.left + (v.x + 1) / 2 * rect.width;
            out.push([x, rect.top + (1 - v.y) / 2 * rect.height]);
          }
          return out;
        }"""
    )
    blue = 0
    for x, y in ring:
        patch = np.array(
            [
                image.getpixel((int(round(x)) + dx, int(round(y)) + dy))
                for dx in range(-2, 3)
                for dy in range(-2, 3)
            ]
        )
        blue += any(px[2] > px[0] + 60 and px[2] > px[1] + 30 for px in patch)
    assert blue >= 3, ring
    assert errors == []
    page.close()


def test_several_poses_make_an_animation_with_a_keyframe_each(browser, tmp_path):
    """Two --q poses give a meshcat animation whose keyframes show one pose at a time."""
    path = tmp_path / "anim.html"
    argv = ["view", str(BOOM_URDF), "--q", *map(str, POSE), "--q", "0", "53", "-73", "-49"]
    assert main([*argv, "--html", str(path)]) == 0
    page, errors = open_scene(browser, path.as_uri(), expect="poses/1/markers/deflected")
    assert page.evaluate("() => viewer.animator.actions.length") > 0
    visible = lambda k: page.evaluate(INSPECT, f"poses/{k}")["visible"]  # noqa: E731
    page.evaluate("() => viewer.animator.seek(0.5)")  # pose k shows from k s to k + 1 s
    assert visible(0) is True and visible(1) is False
    page.evaluate("() => viewer.animator.seek(1.5)")
    assert visible(0) is False and visible(1) is True
    assert errors == []
    page.close()


def test_true_scale_puts_the_marker_at_the_true_deflection(browser, boom, tmp_path):
    """With --exaggerate 1 the deflected marker is at the deflected endpoint itself."""
    path = tmp_path / "true.html"
    assert (
        main(
            [
                "view",
                str(BOOM_URDF),
                "--q",
                *map(str, POSE),
                "--exaggerate",
                "1",
                "--html",
                str(path),
            ]
        )
        == 0
    )
    page, _ = open_scene(browser, path.as_uri())
    local = np.array(page.evaluate(INSPECT, "markers/deflected")["local"])
    np.testing.assert_allclose(local, boom.pose(np.radians(POSE)).endpoint_deflected, atol=1e-3)
    page.close()


def _gone(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    return False


def _wait_gone(pid: int) -> bool:
    """Whether process ``pid`` ends (a generous wait: only a server left running fails)."""
    deadline = time.monotonic() + PATIENCE
    while not _gone(pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    return _gone(pid)


def _kill_server(pid: int | None) -> None:
    """SIGKILL the meshcat server ``pid`` if it still runs (it has a session of its own)."""
    if pid is None:
        return
    with contextlib.suppress(OSError):  # gone already
        # Its pid, not another process's that took the number since.
        if b"boomkit.meshcat_server" in Path(f"/proc/{pid}/cmdline").read_bytes():
            os.kill(pid, signal.SIGKILL)


def test_live_viewer_serves_the_scene_and_stops_its_server_on_ctrl_c(browser):
    """`boomkit view` serves the scene on 127.0.0.1; SIGINT ends it and its meshcat server."""
    argv = [*BOOMKIT, "view", str(BOOM_URDF), "--q", *map(str, POSE), "--no-browser"]
    pid = None
    try:
        with Command(argv) as proc:
            url = proc.wait_for_line("http://", "stdout").strip()
            assert url.startswith("http://127.0.0.1:")
            # Said once Ctrl-C is the viewer's to handle.
            line = proc.wait_for_line("meshcat server pid", "stdout")
            pid = int(line.split("pid ")[1].split(";")[0])
            page, errors = open_scene(browser, url)
            color = page.evaluate(INSPECT, "compensated/bent/boom3/0")["color"]
            assert color == COLORS["compensated"]
            assert errors == []
            page.close()
            proc.send(signal.SIGINT)
            assert proc.finish() == 0, proc.text()
            assert _wait_gone(pid), "the meshcat server outlived boomkit view"
    finally:
        _kill_server(pid)  # after the command's group (killed on leaving the with)


def test_meshcat_server_listens_on_loopback_only():
    """Every socket the viewer's meshcat server listens on is bound to 127.0.0.1."""
    psutil = pytest.importorskip("psutil")
    with Viewer() as viewer:
        server = psutil.Process(viewer.server_pid)
        listening = [c.laddr for c in server.net_connections(kind="inet") if c.status == "LISTEN"]
        assert len(listening) >= 2  # the web page and the ZMQ socket
        assert {address.ip for address in listening} == {"127.0.0.1"}, listening


@pytest.mark.parametrize("kill", [signal.SIGKILL, signal.SIGHUP])
def test_meshcat_server_ends_with_its_parent(kill):
    """A parent killed outright (SIGKILL, or SIGHUP when its terminal closes) ends its server."""
    script = (
        "import time; from boomkit.viewer import Viewer; v = Viewer(); "
        "print(v.server_pid, flush=True); time.sleep(120)"
    )
    pid = None
    try:
        with Command([sys.executable, "-c", script]) as parent:
            # Said once the server is up.
            pid = int(parent.wait_for_line("", "stdout"))
            assert not _gone(pid)
            parent.send(kill)
            parent.finish()
            assert _wait_gone(pid), "the meshcat server outlived its parent"
    finally:
        _kill_server(pid)


def test_viewer_context_stops_the_server_it_started(boom):
    """A Viewer that started a meshcat server kills it when closed."""
    with Viewer() as viewer:
        pid = viewer.server_pid
        assert pid is not None and not _gone(pid)
        state = boom.pose(np.radians(POSE))
        viewer.show(boom, build_scene(boom, state, compensate(boom, state.q)))
    assert _gone(pid)


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--exaggerate", "0"], "--exaggerate must be a number in (0, 10000]"),
        (["--exaggerate", "-2"], "--exaggerate must be a number in (0, 10000]"),
        (["--exaggerate", "1e300"], "--exaggerate must be a number in (0, 10000]"),
        (["--html", "/nonexistent-folder/x.html"], "cannot write there"),
    ],
)
def test_view_bad_input_gives_one_line_and_status_2(capsys, extra, message):
    """Bad --exaggerate or --html: exit status 2 and one line, no server left behind."""
    code = main(["view", str(BOOM_URDF), "--q", *map(str, POSE), *extra])
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and err.count("\n") == 1 and message in err


def test_view_bad_pose_gives_one_line_and_status_2(capsys):
    """A pose outside the joint limits is refused as in `boomkit pose`."""
    code = main(["view", str(BOOM_URDF), "--q", "0", "95", "-5", "35", "--html", "x.html"])
    out, err = capsys.readouterr()
    assert code == 2 and "joint 'j1'" in err and err.count("\n") == 1


def test_no_chromium_needed_for_scene_geometry(boom):
    """The scene's bent links follow the core's centreline (checked without a browser)."""
    state = boom.pose(np.radians(POSE))
    scene = build_scene(boom, state, compensate(boom, state.q), exaggeration=1.0)
    link = scene.overlay("deflected").links[0]
    x = (np.arange(24) + 0.5) * boom.flex_links[0].length / 24
    points, _ = boom.centreline(state, "boom1", x)
    np.testing.assert_allclose(link.segments[:, :3, 3], points, atol=1e-12)


def test_third_party_meshes_found_with_package_dir_or_sticks_with_a_warning(
    browser, tmp_path, capsys, ur5_urdf, ur5_beams, robots_dir
):
    """UR5: package:// meshes load with --package-dir; without, simple shapes and a warning."""
    argv = [
        "view",
        str(ur5_urdf),
        "--beams",
        str(ur5_beams),
        "--q",
        "0",
        "-60",
        "60",
        "0",
        "0",
        "0",
    ]
    plain, meshed = tmp_path / "plain.html", tmp_path / "meshed.html"
    assert main([*argv, "--html", str(plain)]) == 0
    assert "drawing simple shapes instead" in capsys.readouterr().err
    assert main([*argv, "--html", str(meshed), "--package-dir", str(robots_dir.parents[1])]) == 0
    assert "warning" not in capsys.readouterr().err
    page, errors = open_scene(browser, plain.as_uri())
    assert page.evaluate(INSPECT, "rigid/visuals/stick_elbow_joint") is not None
    assert page.evaluate(INSPECT, "deflected/bent/forearm_link")["children"] == 24
    assert errors == []
    page.close()
    page, errors = open_scene(browser, meshed.as_uri())
    assert page.evaluate(INSPECT, "rigid/visuals/stick_elbow_joint") is None
    assert page.evaluate(INSPECT, "rigid/visuals/forearm_link_0") is not None
    page.close()


OBJ = """# a unit tetrahedron
v 0 0 0
v 1 0 0
v 0 1 0
v 0 0 1
f 1 2 3
f 1 2 4
f 1 3 4
f 2 3 4
"""


def _meshed_urdf(folder: Path, mesh: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "meshed.urdf"
    path.write_text(
        f"""<?xml version="1.0"?>
<robot name="meshed">
  <link name="base"><visual><geometry><mesh filename="{mesh}"/></geometry></visual></link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 -1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <link name="arm"><inertial><origin xyz="1 0 0"/><mass value="10"/>
    <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <beam EI="1e6"/></link>
  <joint name="tip_joint" type="fixed"><parent link="arm"/><child link="tip"/>
    <origin xyz="2 0 0"/></joint>
  <link name="tip"/>
</robot>
"""
    )
    return path


def test_meshes_outside_the_urdf_folder_are_not_read(tmp_path):
    """A mesh named by a path elsewhere is left out, with a warning; one beside the URDF is kept."""
    elsewhere = tmp_path / "elsewhere" / "private.obj"
    elsewhere.parent.mkdir()
    elsewhere.write_text(OBJ)
    (tmp_path / "robot").mkdir()
    (tmp_path / "robot" / "part.obj").write_text(OBJ)
    for mesh, kept in ((str(elsewhere), False), (str(tmp_path / "robot" / "part.obj"), True)):
        boom = boomkit.load(_meshed_urdf(tmp_path / "robot", mesh))
        viewer = Viewer(vis=object())  # type: ignore[arg-type]  # geometry only, no server
        if kept:
            visual = viewer._visual_model(boom)
        else:
            with pytest.warns(UserWarning, match="outside the URDF's folder"):
                visual = viewer._visual_model(boom)
        paths = [geom.meshPath for geom in visual.geometryObjects]
        assert (mesh in paths) == kept, paths


def test_without_compensation_no_green_is_drawn_and_the_legend_says_so(browser, boom, tmp_path):
    """`--method none`: no green boom or marker on top of the red one; the legend has no green."""
    from boomkit.viewer import label_lines

    path = tmp_path / "none.html"
    q = [str(v) for v in POSE]
    assert main(["view", str(BOOM_URDF), "--q", *q, "--method", "none", "--html", str(path)]) == 0
    page, errors = open_scene(browser, path.as_uri())
    inspect = lambda name: page.evaluate(INSPECT, name)  # noqa: E731
    assert inspect("deflected/bent/boom3/0")["color"] == COLORS["deflected"]
    assert inspect("compensated/bent/boom3/0") is None
    assert inspect("markers/compensated") is None
    assert errors == []
    page.close()
    state = boom.pose(np.radians(POSE))
    lines = label_lines(boom, build_scene(boom, state, compensate(boom, state.q, "none")))
    assert "green" not in " ".join(lines) and "no compensation" in lines[2]


def test_the_label_states_the_load_case_and_the_theory(boom):
    """The label says which loads and which statics the picture shows."""
    from boomkit.viewer import label_lines

    load = boomkit.Load(density=9000, payload=200, line_mass=29.5, wind_pressure=250)
    state = boom.pose(np.radians(POSE), load=load, theory="second-order")
    scene = build_scene(boom, state, compensate(boom, state.q, load=load, theory="second-order"))
    text = " ".join(label_lines(boom, scene))
    for part in ("density 9000 kg/m³", "payload 200 kg", "line mass 29.5 kg/m", "wind 250 Pa"):
        assert part in text
    assert "second-order statics" in text


def test_png_option_writes_a_picture_with_the_red_deflected_boom(browser, tmp_path):
    """`view --png` writes a whole PNG of the viewport in which the red deflected boom shows."""
    from PIL import Image

    path = tmp_path / "pose.png"
    q = [str(v) for v in POSE]
    # A process of its own, as a user runs it: Playwright's sync API refuses to nest
    # inside the module's browser session.
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "boomkit.cli",
            "view",
            str(BOOM_URDF),
            "--q",
            *q,
            "--png",
            str(path),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert f"wrote {path}" in done.stdout
    image = Image.open(path)
    assert image.format == "PNG" and image.size == (1280, 800)
    pixels = np.asarray(image.convert("RGB"), dtype=int)
    red = (pixels[..., 0] > pixels[..., 1] + 60) & (pixels[..., 0] > pixels[..., 2] + 60)
    green = (pixels[..., 1] > pixels[..., 0] + 40) & (pixels[..., 1] > pixels[..., 2] + 40)
    assert red.sum() > 200 and green.sum() > 200, (red.sum(), green.sum())
    assert list(tmp_path.iterdir()) == [path]


def test_sigterm_while_a_png_renders_leaves_no_scratch_folder(tmp_path, monkeypatch):
    """SIGTERM while Chromium renders `view --png`: status 130, no picture, no scratch left."""
    if not CHROMIUM.exists():
        (pytest.fail if os.environ.get("CI") else pytest.skip)(f"{CHROMIUM} not found")
    import shutil
    import tempfile

    # A short TMPDIR (where the picture's scratch folder goes): Chromium's profile holds
    # a Unix socket, whose path may not be longer than 107 bytes (pytest's are long).
    scratch = Path(tempfile.mkdtemp(prefix="bk-", dir="/tmp"))
    try:
        monkeypatch.setenv("TMPDIR", str(scratch))
        path = tmp_path / "pose.png"
        argv = [*BOOMKIT, "view", str(BOOM_URDF), "--q", *map(str, POSE), "--png", str(path)]
        with Command(argv) as process:
            # Chromium has started on its profile in the scratch folder: mid-render.
            process.wait_until(
                lambda: any(scratch.glob("boomkit-png-*/profile/*")), "Chromium's profile"
            )
            process.send(signal.SIGTERM)
            code = process.finish()  # also: no Chromium left holding the command's output
            err = process.text()
        assert code == 130 and said(err) == ["boomkit: interrupted"], err
        assert list(scratch.iterdir()) == [] and not path.exists()
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def test_png_renders_under_a_long_temporary_folder(tmp_path, monkeypatch):
    """A TMPDIR too long for Chromium's sockets: the picture's scratch goes to /tmp instead."""
    if not CHROMIUM.exists():
        (pytest.fail if os.environ.get("CI") else pytest.skip)(f"{CHROMIUM} not found")
    long = tmp_path / ("t" * 60)
    long.mkdir()
    monkeypatch.setenv("TMPDIR", str(long))
    path = tmp_path / "pose.png"
    argv = [*BOOMKIT, "view", str(BOOM_URDF), "--q", *map(str, POSE), "--png", str(path)]
    done = subprocess.run(argv, capture_output=True, text=True, timeout=PATIENCE * 2)
    assert done.returncode == 0 and f"wrote {path}" in done.stdout, done.stderr
    assert path.read_bytes().startswith(b"\x89PNG") and list(long.iterdir()) == []


def test_png_into_a_missing_folder_is_refused_before_any_work(capsys, tmp_path):
    """`--png` into a folder that does not exist: one line, status 2, nothing written."""
    q = [str(v) for v in POSE]
    target = tmp_path / "missing" / "pose.png"
    assert main(["view", str(BOOM_URDF), "--q", *q, "--png", str(target)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--png" in err[0] and "writable folder" in err[0]
    assert not target.parent.exists()


def test_front_view_looks_along_the_boom_plane_from_beyond_the_tip(boom):
    """`front`: the camera direction is horizontal, square to `side`, on the target's side."""
    state = boom.pose(np.radians((30.0, 5.0, -5.0, 35.0)))
    comp = compensate(boom, state.q, "none")
    side = build_scene(boom, state, comp, view="side").view_axis
    front = build_scene(boom, state, comp, view="front").view_axis
    assert abs(front[2]) < 1e-12 and abs(np.linalg.norm(front) - 1) < 1e-12
    assert abs(front @ side) < 1e-12
    assert front[:2] @ state.endpoint_rigid[:2] > 0


def test_unknown_view_is_refused(boom):
    """An unknown camera position raises a BoomkitError naming the valid ones."""
    state = boom.pose(np.radians(POSE))
    with pytest.raises(boomkit.BoomkitError, match="auto, side, front, top"):
        build_scene(boom, state, compensate(boom, state.q, "none"), view="below")


def test_front_view_sees_the_boom_plane_edge_on(browser, tmp_path):
    """From the front, sag moves the red endpoint up or down, and side wind moves it sideways."""
    path = tmp_path / "front.html"
    q = [str(v) for v in (30.0, 5.0, -5.0, 35.0)]
    assert main(["view", str(BOOM_URDF), "--q", *q, "--view", "front", "--html", str(path)]) == 0
    page, errors = open_scene(browser, path.as_uri())
    target = page.evaluate(INSPECT, "markers/target")["pixel"]
    deflected = page.evaluate(INSPECT, "markers/deflected")["pixel"]
    assert abs(deflected[0] - target[0]) < 2.0 < abs(deflected[1] - target[1])
    assert errors == []
    page.close()
    # Wind from the side pushes it out of the plane: now it moves sideways on screen.
    windy = tmp_path / "front_wind.html"
    argv = ["view", str(BOOM_URDF), "--q", *q, "--view", "front", "--html", str(windy)]
    assert main([*argv, "--wind-pressure", "250", "--wind-direction", "-0.5", "0.866", "0"]) == 0
    page, errors = open_scene(browser, windy.as_uri())
    target = page.evaluate(INSPECT, "markers/target")["pixel"]
    deflected = page.evaluate(INSPECT, "markers/deflected")["pixel"]
    assert abs(deflected[0] - target[0]) > 10.0, (target, deflected)
    assert errors == []
    page.close()


def test_rigid_reference_axis_is_drawn_over_the_green_boom(browser, html_file):
    """The rigid boom's axis and joints draw dark over everything, where green would hide them."""
    from PIL import Image

    page, errors = open_scene(browser, html_file.as_uri())
    probe = page.evaluate(
        """() => {
          const root = viewer.scene.getObjectByName("meshcat");
          let axis = null;
          root.traverse((o) => {
            if (!axis && o.isLineSegments && o.parent.name === "axis") axis = o;
          });
          const p = axis.geometry.attributes.position;
          const rect = viewer.renderer.domElement.getBoundingClientRect();
          const out = [];
          for (let k = 0; k + 1 < p.count; k += 2) {
            const a = axis.localToWorld(axis.position.clone().set(p.getX(k), p.getY(k), p.getZ(k)));
            const b = axis.localToWorld(
              axis.position.clone().set(p.getX(k + 1), p.getY(k + 1), p.getZ(k + 1)));
            const v = a.add(b).multiplyScalar(0.5).project(viewer.camera);
            const x = rect.left + (v.x + 1) / 2 * rect.width;
            out.push([x, rect.top + (1 - v.y) / 2 * rect.height]);
          }
          return {depthTest: axis.material.depthTest, pixels: out};
        }"""
    )
    assert probe["depthTest"] is False and len(probe["pixels"]) >= 3
    image = Image.open(io.BytesIO(page.screenshot())).convert("RGB")
    dark = 0
    for x, y in probe["pixels"]:
        patch = [
            image.getpixel((int(round(x)) + dx, int(round(y)) + dy))
            for dx in (-1, 0, 1)
            for dy in (-1, 0, 1)
        ]
        dark += any(max(px) < 90 for px in patch)
    assert dark == len(probe["pixels"]), probe["pixels"]
    assert page.evaluate(INSPECT, "rigid/reference/joints/2")["color"] == 0x303030
    assert errors == []
    page.close()


LABEL_TEXT_PX = """() => {
  const root = viewer.scene.getObjectByName("meshcat");
  let mesh = null;
  root.children.find((c) => c.name === "label").traverse((o) => {
    if (!mesh && o.geometry) mesh = o;
  });
  const w = mesh.geometry.parameters.width;
  const rect = viewer.renderer.domElement.getBoundingClientRect();
  const px = (x) => {
    const v = mesh.localToWorld(mesh.position.clone().set(x, 0, 0)).project(viewer.camera);
    return rect.left + (v.x + 1) / 2 * rect.width;
  };
  return {width: Math.abs(px(w / 2) - px(-w / 2)), texture: mesh.material.map.image.width};
}"""


@pytest.mark.parametrize(
    "urdf, q",
    [
        ("boom_24m_3r.urdf", (0.0, 5.0, -5.0, 35.0)),
        ("boom_52m_5rz.urdf", (30, 10, -10, 20, -10, 5)),
    ],
)
def test_label_text_is_legible_on_booms_of_any_size(browser, tmp_path, urdf, q):
    """The label's 44 px font renders at 14 px or more on a 24 m boom and a 52 m one alike."""
    path = tmp_path / "label.html"
    argv = ["view", str(BOOM_URDF.parent / urdf), "--q", *[str(v) for v in q], "--html", str(path)]
    assert main(argv) == 0
    page, errors = open_scene(browser, path.as_uri())
    label = page.evaluate(LABEL_TEXT_PX)
    assert 44 * label["width"] / label["texture"] >= 14, label
    assert label["width"] <= 1280, label
    assert errors == []
    page.close()


def test_auto_view_is_side_for_sag_and_not_side_for_a_strong_side_wind(boom):
    """`auto` picks the view in which the endpoint's deviation looks longest."""
    q = np.radians((30.0, 5.0, -5.0, 35.0))
    calm = boom.pose(q)
    scene = build_scene(boom, calm, compensate(boom, calm.q, "none"))
    side = build_scene(boom, calm, compensate(boom, calm.q, "none"), view="side")
    assert scene.view == "side" and np.allclose(scene.view_axis, side.view_axis)
    wind = boomkit.Load(wind_pressure=2000.0, wind_direction=(-0.5, np.sqrt(3) / 2, 0.0))
    windy = boom.pose(q, load=wind)
    shift = windy.endpoint_deflected - windy.endpoint_rigid
    comp = compensate(boom, windy.q, "none", load=wind)
    chosen = build_scene(boom, windy, comp)
    seen = lambda a: np.linalg.norm(shift - (shift @ a) * a)  # noqa: E731
    axis = np.vstack([windy.oMi_rigid[1:, :3, 3], windy.endpoint_rigid])
    for view in ("side", "front", "top"):
        other = build_scene(boom, windy, comp, view=view).view_axis
        if span_shown(axis, other) >= MIN_SPAN_SHOWN:  # of the views that show the boom
            assert seen(chosen.view_axis) >= seen(other)
    assert chosen.view != "side"


def test_top_view_shows_side_wind_sideways_and_the_boom_reaching_up(browser, tmp_path):
    """From above, the boom reaches up the screen and side wind moves its endpoint across."""
    path = tmp_path / "top.html"
    q = [str(v) for v in (30.0, 5.0, -5.0, 35.0)]
    argv = ["view", str(BOOM_URDF), "--q", *q, "--view", "top", "--html", str(path)]
    assert main([*argv, "--wind-pressure", "250", "--wind-direction", "-0.5", "0.866", "0"]) == 0
    page, errors = open_scene(browser, path.as_uri())
    target = page.evaluate(INSPECT, "markers/target")["pixel"]
    deflected = page.evaluate(INSPECT, "markers/deflected")["pixel"]
    base = page.evaluate(INSPECT, "rigid/reference/joints/1")["pixel"]
    assert base[1] - target[1] > 150, (base, target)
    assert abs(deflected[0] - target[0]) > 10.0, (target, deflected)
    assert errors == []
    page.close()


def test_view_path_animates_the_trajectory_over_its_polyline(browser, boom, tmp_path):
    """`view --path`: one keyframe per sample, the polyline drawn, green on each sample."""
    waypoints = tmp_path / "w.csv"
    waypoints.write_text("x,y,z\n15,0,8\n15,1,8\n")
    traj = tmp_path / "t.csv"
    assert main(["path", str(BOOM_URDF), "--waypoints", str(waypoints), "--step", "0.5",
                 "-o", str(traj)]) == 0  # fmt: skip
    page_file = tmp_path / "path.html"
    assert main(["view", str(BOOM_URDF), "--path", str(traj), "--html", str(page_file)]) == 0
    page, errors = open_scene(browser, page_file.as_uri(), expect="poses/2/markers/compensated")
    line = page.evaluate(
        f"""() => {{
          const node = ({FIND})("path");
          let geometry = null;
          node.traverse((o) => {{ if (!geometry && o.geometry) geometry = o.geometry; }});
          return Array.from(geometry.attributes.position.array);
        }}"""
    )
    samples = np.array([[15.0, 0.0, 8.0], [15.0, 0.5, 8.0], [15.0, 1.0, 8.0]])
    np.testing.assert_allclose(np.reshape(line, (-1, 3)), samples, atol=1e-6)
    for k, sample in enumerate(samples):
        local = np.array(page.evaluate(INSPECT, f"poses/{k}/markers/compensated")["local"])
        np.testing.assert_allclose(local, sample, atol=1e-3)  # on target, even ×20
        red = np.array(page.evaluate(INSPECT, f"poses/{k}/markers/deflected")["local"])
        assert sample[2] - red[2] > 1.0  # the rigid IK's miss, exaggerated
    assert page.evaluate("() => viewer.animator.actions.length") > 0
    assert errors == []
    page.close()


def test_view_path_refuses_a_file_that_is_no_trajectory(capsys, tmp_path):
    """A CSV without a trajectory's columns: one line, status 2."""
    bad = tmp_path / "t.csv"
    bad.write_text("x,y,z\n1,2,3\n")
    assert main(["view", str(BOOM_URDF), "--path", str(bad), "--no-browser"]) == 2
    err = capsys.readouterr().err
    assert "expected a trajectory written by `boomkit path`" in err


@pytest.mark.parametrize("gib", [16, 64])
def test_png_under_an_address_space_limit_is_refused_not_hung(browser, tmp_path, gib):
    """`view --png` under `ulimit -v` too low for Chromium: one line naming the limit, status 2."""
    import resource

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (gib * 2**30, resource.RLIM_INFINITY))

    path = tmp_path / "pose.png"
    q = [str(v) for v in POSE]
    process = subprocess.Popen(
        [*BOOMKIT, "view", str(BOOM_URDF), "--q", *q, "--png", str(path)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=limit,
        start_new_session=True,
    )
    try:
        out, err = process.communicate(timeout=PATIENCE + 30)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGKILL)
        process.wait()
    lines = err.strip().splitlines()
    assert process.returncode == 2 and out == "", (process.returncode, out, err)
    assert len(lines) == 1 and "ulimit -v" in lines[0] and f"{gib} GiB" in lines[0], lines
    assert not path.exists()


@pytest.fixture(scope="module")
def trajectories(tmp_path_factory):
    """Short paths of the 24 m boom (with concrete in the line) and of the 36 m boom."""
    folder = tmp_path_factory.mktemp("paths")
    waypoints = folder / "w.csv"
    waypoints.write_text("x,y,z\n15,0,8\n15,1,8\n")
    out = {}
    for name, extra in (("24", ["--line-mass", "29.5"]), ("36", [])):
        out[name] = folder / f"t{name}.csv"
        argv = [
            "path",
            str(BOOM_URDF.parent / f"boom_{name}m_{'3r' if name == '24' else '4r'}.urdf"),
        ]
        argv += ["--waypoints", str(waypoints), "--step", "0.5", *extra, "-o", str(out[name])]
        assert main(argv) == 0
    return out


def test_view_path_refuses_another_booms_trajectory(capsys, tmp_path, trajectories):
    """The 36 m boom's five joints are not drawn on the 24 m boom's four: one line, status 2."""
    capsys.readouterr()
    html = tmp_path / "v.html"
    argv = ["view", str(BOOM_URDF), "--path", str(trajectories["36"]), "--html", str(html)]
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1, captured.err
    assert "5 joint(s)" in captured.err and "4 joints (slew, j1, j2, j3)" in captured.err
    assert not html.exists()
    # Same count, other names (the file says which joints it is for): refused too.
    renamed = tmp_path / "renamed.csv"
    renamed.write_text(trajectories["24"].read_text().replace("slew|j1|j2|j3", "a|b|c|d"))
    assert main(["view", str(BOOM_URDF), "--path", str(renamed), "--html", str(html)]) == 2
    assert "joints a, b, c, d" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("options", "said"),
    [
        ([], "line_mass_kg_m 29.5 (drawn with 0)"),
        (["--line-mass", "29.5", "--theory", "second-order"], "--theory linear"),
        (["--line-mass", "29.5"], None),
    ],
)
def test_view_path_warns_when_drawn_under_other_loads(
    capsys, tmp_path, trajectories, options, said
):
    """Other load options or theory than the path's: drawn, with one line of warning."""
    capsys.readouterr()
    html = tmp_path / "v.html"
    argv = ["view", str(BOOM_URDF), "--path", str(trajectories["24"]), "--html", str(html)]
    assert main([*argv, *options]) == 0
    err = capsys.readouterr().err
    if said is None:
        assert err == ""
    else:
        assert err.count("\n") == 1 and err.startswith("boomkit: warning: ") and said in err, err


def test_view_path_reads_a_trajectory_written_before_it_said_its_origin(tmp_path, trajectories):
    """An older trajectory (no boom, joints, theory or load columns) is read as it is."""
    import csv
    import warnings

    from boomkit.targets import ORIGIN_COLUMNS, read_trajectory

    rows = list(csv.reader(trajectories["24"].open()))
    keep = rows[0].index(ORIGIN_COLUMNS[0])
    old = tmp_path / "old.csv"
    old.write_text("".join(",".join(r[:keep]) + "\n" for r in rows))
    boom = boomkit.load(BOOM_URDF)
    angular = np.ones(4, dtype=bool)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        samples, q, rigid = read_trajectory(
            old, boom.joint_names, angular, boomkit.Load(), "linear"
        )
    assert samples.shape == (3, 3) and q.shape == rigid.shape == (3, 4)


@pytest.mark.parametrize(
    ("browser_path", "said"),
    [
        ("/nonexistent", "BOOMKIT_CHROMIUM=/nonexistent: no such executable"),
        ("/bin/false", "the browser at BOOMKIT_CHROMIUM (/bin/false) exited at once with status 1"),
    ],
)
def test_a_browser_named_in_boomkit_chromium_is_used_or_refused(
    capsys, monkeypatch, tmp_path, browser_path, said
):
    """BOOMKIT_CHROMIUM is never silently replaced by the system's Chromium."""
    pytest.importorskip("playwright")
    monkeypatch.setenv("BOOMKIT_CHROMIUM", browser_path)
    png = tmp_path / "v.png"
    argv = ["view", str(BOOM_URDF), "--q", "0", "5", "-5", "35", "--png", str(png)]
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1 and said in captured.err
    assert not png.exists()


# -- views that never come out empty (issue 22) -------------------------------------------

OTHER = (0.0, 53.0, -73.0, -49.0)
WIND = ["--wind-pressure", "250", "--wind-direction", "-0.5", "0.866", "0"]

#: Holds every animation frame until released: the page's first frame is then whatever
#: the test makes it (a slow machine's first frame is the animation's end).
HOLD_FRAMES = """
window.__held = [];
window.__raf = window.requestAnimationFrame.bind(window);
window.requestAnimationFrame = (cb) => { window.__held.push(cb); return 0; };
window.__release = () => {
  window.requestAnimationFrame = window.__raf;
  for (const cb of window.__held.splice(0)) window.__raf(cb);
};
"""


def _coloured(png: bytes) -> dict[str, np.ndarray]:
    """Masks of the red, green and blue (path, target) pixels of a picture."""
    from PIL import Image

    px = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=int)
    r, g, b = px[..., 0], px[..., 1], px[..., 2]
    return {
        "red": (r > g + 60) & (r > b + 60),
        "green": (g > r + 40) & (g > b + 40),
        # The path's and the target's blue (0x1F5FD0), not the sky's paler gradient.
        "blue": (b > r + 120) & (b > g + 60) & (g > 60),
        "white": (r > 240) & (g > 240) & (b > 240),  # the label
    }


def _near(mask: np.ndarray, pixel, radius: int) -> int:
    x, y = (int(round(v)) for v in pixel)
    return int(mask[max(y - radius, 0) : y + radius + 1, max(x - radius, 0) : x + radius + 1].sum())


@pytest.mark.parametrize("kind", ["poses", "path"])
def test_animation_shows_a_boom_at_its_end_and_its_start(browser, tmp_path, trajectories, kind):
    """Seeked to its end as its very first frame (a slow page), then to 0: a boom either way.

    three.js writes an animated value only when it changed since it last wrote one; a
    pose hidden outside the animation stayed hidden at the end and the scene was empty.
    """
    path = tmp_path / "anim.html"
    argv = ["view", str(BOOM_URDF), "--html", str(path)]
    if kind == "poses":
        argv += ["--q", *map(str, POSE), "--q", *map(str, OTHER)]
    else:
        argv += ["--path", str(trajectories["24"]), "--line-mass", "29.5"]
    assert main(argv) == 0
    page = browser.new_page()
    page.add_init_script(HOLD_FRAMES)
    page.goto(path.as_uri(), timeout=TIMEOUT_MS)
    # Every wait polled by a timer: Playwright's default polls on animation frames.
    page.wait_for_function("() => window.viewer && viewer.animator.actions.length > 0", polling=100)
    n = page.evaluate("() => viewer.animator.actions.length")
    visible = lambda: [page.evaluate(INSPECT, f"poses/{k}")["visible"] for k in range(n)]  # noqa: E731
    end_time = "() => { viewer.animator.pause(); viewer.animator.seek(viewer.animator.duration); }"
    page.evaluate(end_time)
    assert visible() == [k == n - 1 for k in range(n)]
    page.evaluate("() => { viewer.set_dirty(); window.__release(); }")
    page.wait_for_function("() => viewer.needs_render === false", polling=100)
    page.wait_for_timeout(300)
    end = _coloured(page.screenshot())
    assert end["red"].sum() > 200 and end["green"].sum() > 200 and end["white"].sum() > 5000
    page.evaluate("() => viewer.animator.seek(0)")
    assert visible() == [k == 0 for k in range(n)]
    page.wait_for_function("() => viewer.needs_render === false", polling=100)
    page.wait_for_timeout(300)
    start = _coloured(page.screenshot())
    assert start["red"].sum() > 200 and start["green"].sum() > 200
    page.close()


def _png_page(monkeypatch, argv: list[str]) -> str:
    """The page `boomkit view … --png` renders (captured in this process, not rendered)."""
    import boomkit.snapshot

    pages: list[str] = []
    monkeypatch.setattr(boomkit.snapshot, "render_png", lambda html: pages.append(html) or b"png")
    assert main(argv) == 0
    assert len(pages) == 1
    return pages[0]


def test_png_of_several_poses_draws_one_pose_the_first_or_the_keyframe(
    browser, boom, tmp_path, monkeypatch
):
    """--png of two --q poses: the first one alone, still (no animation); --keyframe 1 the other."""
    argv = ["view", str(BOOM_URDF), "--q", *map(str, POSE), "--q", *map(str, OTHER)]
    for keyframe, q in ((None, POSE), (1, OTHER), (-2, POSE)):
        extra = [] if keyframe is None else ["--keyframe", str(keyframe)]
        html = tmp_path / f"png{keyframe}.html"
        html.write_text(_png_page(monkeypatch, [*argv, *extra, "--png", str(tmp_path / "x.png")]))
        page, errors = open_scene(browser, html.as_uri())
        assert page.evaluate("() => viewer.animator.actions.length") == 0
        assert page.evaluate(INSPECT, "poses") is None
        state = boom.pose(np.radians(q))
        shown = state.endpoint_rigid + K * (state.endpoint_deflected - state.endpoint_rigid)
        local = np.array(page.evaluate(INSPECT, "markers/deflected")["local"])
        np.testing.assert_allclose(local, shown, atol=1e-3)
        colours = _coloured(page.screenshot())
        assert colours["red"].sum() > 200 and colours["green"].sum() > 200
        assert colours["white"].sum() > 5000  # the label
        assert errors == []
        page.close()


def test_png_of_a_path_is_one_light_scene_on_the_whole_polyline(
    browser, tmp_path, monkeypatch, trajectories
):
    """--png of a path: the polyline and the boom at one sample, as light as one pose."""
    traj = str(trajectories["24"])
    argv = ["view", str(BOOM_URDF), "--path", traj, "--line-mass", "29.5"]
    animated = tmp_path / "anim.html"
    assert main([*argv, "--html", str(animated)]) == 0
    pose_argv = ["view", str(BOOM_URDF), "--q", *map(str, POSE), "--png", str(tmp_path / "p.png")]
    pose = _png_page(monkeypatch, pose_argv)
    for keyframe in ("0", "-1"):
        page_text = _png_page(
            monkeypatch, [*argv, "--keyframe", keyframe, "--png", str(tmp_path / "x.png")]
        )
        # One boom, not three: the animation's weight is what timed out at 118 samples.
        assert len(page_text) < 1.2 * len(pose) < animated.stat().st_size, len(page_text)
        html = tmp_path / f"path{keyframe}.html"
        html.write_text(page_text)
        page, errors = open_scene(browser, html.as_uri(), expect="markers/compensated")
        assert page.evaluate(INSPECT, "path") is not None
        sample = np.array([[15.0, 0.0, 8.0], [15.0, 1.0, 8.0]][int(keyframe)])
        local = np.array(page.evaluate(INSPECT, "markers/compensated")["local"])
        np.testing.assert_allclose(local, sample, atol=1e-3)
        assert errors == []
        page.close()


def test_png_of_a_path_renders_the_polyline_and_the_last_sample(tmp_path, trajectories):
    """`view --path … --keyframe -1 --png`, as a user runs it: the boom, the label, the path."""
    if not CHROMIUM.exists():
        (pytest.fail if os.environ.get("CI") else pytest.skip)(f"{CHROMIUM} not found")
    path = tmp_path / "path.png"
    argv = [*BOOMKIT, "view", str(BOOM_URDF), "--path", str(trajectories["24"])]
    argv += ["--line-mass", "29.5", "--keyframe", "-1", "--png", str(path)]
    done = subprocess.run(argv, capture_output=True, text=True, timeout=PATIENCE * 2)
    assert done.returncode == 0 and done.stdout == f"wrote {path}\n", done.stderr
    colours = _coloured(path.read_bytes())
    for colour, least in (("red", 200), ("green", 200), ("blue", 30), ("white", 5000)):
        assert colours[colour].sum() > least, (colour, colours[colour].sum())


def test_render_allowance_grows_with_the_scene_and_a_slow_render_says_why(tmp_path):
    """The allowance is a base and so much per MB; running out names the wait, size, allowance."""
    from boomkit.snapshot import RENDER_BASE_S, RENDER_PER_MB_S, render_allowance

    small, small_mb = render_allowance("x" * 1_000_000)
    large, large_mb = render_allowance("x" * 10_000_000)
    assert small >= RENDER_BASE_S and large - small == pytest.approx(RENDER_PER_MB_S * 9.0)
    assert large_mb == pytest.approx(small_mb + 9.0)
    if not CHROMIUM.exists():
        (pytest.fail if os.environ.get("CI") else pytest.skip)(f"{CHROMIUM} not found")
    html = tmp_path / "slow.html"
    # A page that never finishes its first frame (no meshcat viewer in it).
    html.write_text("<html><body>" + "<!-- scene -->" * 100_000 + "</body></html>")
    script = (
        "import sys; from pathlib import Path; from boomkit.errors import BoomkitError\n"
        "from boomkit.snapshot import render_png\n"
        "try: render_png(Path(sys.argv[1]).read_text(), allowance_s=1.0)\n"
        "except BoomkitError as exc: print(exc)\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script, str(html)], capture_output=True, text=True, timeout=120
    )
    said_ = done.stdout.strip()
    # Waiting for the frame that never comes, or (on a busy machine) for the page still.
    assert re.search(
        r"rendered too slowly: still waiting for (the first frame to be drawn|the page to "
        r"load .*) after \d+\.\d s, the allowance for a scene of 0\.5 MB \(1 s: as given\)",
        said_,
    ), said_


def test_auto_view_never_sees_the_boom_end_on_with_a_side_wind(boom):
    """Side wind on a stretched-out boom: not the front view (a line), half its length shown."""
    q = np.radians((30.0, 5.0, -5.0, 35.0))
    wind = boomkit.Load(wind_pressure=250.0, wind_direction=(-0.5, 0.866, 0.0))
    state = boom.pose(q, load=wind)
    comp = compensate(boom, q, "none", load=wind)
    axis = np.vstack([state.oMi_rigid[1:, :3, 3], state.endpoint_rigid])
    front = build_scene(boom, state, comp, view="front")
    assert span_shown(axis, front.view_axis) < MIN_SPAN_SHOWN  # what was chosen before
    chosen = build_scene(boom, state, comp)
    assert span_shown(axis, chosen.view_axis) >= MIN_SPAN_SHOWN, chosen.view
    # Projected end to end as well: the boom's reach on screen is at least half its own.
    reach = state.endpoint_rigid - state.oMi_rigid[1, :3, 3]
    on_screen = reach - (reach @ chosen.view_axis) * chosen.view_axis
    assert np.linalg.norm(on_screen) >= 0.5 * np.linalg.norm(reach)


def test_auto_view_shows_half_the_boom_whatever_the_pose_and_wind(boom):
    """Over poses and wind directions: `auto` shows ≥ half the boom whenever a view can."""
    from hypothesis import given, settings
    from hypothesis import strategies as st

    low, high = boom.model.lowerPositionLimit, boom.model.upperPositionLimit

    @settings(max_examples=15, deadline=None, derandomize=True)
    @given(
        st.lists(st.floats(0.0, 1.0), min_size=4, max_size=4),
        st.floats(0.0, 2 * np.pi),
    )
    def check(share, heading):
        q = low + np.array(share) * (high - low)
        blowing = (np.cos(heading), np.sin(heading), 0.0)
        wind = boomkit.Load(wind_pressure=400.0, wind_direction=blowing)
        state = boom.pose(q, load=wind)
        comp = compensate(boom, q, "none", load=wind, allow_outside_limits=True)
        axis = np.vstack([state.oMi_rigid[1:, :3, 3], state.endpoint_rigid])
        spans = [span_shown(axis, build_scene(boom, state, comp, view=v).view_axis)
                 for v in ("side", "front", "top")]  # fmt: skip
        chosen = span_shown(axis, build_scene(boom, state, comp).view_axis)
        assert chosen >= min(MIN_SPAN_SHOWN, max(spans)) - 1e-12

    check()


def test_target_is_drawn_where_the_bent_endpoint_at_the_reach_command_is(browser, boom, tmp_path):
    """`reach --view FILE.html` and `view --q COMMAND --target`: ring on the red endpoint."""
    target = ["15", "0", "8"]
    result = boom.reach(np.array([15.0, 0.0, 8.0]))
    command = [f"{v:.10f}" for v in np.degrees(result.q_command)]
    pages = {"reach": tmp_path / "reach.html", "view": tmp_path / "view.html"}
    argv = ["reach", str(BOOM_URDF), "--target", *target, "--view", str(pages["reach"])]
    assert main(argv) == 0
    argv = ["view", str(BOOM_URDF), "--q", *command, "--target", *target]
    assert main([*argv, "--html", str(pages["view"])]) == 0
    for name, page_file in pages.items():
        page, errors = open_scene(browser, page_file.as_uri())
        ring = page.evaluate(INSPECT, "markers/target")
        red = page.evaluate(INSPECT, "markers/deflected")
        assert page.evaluate(INSPECT, "markers/compensated") is None  # at the command: no green
        assert np.hypot(*np.subtract(ring["pixel"], red["pixel"])) < 3.0, (name, ring, red)
        # The rigid endpoint at the command is ~95 mm × 20 away: not where the ring is.
        rigid = boom.pose(result.q_command).endpoint_rigid
        assert np.linalg.norm(np.array(ring["local"]) - rigid) > 1.0
        colours = _coloured(page.screenshot())
        assert _near(colours["red"], red["pixel"], 4) > 10
        assert _near(colours["blue"], ring["pixel"], 30) > 20, name  # the ring and cross hairs
        assert errors == []
        page.close()


def test_reach_view_writes_a_picture_with_the_target(tmp_path):
    """`reach … --view FILE.png`: the answer as usual on stdout, then the picture."""
    if not CHROMIUM.exists():
        (pytest.fail if os.environ.get("CI") else pytest.skip)(f"{CHROMIUM} not found")
    path = tmp_path / "reach.png"
    argv = [*BOOMKIT, "reach", str(BOOM_URDF), "--target", "15", "0", "8", "--view", str(path)]
    done = subprocess.run(argv, capture_output=True, text=True, timeout=PATIENCE * 2)
    assert done.returncode == 0, done.stderr
    assert "residual of the deflected endpoint" in done.stdout
    assert done.stdout.endswith(f"wrote {path}\n")
    colours = _coloured(path.read_bytes())
    assert colours["red"].sum() > 200 and colours["blue"].sum() > 20
    assert colours["green"].sum() < 50  # the bent boom at the command only


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--q", *map(str, POSE), "--keyframe", "1"], "--keyframe 1: the view has 1 pose(s)"),
        (["--q", *map(str, POSE), "--q", *map(str, OTHER), "--keyframe", "-3"], "-2 to -1"),
        (["--q", *map(str, POSE), "--target", "15", "0", "8", "--method", "exact"],
         "--method exact does not apply"),
    ],
)  # fmt: skip
def test_view_keyframe_and_target_bad_input(capsys, tmp_path, argv, message):
    """A keyframe out of range, --target with a compensation: one line, status 2."""
    html = tmp_path / "v.html"
    assert main(["view", str(BOOM_URDF), *argv, "--html", str(html)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and message in err, err
    assert not html.exists()


def test_view_target_with_a_path_and_reach_view_of_another_kind_are_refused(
    capsys, tmp_path, trajectories
):
    """--target with --path, or reach --view to a .txt: one line, status 2, nothing written."""
    argv = ["view", str(BOOM_URDF), "--path", str(trajectories["24"]), "--target", "1", "2", "3"]
    assert main([*argv, "--no-browser"]) == 2
    assert "--target goes with --q" in capsys.readouterr().err
    bad = tmp_path / "v.txt"
    argv = ["reach", str(BOOM_URDF), "--target", "15", "0", "8", "--view", str(bad)]
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and ".html or .png" in err and not bad.exists()
