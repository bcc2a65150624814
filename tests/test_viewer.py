"""The browser viewer (issue 7): scene, arrows, playback, serving, and a real headless Chromium."""

import io
import os
import selectors
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import umsgpack

from prlle_pin.app.viewer import (
    ARROW_HEAD_LENGTH,
    CHILD_COLOR,
    EXO_COLOR,
    MeshcatServer,
    Viewer,
    params_from_result,
)
from prlle_pin.errors import ParameterError, PortInUseError, PrlleError
from prlle_pin.model.urdf import build_urdf
from prlle_pin.naming import BRACE_NAMES, JOINTS, SIDES
from prlle_pin.sim.passive import simulate_passive
from prlle_pin.sim.result import SimulationResult

from .conftest import params_for

CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")
#: Canvas pixel variance (mean over R, G, B) above which a screenshot shows the model: measured
#: 0 for a blank page or meshcat's empty scene, ~90 for the ground grid alone, ~800 with the model.
BLANK_VARIANCE = 200.0
VIEW = [sys.executable, "-m", "prlle_pin", "view"]  # `python -m prlle_pin`, as a user runs it


# -- helpers ---------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def params():
    return params_for("plle-sim")


@pytest.fixture(scope="module")
def viewer(params):
    with Viewer(params, port=0, force_scale=0.01) as v:
        yield v


@pytest.fixture(scope="module")
def coupled_dir(params, tmp_path_factory):
    out = tmp_path_factory.mktemp("coupled") / "run"
    simulate_passive(params, plant="coupled", duration=3.0).save(out)
    return out


@pytest.fixture(scope="module")
def lumped(params):
    return simulate_passive(params, plant="lumped", duration=1.0)


def _node(viewer, path):
    from meshcat.servers.tree import find_node  # imported by the viewer first, quietly

    return find_node(viewer.server.bridge.tree, [p for p in path.split("/") if p])


def _matrix(viewer, path):
    data = umsgpack.unpackb(_node(viewer, path).transform)
    return np.array(data["matrix"], dtype=float).reshape(4, 4).T  # meshcat sends column-major


def _visible(viewer, path):
    props = [umsgpack.unpackb(p) for p in _node(viewer, path).properties]
    values = [p["value"] for p in props if p["property"] == "visible"]
    return values[-1] if values else True


def _color(viewer, path):
    data = umsgpack.unpackb(_node(viewer, path).object)
    return data["object"]["materials"][0]["color"]


def _rgb_int(c):
    return (int(c[0] * 255) << 16) + (int(c[1] * 255) << 8) + int(c[2] * 255)


def _geometry(params):
    urdf = build_urdf(params, "coupled")
    model = pin.buildModelFromXML(urdf)
    geoms = pin.buildGeomFromUrdfString(model, urdf, pin.GeometryType.VISUAL)
    return model, geoms


def _full_q(model, q_exo, q_child):
    full = pin.neutral(model)
    for k, (side, joint) in enumerate((s, j) for s in SIDES for j in JOINTS):
        full[model.idx_qs[model.getJointId(f"{side}_exo_{joint}")]] = q_exo[k]
        full[model.idx_qs[model.getJointId(f"{side}_child_{joint}")]] = q_child[k]
    return full


def _placement(params, q_exo, q_child, name):
    model, geoms = _geometry(params)
    data, gdata = model.createData(), geoms.createData()
    pin.forwardKinematics(model, data, _full_q(model, q_exo, q_child))
    pin.updateGeometryPlacements(model, data, geoms, gdata)
    return gdata.oMg[geoms.getGeometryId(name)].homogeneous


