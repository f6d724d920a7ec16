"""The exported HTML in a real browser: headless Chromium (Debian's `chromium`; tools/test.sh installs
it when missing) with software WebGL, every host name unresolvable (the file must work offline).
Checks the viewer's scene tree (one node per vehicle) and, on the frame rendered at the end of the
animation, the vehicle and flower colours at the pixels where the viewer's camera projects them.
The screenshot and the rendered canvas are kept in tests/artifacts/."""
from pathlib import Path

import numpy as np
import pytest

from fwmav_swarm.viz import browser, scene
from fwmav_swarm.viz.playback import export_html

from test_viz import POS, record_bench, small_scenario

ARTIFACTS = Path(__file__).resolve().parent / "artifacts"
EXE = browser.find_chromium()
pytestmark = pytest.mark.skipif(EXE is None, reason="no chromium on PATH (Debian: apt-get install chromium; "
                                                    "tools/test.sh installs it when run as root)")


def _near(img, xy, r=5):
    x, y = int(round(xy[0])), int(round(xy[1]))
    H, W = img.shape[:2]
    return img[max(0, y - r):min(H, y + r + 1), max(0, x - r):min(W, x + r + 1)].reshape(-1, 3).astype(float)


def _hue_count(px, rgb, tol=0.12):
    """Pixels whose chromaticity (colour with brightness divided out) matches rgb: Lambert shading
    scales a colour, it does not change its hue."""
    c = px / np.maximum(px.sum(axis=1, keepdims=True), 1.0)
    ref = np.asarray(rgb, float) / np.sum(rgb)
    return int(np.count_nonzero(np.abs(c - ref).max(axis=1) < tol * ref.max()))


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    d = tmp_path_factory.mktemp("browser")
    scn = small_scenario()
    record_bench(d / "recording.h5", scn)
    html, info = export_html(d / "recording.h5", d / "run.html")
    ARTIFACTS.mkdir(exist_ok=True)
    shot = browser.screenshot(EXE, html, ARTIFACTS / "viz_browser_screenshot.png", 800, 600)
    facts = browser.probe(EXE, html, 800, 600)
    assert "error" not in facts, facts
    img = browser.decode_png(facts.pop("png"))
    from PIL import Image
    Image.fromarray(img).save(ARTIFACTS / "viz_browser_canvas.png")
    return scn, facts, img, shot


def test_screenshot_taken(page):
    _, _, _, shot = page
    from PIL import Image
    im = np.asarray(Image.open(shot).convert("RGB")).astype(float)
    assert im.shape == (600, 800, 3)
    assert im.std() > 10                                      # not a blank page


def test_scene_tree_holds_one_node_per_vehicle(page):
    scn, facts, img, _ = page
    assert facts["vehicles"] == len(POS) == scn.swarm.n_vehicles
    assert facts["flowers"] == 3
    assert facts["animation_time"] == pytest.approx(facts["animation_duration"]) and facts["animation_duration"] > 0.9


def test_vehicles_and_flowers_drawn_where_they_are(page):
    _, facts, img, _ = page
    H, W = img.shape[:2]
    assert [W, H] == facts["canvas"]
    for xy in facts["vehicle_px"]:
        assert 0 <= xy[0] < W and 0 <= xy[1] < H
        assert _hue_count(_near(img, xy), scene.VEHICLE_RGB) >= 5, f"no vehicle colour at {xy}"
    f = facts["flower_px"]
    assert _hue_count(_near(img, f[0], 4), scene.flower_rgb(0, 2)) >= 5     # clover, pollinated: magenta
    assert _hue_count(_near(img, f[1], 4), scene.flower_rgb(1, 1)) >= 5     # vetch, pollen received: blue
    assert _hue_count(_near(img, f[2], 4), scene.flower_rgb(0, 0)) >= 5     # clover, unvisited: pale pink
    # and the checks can fail: the pollinated colour is not at the unvisited flower, no vehicle colour
    # at a flower, the field colour where the field is empty
    assert _hue_count(_near(img, f[2], 4), scene.flower_rgb(0, 2), tol=0.05) == 0
    assert _hue_count(_near(img, f[1], 4), scene.VEHICLE_RGB) == 0
    v = np.asarray(facts["vehicle_px"])[:, :2]
    empty = np.array([W / 2, H * 0.8])                        # the field in front of the pad
    assert np.min(np.hypot(*(v - empty).T)) > 40
    assert _hue_count(_near(img, empty, 3), scene.FIELD_RGB) >= 40


