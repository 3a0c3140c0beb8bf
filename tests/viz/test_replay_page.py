"""The offline replay page: its content, and its behaviour in a real headless Chromium.

The browser tests need Playwright (``pip install playwright``) and a Chromium binary
(Debian ``chromium``, at /usr/bin/chromium or ``$FLEETWATCH_CHROMIUM``). They skip
where either is missing, and fail instead when ``CI=true`` (CI installs both with
``ci-install-viz.sh``).
"""

from __future__ import annotations

import io
import json
import os
import re
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from fleetwatch.runfolder import RunFolder
from fleetwatch.runfolder.schema import STRATEGY_ORDER
from fleetwatch.viz.replay import replay_data, replay_html, write_replay
from fleetwatch.viz.states import state_at

from .conftest import IN_CI, require

CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]


def _embedded(page_html: str) -> dict[str, Any]:
    m = re.search(r'<script id="fleetwatch-data" type="application/json">(.*?)</script>', page_html, re.S)
    assert m is not None
    return json.loads(m.group(1))  # type: ignore[no-any-return]


def test_page_is_self_contained(real_run: RunFolder) -> None:
    """No URL to fetch (no CDN, no font, no link or src attribute); the data parses back."""
    page = replay_html(real_run)
    assert not re.search(r"https?://", page)
    assert "<link" not in page and not re.search(r"\ssrc\s*=", page)
    data = _embedded(page)
    assert [s["name"] for s in data["strategies"]] == real_run.strategies
    assert len(data["nodes"]) == 2 * real_run.network.n_nodes
    s = data["strategies"][0]
    n_rows = len(real_run.strategy(s["name"]).trajectory)
    assert len(s["a"]) == len(s["gap"]) == len(s["dur"]) == len(s["leg"]) == n_rows
    assert data == replay_data(real_run)


def test_quantised_data_round_trips(real_run: RunFolder) -> None:
    """Times rebuilt from gaps and durations are the logged ones to 0.05 s; gain to 0.005."""
    data = replay_data(real_run)
    for s in data["strategies"]:
        tr = real_run.strategy(s["name"]).trajectory
        ts, te, r = [], [], 0
        for c in s["count"]:
            prev = 0
            for j in range(c):
                t0 = s["gap"][r] if j == 0 else prev + s["gap"][r]
                ts.append(t0)
                te.append(t0 + s["dur"][r])
                prev = te[-1]
                r += 1
        np.testing.assert_allclose(np.array(ts) * 0.1, tr["t_start_s"], atol=0.051)
        np.testing.assert_allclose(np.array(te) * 0.1, tr["t_end_s"], atol=0.051)
        np.testing.assert_allclose(np.array(s["g"]) * 0.01, tr["info_gain"], atol=0.0051)


# ---------------------------------------------------------------------- browser
def _chromium() -> str:
    path = os.environ.get("FLEETWATCH_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"
    if not Path(path).is_file():
        msg = "Chromium is not installed (apt-get install chromium chromium-driver); run ci-install-viz.sh"
        if IN_CI:
            pytest.fail(f"CI=true but {msg}")
        pytest.skip(msg)
    return path


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    """A headless Chromium driven by Playwright (module-wide: it takes a second to start)."""
    sync_api = require("playwright.sync_api", "the replay tests drive Chromium with Playwright")
    exe = _chromium()
    with sync_api.sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=exe, args=CHROMIUM_ARGS)
        yield b
        b.close()


class Page:
    """An opened replay page with the console errors and requests it produced."""

    def __init__(self, browser: Any, html_path: Path) -> None:
        self.page = browser.new_page(viewport={"width": 1000, "height": 720})
        self.errors: list[str] = []
        self.requests: list[str] = []
        self.page.on(
            "console", lambda m: self.errors.append(m.text) if m.type in ("error", "warning") else None
        )
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.on("request", lambda r: self.requests.append(r.url))
        self.page.goto(html_path.resolve().as_uri())
        self.page.wait_for_function(
            "window.fleetwatchReplay && window.fleetwatchReplay.ready", timeout=10_000
        )

    def js(self, expr: str) -> Any:
        return self.page.evaluate(expr)

    def positions(self) -> np.ndarray:
        return np.array([[p["x"], p["y"]] for p in self.js("fleetwatchReplay.getDronePositions()")])

    def pixels(self) -> np.ndarray:
        from PIL import Image

        shot = self.page.locator("#map").screenshot()
        return np.asarray(Image.open(io.BytesIO(shot)).convert("RGB"), dtype=float)


@pytest.fixture(scope="module")
def real_page(browser: Any, real_run: RunFolder, tmp_path_factory: pytest.TempPathFactory) -> Iterator[Page]:
    """The replay page of the real simulator run, opened in Chromium."""
    path = write_replay(real_run, tmp_path_factory.mktemp("replay") / "replay.html")
    p = Page(browser, path)
    yield p
    p.page.close()


def test_loads_offline_without_console_errors(real_page: Page) -> None:
    """The page loads with no console error or warning, fetches nothing but itself and lists
    the strategies in the run folder's one display order (the paper's Table I)."""
    assert real_page.errors == []
    assert all(u.startswith("file://") for u in real_page.requests) and len(real_page.requests) == 1
    assert real_page.js("fleetwatchReplay.strategies()") == list(STRATEGY_ORDER)