def _arrow(viewer, name):
    """Origin, unit direction and length [m] of a drawn arrow."""
    base = f"/meshcat/brace_forces/{name}"
    group, shaft, head = (_matrix(viewer, p) for p in (base, f"{base}/shaft", f"{base}/head"))
    head_scale = np.linalg.norm(head[:3, 0])
    tip = head[1, 3] + head_scale * ARROW_HEAD_LENGTH / 2.0
    # the shaft spans [0, shaft length] and the head ends at the tip, along the arrow's +y
    assert shaft[1, 3] == pytest.approx(np.linalg.norm(shaft[:3, 1]) / 2.0, abs=1e-6)
    return group[:3, 3], group[:3, 1], tip


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _read_url(proc, deadline):
    """The URL the server prints as its first stdout line."""
    sel = selectors.DefaultSelector()
    sel.register(proc.stdout, selectors.EVENT_READ)
    buf = b""
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            break
        if sel.select(timeout=0.5):
            chunk = os.read(proc.stdout.fileno(), 4096)
            if not chunk:
                break
            buf += chunk
            if b"\n" in buf:
                return buf.split(b"\n", 1)[0].decode().strip()
    raise AssertionError(f"the viewer printed no URL (exit {proc.poll()}, stdout {buf!r})")


def _reap(proc, err):
    """Kill the server if it still runs; return what it wrote to stderr (file ``err``)."""
    if proc.poll() is None:
        proc.kill()
        proc.wait()
    err.seek(0)
    text = err.read().decode()
    err.close()
    return text