def _orange_centroid(png):
    from PIL import Image
    im = np.asarray(Image.open(png).convert("RGB")).astype(float)
    c = im / np.maximum(im.sum(axis=2, keepdims=True), 1.0)
    ref = np.asarray(scene.VEHICLE_RGB) / np.sum(scene.VEHICLE_RGB)
    m = (np.abs(c - ref).max(axis=2) < 0.12 * ref.max()) & (im.sum(axis=2) > 150)
    ys, xs = np.nonzero(m)
    return len(xs), (xs.mean() if len(xs) else np.nan), (ys.mean() if len(ys) else np.nan)


def test_live_view_reaches_the_browser():
    """A browser connecting to the live view's server gets the scene and the latest frame; moving
    the vehicles 0.8 m towards -x moves them left in the picture."""
    from fwmav_swarm.swarm import Swarm
    from fwmav_swarm.pollination.task import TaskModel, generate_flowers
    from fwmav_swarm.viz import LiveView

    scn = small_scenario()
    flowers = generate_flowers(scn)
    sw = Swarm(scn.load_vehicle(), n=3, mode="bench", dt=scn.dt, threads=1)
    task = TaskModel.from_scenario(scn, flowers)
    ARTIFACTS.mkdir(exist_ok=True)
    shots = []
    with LiveView(scn, flowers, 3, max_fps=1e6) as view:
        for k, dx in enumerate((0.0, -0.8)):
            sw.reset(positions=np.asarray(POS) + [dx, 0.0, 0.0])
            view.update(0.1 * k, sw, task)
            view.flush()
            shots.append(browser.screenshot(EXE, view.url, ARTIFACTS / f"viz_live_{k}.png", 800, 600))
    (n0, x0, y0), (n1, x1, y1) = (_orange_centroid(s) for s in shots)
    assert n0 >= 50 and n1 >= 50, (n0, n1)
    assert x1 < x0 - 40 and abs(y1 - y0) < 20, (x0, y0, x1, y1)


def test_slowed_playback_moves_the_wings_as_recorded(tmp_path):
    """Exported at 1/20 speed, the browser's wing rotations at two sample times half a wing beat
    apart are the recorded flap and pitch angles (and differ: the wings beat)."""
    from fwmav_swarm.pollination.recording import load_recording

    scn = small_scenario()
    record_bench(tmp_path / "r.h5", scn, periods=12, mark_flowers=False)
    r = load_recording(tmp_path / "r.h5")
    html, _ = export_html(r, tmp_path / "slow.html", speed=0.05)
    W = r.wings
    k0 = len(W["time"]) // 2
    k1 = k0 + int(round(0.5 / 23.0 * r.wing_rate_hz))          # half a beat later
    got = []
    for k in (k0, k1):
        f = browser.probe(EXE, html, 400, 300, seek_s=float(W["time"][k] / 0.05))
        assert "error" not in f, f
        ql, qr = scene.wing_quats_xyzw(W["theta"][k], W["phi"][k])
        for j in range(3):
            for side, q in ((0, ql[j]), (1, qr[j])):
                b = np.asarray(f["wing_quaternions"][j][side])
                assert min(np.abs(b - q).max(), np.abs(b + q).max()) < 2e-3, (k, j, side, b, q)
        got.append(np.asarray(f["wing_quaternions"]))
    assert np.abs(got[0] - got[1]).max() > 0.2


FIELD12 = [[5.0, 4.0, 0.8], [6.5, 5.0, 1.0], [7.5, 7.0, 0.6]]