def test_positions_match_python_for_every_strategy(real_page: Page, real_run: RunFolder) -> None:
    """getDronePositions() equals fleetwatch.viz.states.state_at (within the 0.1 m/0.1 s quantisation)."""
    xy = real_run.network.xy
    for name in real_run.strategies:
        real_page.js(f"fleetwatchReplay.setStrategy({json.dumps(name)})")
        sr = real_run.strategy(name)
        for t0 in np.linspace(0.0, sr.horizon_s, 9):
            t = _clear_of_boundaries(sr, float(t0))
            real_page.js(f"fleetwatchReplay.setTime({t})")
            js = real_page.js("fleetwatchReplay.getDronePositions()")
            st = state_at(sr, float(t), xy)
            assert [p["drone"] for p in js] == st.drone.tolist()
            got = np.array([[p["x"], p["y"]] for p in js])
            assert np.abs(got - st.xy).max() < 1.5, (name, t)
            assert [p["state"] for p in js] == st.state.tolist()
            np.testing.assert_allclose([p["battery"] for p in js], st.battery_pct, atol=0.2)
            assert [p["parcel"] for p in js] == st.parcel.tolist()
            t_g, g = sr.cumulative_info_gain()
            want = g[np.searchsorted(t_g, t, side="right") - 1]
            assert real_page.js("fleetwatchReplay.getInfoGain()") == pytest.approx(want, abs=0.5)


def _clear_of_boundaries(sr: Any, t: float) -> float:
    """A time near ``t`` at least 0.2 s from any arc start/end or charge event.

    The page stores times in deciseconds, so right at a boundary it may be one arc
    ahead or behind the Python reading; elsewhere both must agree exactly.
    """
    tr, ev = sr.trajectory, sr.events
    edges = np.concatenate([tr["t_start_s"], tr["t_end_s"], ev["time_s"], [sr.horizon_s]])
    for _ in range(200):
        if np.abs(edges - t).min() >= 0.2:
            return t
        t = max(t - 0.37, 0.0) if t > 1.0 else t + 0.37
    return t


def test_slider_moves_drones(real_page: Page, real_run: RunFolder) -> None:
    """Keyboard on the timeline slider (Home, End, arrows) moves time and the drones."""
    page = real_page.page
    page.select_option("#strategy", "decentralized")
    page.focus("#slider")
    page.keyboard.press("Home")
    assert real_page.js("fleetwatchReplay.getTime()") == 0.0
    start = real_page.positions()
    page.keyboard.press("End")
    horizon = real_page.js("fleetwatchReplay.horizon()")
    assert real_page.js("fleetwatchReplay.getTime()") == pytest.approx(horizon)
    end = real_page.positions()
    assert np.linalg.norm(end - start, axis=1).max() > 100.0
    sr = real_run.strategy("decentralized")
    np.testing.assert_allclose(end, state_at(sr, horizon, real_run.network.xy).xy, atol=1.5)
    assert page.locator("#clock").inner_text().startswith("t = ")


def test_play_advances_time(real_page: Page) -> None:
    """Play advances the clock at the chosen speed; pause stops it."""
    page = real_page.page
    real_page.js("fleetwatchReplay.setTime(0)")
    page.select_option("#speed", "300")
    page.click("#play")
    page.wait_for_timeout(400)
    page.click("#play")
    t1 = real_page.js("fleetwatchReplay.getTime()")
    assert t1 > 10.0  # 300× for ~0.4 s of wall time
    page.wait_for_timeout(150)
    assert real_page.js("fleetwatchReplay.getTime()") == t1
    assert not real_page.js("fleetwatchReplay.isPlaying()")


def test_strategy_switch_and_hover(real_page: Page, real_run: RunFolder) -> None:
    """Switching strategy shows its drones; hovering a drone shows state, battery and parcel."""
    page = real_page.page
    sr = real_run.strategy("shortest")
    t = 0.4 * sr.horizon_s
    page.select_option("#strategy", "shortest")
    real_page.js(f"fleetwatchReplay.setTime({t})")
    np.testing.assert_allclose(real_page.positions(), state_at(sr, t, real_run.network.xy).xy, atol=1.5)
    d = int(sr.drone_ids[0])
    pos = real_page.js(f"fleetwatchReplay.screenPosition({d})")
    box = page.locator("#map").bounding_box()
    page.mouse.move(box["x"] + pos["x"], box["y"] + pos["y"])
    tip = page.locator("#tip")
    assert tip.is_visible()
    text = tip.inner_text()
    st = state_at(sr, t, real_run.network.xy)
    assert f"drone {d}" in text and f"state: {st.state[0]}" in text
    shown = re.search(r"battery: ([0-9.]+) %", text)
    # The page packs battery in tenths of a percent, so its figure may round the other way.
    assert shown is not None and abs(float(shown.group(1)) - st.battery_pct[0]) <= 0.1 + 1e-9
    assert "parcel:" in text
    page.mouse.move(box["x"] + 2, box["y"] + 2)


def test_screenshot_not_blank_and_toggles_draw(real_page: Page) -> None:
    """The map has content (pixel variance); turning the comm disks off changes the picture."""
    real_page.js("fleetwatchReplay.setStrategy('decentralized')")
    real_page.js("fleetwatchReplay.setTime(fleetwatchReplay.horizon() / 2)")
    with_disks = real_page.pixels()
    assert with_disks.std() > 10.0
    real_page.js("fleetwatchReplay.setToggle('disks', false)")
    without = real_page.pixels()
    real_page.js("fleetwatchReplay.setToggle('disks', true)")
    assert np.abs(with_disks - without).mean() > 0.05
    assert real_page.errors == []