def _stop(proc, timeout=20.0):
    """Ctrl-C the server; return its exit status."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
            raise AssertionError("the viewer did not stop within 20 s of Ctrl-C") from None
    return proc.returncode


# -- scene -----------------------------------------------------------------------------------


def test_scene_holds_child_and_exoskeleton_objects(viewer, params):
    """Every child visual of the coupled URDF is under /meshcat/child, every exoskeleton one under /meshcat/exoskeleton, beside the ground grid and six arrows."""
    _, geoms = _geometry(params)
    names = [g.name for g in geoms.geometryObjects]
    child = {f"/meshcat/child/visuals/{n}" for n in names if "_child_" in n}
    exo = {f"/meshcat/exoskeleton/visuals/{n}" for n in names if "_exo_" in n}
    objects = set(viewer.scene_objects())
    assert len(child) == 6 and len(exo) == 20
    assert {p for p in objects if p.startswith("/meshcat/child/")} == child
    assert {p for p in objects if p.startswith("/meshcat/exoskeleton/")} == exo
    assert {"/meshcat/ground/minor", "/meshcat/ground/major"} <= objects
    for side in SIDES:
        for brace in BRACE_NAMES:
            assert f"/meshcat/brace_forces/{side}_{brace}/shaft" in objects
            assert f"/meshcat/brace_forces/{side}_{brace}/head" in objects


def test_child_and_exoskeleton_have_distinct_colours(viewer):
    """All child objects share the child colour, all exoskeleton objects the exoskeleton colour, and the two differ."""
    objects = viewer.scene_objects()
    child = {_color(viewer, p) for p in objects if p.startswith("/meshcat/child/")}
    exo = {_color(viewer, p) for p in objects if p.startswith("/meshcat/exoskeleton/")}
    assert child == {_rgb_int(CHILD_COLOR)}
    assert exo == {_rgb_int(EXO_COLOR)}
    assert child != exo


def test_still_pose_places_each_tree_by_its_own_joint_vector(viewer, params):
    """show_pose(q, q_child) puts the exoskeleton at q and the child at q_child by forward kinematics; q_child defaults to q."""
    rng = np.random.default_rng(7)
    q = rng.uniform(-0.5, 0.5, 10)
    q_child = q + rng.uniform(-0.2, 0.2, 10)
    viewer.show_pose(q, q_child)
    for path, name in (
        ("/meshcat/exoskeleton/visuals/left_exo_shank_1", "left_exo_shank_1"),
        ("/meshcat/child/visuals/right_child_foot_0", "right_child_foot_0"),
    ):
        expected = _placement(params, q, q_child, name)
        np.testing.assert_allclose(_matrix(viewer, path), expected, atol=1e-6)
    viewer.show_pose(q)
    expected = _placement(params, q, q, "right_child_foot_0")
    np.testing.assert_allclose(
        _matrix(viewer, "/meshcat/child/visuals/right_child_foot_0"), expected, atol=1e-6
    )


def test_show_pose_rejects_a_wrong_joint_vector(viewer):
    """A joint vector that is not 10 finite angles is a ParameterError naming q."""
    with pytest.raises(ParameterError, match="q"):
        viewer.show_pose(np.zeros(5))
    with pytest.raises(ParameterError, match="q_child"):
        viewer.show_pose(np.zeros(10), np.full(10, np.nan))


def test_arrow_length_is_proportional_to_force(viewer, params):
    """Each arrow starts at its child brace frame, points along the force and is force_scale·|f| long, below the head length too."""
    forces = np.zeros((2, 3, 3))
    forces[0, 0] = [10.0, 0.0, 0.0]  # right thigh, 10 N
    forces[0, 1] = [0.0, -20.0, 0.0]  # right shank, 20 N
    forces[1, 2] = [3.0, 4.0, 12.0]  # left foot, 13 N
    forces[1, 0] = [0.0, 1.0, 1.0]  # left thigh, √2 N: shorter than the head
    q = np.linspace(-0.3, 0.3, 10)
    viewer.show_pose(q, forces=forces)
    assert _visible(viewer, "/meshcat/brace_forces") is True
    model, _ = _geometry(params)
    data = model.createData()
    pin.framesForwardKinematics(model, data, _full_q(model, q, q))
    lengths = {}
    for s, side in enumerate(SIDES):
        for b, brace in enumerate(BRACE_NAMES):
            origin, direction, length = _arrow(viewer, f"{side}_{brace}")
            frame = data.oMf[model.getFrameId(f"{side}_child_{brace}_brace")]
            f = forces[s, b]
            lengths[(side, brace)] = length
            assert length == pytest.approx(0.01 * np.linalg.norm(f), abs=1e-5)
            np.testing.assert_allclose(origin, frame.translation, atol=1e-9)
            if np.linalg.norm(f) > 0:
                np.testing.assert_allclose(
                    direction, frame.rotation @ f / np.linalg.norm(f), atol=1e-9
                )
    assert lengths[("right", "shank")] == pytest.approx(2 * lengths[("right", "thigh")])
    assert lengths[("left", "thigh")] < ARROW_HEAD_LENGTH


def test_arrows_are_hidden_without_forces(viewer):
    """A pose drawn without brace forces hides the arrow group."""
    viewer.show_pose(np.zeros(10))
    assert _visible(viewer, "/meshcat/brace_forces") is False


# -- playback --------------------------------------------------------------------------------


def _clips(viewer):
    data = umsgpack.unpackb(_node(viewer, "/").animation)
    return data, {a["path"]: a["clip"] for a in data["animations"]}


def _track(clip, name):
    return next(t for t in clip["tracks"] if t["name"] == "." + name)


def test_play_sends_the_run_as_an_animation_at_the_chosen_speed(viewer, params, coupled_dir):
    """play() animates every child and exoskeleton object and arrow at 30 frames per wall second; at speed 2 frame k shows the run at t = 2k/30."""
    result = SimulationResult.load(coupled_dir)
    assert viewer.play(result, speed=1.0) == pytest.approx(3.0)
    _, clips = _clips(viewer)
    shank = clips["/meshcat/child/visuals/right_child_shank_0"]
    assert shank["fps"] == 30.0 and len(_track(shank, "position")["keys"]) == 91

    assert viewer.play(result, speed=2.0) == pytest.approx(1.5)
    data, clips = _clips(viewer)
    assert data["options"]["play"] is True
    objects = [p for p in viewer.scene_objects() if "/visuals/" in p and "pelvis" not in p]
    assert set(objects) <= set(clips)
    for side in SIDES:
        for brace in BRACE_NAMES:
            for part in ("", "/shaft", "/head"):
                assert f"/meshcat/brace_forces/{side}_{brace}{part}" in clips
    k = 15  # t = 2 · 15 / 30 = 1.0 s, a row of the run
    row = int(np.argmin(np.abs(result.t - 1.0)))
    q = np.hstack([result.joints(s, "q") for s in SIDES])[row]
    q_child = np.hstack([result.joints(s, "q_child") for s in SIDES])[row]
    for path, name in (
        ("/meshcat/child/visuals/left_child_thigh_0", "left_child_thigh_0"),
        ("/meshcat/exoskeleton/visuals/right_exo_foot_1", "right_exo_foot_1"),
    ):
        clip = clips[path]
        key = _track(clip, "position")["keys"][k]
        assert key["time"] == k
        expected = _placement(params, q, q_child, name)
        np.testing.assert_allclose(key["value"], expected[:3, 3], atol=1e-6)
        quat = pin.Quaternion(*np.roll(_track(clip, "quaternion")["keys"][k]["value"], 1))
        np.testing.assert_allclose(quat.toRotationMatrix(), expected[:3, :3], atol=1e-6)
    assert _visible(viewer, "/meshcat/brace_forces") is True


def test_a_lumped_run_moves_the_child_with_the_exoskeleton_and_draws_no_arrows(viewer, lumped):
    """A lumped-plant run has no q_child and no brace forces: the child follows q and the arrows are hidden and not animated."""
    assert viewer.play(lumped, speed=1.0) == pytest.approx(1.0)
    _, clips = _clips(viewer)
    assert not [p for p in clips if "brace_forces" in p]
    assert "/meshcat/child/visuals/right_child_shank_0" in clips
    assert _visible(viewer, "/meshcat/brace_forces") is False


def test_play_rejects_a_non_positive_speed(viewer, lumped):
    """A speed of zero or less is a ParameterError naming the speed."""
    with pytest.raises(ParameterError, match="speed"):
        viewer.play(lumped, speed=0.0)


def test_a_run_brings_its_own_parameter_set(tmp_path):
    """The parameter set named in a run's metadata is rebuilt, so `--result` alone shows the right child."""
    run = simulate_passive(params_for("boy10"), duration=0.05)
    rebuilt = params_from_result(run.metadata)
    assert rebuilt.name == "boy10"
    assert rebuilt.hip_height == pytest.approx(params_for("boy10").hip_height)
    assert params_from_result({"parameter_set": "plle-sim"}).name == "plle-sim"
    assert params_from_result({}) is None