@pytest.fixture(scope="module")
def field12(tmp_path_factory):
    """A bench recording in the default pollination field's size (12 x 12 m, hive in the middle),
    exported, shot at 1280 x 800 and probed at the default camera (the view a new user first sees)."""
    import test_viz
    d = tmp_path_factory.mktemp("field12")
    scn = small_scenario(**{"world.field_size_m": [12.0, 12.0], "swarm.placement.positions_m": FIELD12,
                            "hives": [{"name": "pad", "position_m": [6.0, 6.0], "radius_m": 1.0}],
                            "flowers.explicit": [{"position_m": [3.0, 8.0], "height_m": 0.5, "species": "clover"},
                                                 {"position_m": [9.0, 8.0], "height_m": 0.4, "species": "vetch"},
                                                 {"position_m": [9.0, 3.0], "height_m": 0.3, "species": "clover"}]})
    saved = list(test_viz.POS)
    test_viz.POS[:] = FIELD12
    try:
        record_bench(d / "recording.h5", scn)
    finally:
        test_viz.POS[:] = saved
    html, _ = export_html(d / "recording.h5", d / "run.html", speed=0.5)
    ARTIFACTS.mkdir(exist_ok=True)
    shot = browser.screenshot(EXE, html, ARTIFACTS / "viz_browser_field12.png", 1280, 800)
    facts = browser.probe(EXE, html, 1280, 800, seek_s=1.0)       # animation time 1 s = 0.5 s simulated
    assert "error" not in facts, facts
    img = browser.decode_png(facts.pop("png"))
    return scn, facts, img, shot


def test_exported_html_shows_legend_and_simulated_time(field12):
    """The overlay: the simulated time of the drawn frame (paused at animation time 1 s at speed 0.5:
    t = 0.50 s), the species by name, the flower and vehicle states, the playback speed; and it is
    drawn (the screenshot holds the legend's species colours in the box the page reports)."""
    from PIL import Image
    from fwmav_swarm import colours
    _, facts, _, shot = field12
    ov = facts["overlay"]
    assert ov["clock"] == "t = 0.50 s simulated"
    for words in ("clover", "vetch", "unvisited", "pollen received", "pollinated", "airborne", "resting", "out",
                  "playback at 0.5 x real time"):
        assert words in ov["legend"], (words, ov["legend"])
    im = np.asarray(Image.open(shot).convert("RGB")).astype(float)
    x, y, w, h = (int(round(v)) for v in ov["box"])
    assert w > 100 and h > 100
    box = im[y:y + h, x:x + w].reshape(-1, 3)
    beside = im[y:y + h, x + w + 20:x + 2 * w + 20].reshape(-1, 3)            # the same rows, right of it
    for k in (0, 1):          # clover magenta, vetch blue swatches: in the box
        assert _hue_count(box, colours.species_rgb(k), tol=0.05) >= 40, k
    assert _hue_count(box, colours.VEHICLE_RGB, tol=0.05) >= 40                # the airborne swatch
    assert box.mean() < 0.5 * beside.mean()                                   # the box's dark background
    assert _hue_count(beside, colours.species_rgb(0), tol=0.05) < 5            # no swatch outside it


def test_a_vehicle_covers_a_few_pixels_at_the_default_camera(field12):
    """At 1280 x 800 and the default camera over a 12 m field, each vehicle's marker covers at least
    25 pixels of the vehicle colour at the pixel where the camera projects it (a 3 g vehicle's body
    alone would be 1-2 pixels there), and the field in between has none."""
    _, facts, img, _ = field12
    assert facts["vehicles"] == 3
    H, W = img.shape[:2]
    for xy in facts["vehicle_px"]:
        assert 0 <= xy[0] < W and 0 <= xy[1] < H
        n = _hue_count(_near(img, xy, 8), scene.VEHICLE_RGB, tol=0.05)
        assert n >= 25, (xy, n)
    f = facts["flower_px"]
    assert _hue_count(_near(img, f[2], 6), scene.VEHICLE_RGB, tol=0.05) == 0
    assert _hue_count(_near(img, f[2], 6), scene.flower_rgb(0, 0), tol=0.05) >= 9    # the flower's marker too