# -- serving ---------------------------------------------------------------------------------


def test_port_in_use_is_an_error_naming_the_port():
    """Listening on a port another socket holds raises PortInUseError (a PrlleError) naming that port."""
    with socket.socket() as blocker:
        blocker.bind(("127.0.0.1", 0))
        blocker.listen()
        port = blocker.getsockname()[1]
        with pytest.raises(PortInUseError, match=rf"port {port} on 127\.0\.0\.1 is already in use"):
            MeshcatServer("127.0.0.1", port)
        assert issubclass(PortInUseError, PrlleError)


def test_port_zero_picks_a_free_port_and_serves_the_page():
    """With port 0 the server listens on a free port, names it in its URL, serves meshcat's page and releases the port on close."""
    server = MeshcatServer("127.0.0.1", 0)
    try:
        assert server.port > 0
        assert server.url == f"http://127.0.0.1:{server.port}/static/"
        with urllib.request.urlopen(server.url, timeout=10) as page:
            assert page.status == 200
            assert b"MeshCat.Viewer" in page.read()
        with urllib.request.urlopen(server.url + "main.min.js", timeout=10) as js:
            assert js.status == 200
    finally:
        server.close()
    MeshcatServer("127.0.0.1", server.port).close()  # the port is free again


def test_command_with_a_port_in_use_exits_2_naming_the_port(capsys, monkeypatch):
    """The command refuses a taken port with exit status 2 and one line naming the port, no traceback."""
    from prlle_pin.app.cli import main

    # in this process: were the port taken anyway, fail instead of serving until Ctrl-C
    monkeypatch.setattr(Viewer, "wait", lambda self: pytest.fail("the viewer served a taken port"))
    with socket.socket() as blocker:
        blocker.bind(("127.0.0.1", 0))
        blocker.listen()
        port = blocker.getsockname()[1]
        code = main(["view", "--port", str(port)])
    out, err = capsys.readouterr()
    assert code == 2
    assert f"port {port}" in err and "already in use" in err
    assert len(err.strip().splitlines()) == 1, err
    assert "Traceback" not in err
    assert out == ""


def test_command_serves_on_a_free_port_and_stops_cleanly_on_ctrl_c(tmp_path):
    """`--port 0` prints the URL with the chosen port, serves the page, and Ctrl-C exits 0 without a traceback and frees the port."""
    err = open(tmp_path / "stderr.txt", "w+b")  # noqa: SIM115
    proc = subprocess.Popen([*VIEW, "--port", "0"], stdout=subprocess.PIPE, stderr=err)
    try:
        url = _read_url(proc, time.monotonic() + 90)
        port = int(url.rsplit(":", 1)[1].split("/")[0])
        assert url == f"http://127.0.0.1:{port}/static/"
        with urllib.request.urlopen(url, timeout=10) as page:
            assert page.status == 200
        assert _stop(proc) == 0
    finally:
        stderr = _reap(proc, err)
    assert "Traceback" not in stderr
    assert "Ctrl-C" in stderr
    with socket.socket() as again:  # no listener is left (SO_REUSEADDR, as a new server)
        again.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        again.bind(("127.0.0.1", port))
        again.listen()


# -- a real browser --------------------------------------------------------------------------


def _browser():
    """Selenium's Chrome driver on Debian's chromium, or skip (locally) / fail (in CI)."""
    missing = [str(p) for p in (CHROMIUM, CHROMEDRIVER) if not p.exists()]
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        missing.append("the selenium package")
    if missing:
        reason = (
            f"browser test needs {', '.join(missing)}: run `.ci/install-browser` as root "
            "and `pip install selenium`"
        )
        if os.environ.get("CI"):
            pytest.fail(reason)
        pytest.skip(reason)
    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    for arg in (
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-background-networking",
        "--enable-unsafe-swiftshader",  # WebGL on the CPU, as on a CI machine without a GPU
        "--window-size=960,640",
    ):
        options.add_argument(arg)
    driver = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=options)
    driver.set_page_load_timeout(60)
    driver.set_script_timeout(30)
    driver.execute_cdp_cmd(
        "Emulation.setDeviceMetricsOverride",
        {"width": 960, "height": 600, "deviceScaleFactor": 1, "mobile": False},
    )
    return driver


def _image(png):
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)


def _variance(img):
    return float(img.reshape(-1, 3).var(axis=0).mean())


def _colour_pixels(img):
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    skin = (r > 120) & (r - b > 40) & (g - b > 15) & (g > 0.55 * r)
    blue = (b > r + 50) & (b > g + 25)
    return int(skin.sum()), int(blue.sum())


_SCENE_JS = """
if (!window.viewer || !viewer.scene) return null;
const meshes = (name) => {
    const group = viewer.scene.getObjectByName(name);
    const out = [];
    if (group) group.traverse((o) => { if (o.isMesh) out.push(o.parent.name); });
    return out;
};
return {child: meshes("child"), exoskeleton: meshes("exoskeleton"),
        duration: viewer.animator.duration};
"""

_HIDE_MODEL_JS = """
for (const g of ["child", "exoskeleton", "pelvis", "brace_forces"]) {
    viewer.scene_tree.find(["meshcat", g]).object.visible = false;
}
viewer.set_dirty();
"""


@pytest.mark.browser
@pytest.mark.slow
def test_headless_chromium_shows_the_model_and_plays_the_run(params, coupled_dir, tmp_path):
    """In headless Chromium the page holds every child and exoskeleton object, its canvas is not blank, and two animation times render differently (the same time identically)."""
    driver = _browser()
    err = open(tmp_path / "stderr.txt", "w+b")  # noqa: SIM115
    cmd = [*VIEW, "--params", "plle-sim", "--result", str(coupled_dir), "--port", "0"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=err)
    try:
        deadline = time.monotonic() + 60
        driver.get("about:blank")
        blank = _variance(_image(driver.get_screenshot_as_png()))
        url = _read_url(proc, deadline)
        driver.get(url)
        _, geoms = _geometry(params)
        names = [g.name for g in geoms.geometryObjects]
        want_child = sorted(n for n in names if "_child_" in n)
        want_exo = sorted(n for n in names if "_exo_" in n)
        scene = None
        while time.monotonic() < deadline:
            scene = driver.execute_script(_SCENE_JS)
            if (
                scene
                and sorted(scene["child"]) == want_child
                and sorted(scene["exoskeleton"]) == want_exo
                and scene["duration"] > 0
            ):
                break
            time.sleep(0.5)
        assert scene is not None, "meshcat's page did not start (no `viewer` global)"
        assert sorted(scene["child"]) == want_child
        assert sorted(scene["exoskeleton"]) == want_exo
        assert scene["duration"] == pytest.approx(3.0, abs=0.05)

        canvas = driver.find_element("css selector", "#meshcat-pane canvas")
        driver.execute_script("viewer.gui.domElement.style.display = 'none';")  # canvas only

        def shot_at(t):
            driver.execute_script(f"viewer.animator.pause(); viewer.animator.seek({t});")
            time.sleep(0.5)  # a few animation frames
            return _image(canvas.screenshot_as_png)

        first = shot_at(0.3)
        while _variance(first) <= BLANK_VARIANCE and time.monotonic() < deadline:
            first = shot_at(0.3)
        later = shot_at(2.7)
        again = shot_at(0.3)
        driver.execute_script(_HIDE_MODEL_JS)  # the negative control: the ground grid alone
        grid_only = _variance(shot_at(0.3))
        driver.execute_script(_HIDE_MODEL_JS.replace("false", "true"))
        variance = _variance(first)
        skin, blue = _colour_pixels(first)
        moved = float(np.abs(later - first).mean())
        jitter = float(np.abs(again - first).mean())
        print(
            f"canvas variance {variance:.0f} (blank page {blank:.1f}, ground grid alone "
            f"{grid_only:.0f}); child pixels {skin}, "
            f"exoskeleton pixels {blue}; mean |Δ| 0.3 s vs 2.7 s {moved:.2f}, "
            f"0.3 s twice {jitter:.3f}"
        )
        assert max(blank, grid_only) < BLANK_VARIANCE < variance
        assert skin > 2000 and blue > 2000
        assert moved > 1.0 and moved > 10 * jitter

        driver.execute_script(
            "viewer.gui.domElement.style.display = ''; viewer.gui.open();"
            "viewer.animator.seek(1.5); viewer.animator.display_progress(1.5);"
        )
        time.sleep(0.5)
        out_dir = Path(os.environ.get("PRLLE_SCREENSHOT_DIR") or tmp_path)
        out_dir.mkdir(parents=True, exist_ok=True)
        driver.save_screenshot(str(out_dir / "viewer.png"))
        assert (out_dir / "viewer.png").stat().st_size > 10_000
        assert _stop(proc) == 0
    finally:
        driver.quit()
        stderr = _reap(proc, err)
    assert "Traceback" not in stderr, stderr


def test_install_browser_script_is_executable():
    """The CI step that installs Debian's chromium and chromedriver exists and is executable."""
    script = Path(__file__).resolve().parents[1] / ".ci" / "install-browser"
    assert script.is_file() and os.access(script, os.X_OK)
    text = script.read_text()
    assert "chromium" in text and "chromium-driver" in text
