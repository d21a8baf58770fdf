"""The replay page (docs/replay.md): written by Trial.to_html, opened in headless Chromium.

The browser tests need the `playwright` package and a Chromium binary (Debian's `chromium`,
found as /usr/bin/chromium or through SPH_SWARM_CHROMIUM); Playwright's own browser download
is never used. Without them the tests are skipped, unless SPH_SWARM_REQUIRE_BROWSER=1 (as CI
sets it), where they fail. Each built-in field's page is screenshotted into
SPH_SWARM_SCREENSHOTS (default: target/replay-screenshots/ at the repository root).
"""

from __future__ import annotations

import json
import os
import re
import shutil
from pathlib import Path
from typing import Any, Iterator

import pytest

import sph_swarm

ROOT = Path(__file__).resolve().parents[3]
SHOTS = Path(os.environ.get("SPH_SWARM_SCREENSHOTS", ROOT / "target" / "replay-screenshots"))
REQUIRED = os.environ.get("SPH_SWARM_REQUIRE_BROWSER") == "1"


def page_data(html: str) -> Any:
    m = re.search(r'<script type="application/json" id="replay-data">(.*?)</script>', html, re.S)
    assert m, "the page embeds its data"
    return json.loads(m.group(1))


def simulate(field: str, cycles: int) -> "sph_swarm.Trial":
    sim = sph_swarm.Simulation(field, "sph-obs", seed=0)
    for _ in range(cycles):
        if sim.step():
            break
    return sim.record()


def test_page_is_self_contained_and_holds_the_trial(tmp_path: Path) -> None:
    rec = simulate("dense_pillar", 200)
    out = tmp_path / "r.html"
    rec.to_html(out)
    html = out.read_text(encoding="utf-8")
    assert "http://" not in html and "https://" not in html and "<link" not in html
    assert "<script src" not in html
    d = page_data(html)
    cycles = round(rec.sim_time / 0.1)
    assert 0 < cycles <= 200
    assert len(d["frames"]) == len(d["cycles"]) == cycles + 1  # start + every cycle: under the budget
    assert d["stride"] == 1 and d["controller"] == "sph-obs" and d["scenario"] == "dense_pillar"
    # The last frame is where the robots are (positions in units of d["unit"] m).
    last = d["frames"][-1]
    for i, p in enumerate(rec.final_positions):
        assert abs(last[3 * i] * d["unit"] - p[0]) < d["unit"]
        assert abs(last[3 * i + 1] * d["unit"] - p[1]) < d["unit"]
    # Points held at the end are the record's, each born at a cycle of the trial.
    held = [p for p in d["points"] if p["gone"] is None]
    assert len(held) == len(rec.collision_points) > 0
    assert all(0 < p["born"] <= cycles for p in d["points"])


def test_records_without_a_recording_say_how_to_get_one(tmp_path: Path) -> None:
    trials = sph_swarm.run_trials("barricade", "sph-obs", trials=1, seed=4)
    with pytest.raises(ValueError, match=r"Simulation\(scenario, controller, seed=4\)"):
        trials.records[0].to_html(tmp_path / "x.html")
    assert not (tmp_path / "x.html").exists()


def test_to_html_names_the_path_it_cannot_write(tmp_path: Path) -> None:
    rec = simulate("barricade", 2)
    bad = tmp_path / "missing-dir" / "r.html"
    with pytest.raises(OSError, match="missing-dir"):
        rec.to_html(bad)


def chromium_path() -> str | None:
    for c in (os.environ.get("SPH_SWARM_CHROMIUM"), "/usr/bin/chromium", shutil.which("chromium")):
        if c and Path(c).is_file():
            return c
    return None


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    exe = chromium_path()
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        sync_playwright = None
    if exe is None or sync_playwright is None:
        why = "no Chromium binary (apt-get install chromium)" if exe is None else "no playwright package"
        if REQUIRED:
            pytest.fail(f"SPH_SWARM_REQUIRE_BROWSER=1 but {why}")
        pytest.skip(f"browser test skipped: {why}")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=exe, args=["--no-sandbox", "--disable-gpu"])
        yield b
        b.close()


CANVAS_STATS = """() => {
  const c = document.getElementById('stage');
  const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
  let s = 0, s2 = 0, n = 0, h = 0;
  for (let i = 0; i < d.length; i += 4) {
    const v = (d[i] + d[i + 1] + d[i + 2]) / 3;
    s += v; s2 += v * v; n++;
    h = (h * 31 + d[i] * 7 + d[i + 1] * 3 + d[i + 2]) >>> 0;
  }
  const m = s / n;
  return { variance: s2 / n - m * m, hash: h };
}"""


def open_page(browser: Any, path: Path) -> tuple[Any, list[str], list[str]]:
    page = browser.new_page(viewport={"width": 1200, "height": 900})
    errors: list[str] = []
    remote: list[str] = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))

    def route(r: Any) -> None:
        if r.request.url.startswith("file:"):
            r.continue_()
        else:
            remote.append(r.request.url)
            r.abort()

    page.route("**/*", route)
    page.goto(path.as_uri())
    page.wait_for_function("window.replay && window.replay.ready", timeout=30_000)
    return page, errors, remote


@pytest.mark.parametrize("field", sph_swarm.scenario_names())
def test_page_plays_in_chromium(browser: Any, tmp_path: Path, field: str) -> None:
    rec = simulate(field, 300)
    out = tmp_path / f"{field}.html"
    rec.to_html(out)
    page, errors, remote = open_page(browser, out)
    try:
        first = page.evaluate(CANVAS_STATS)
        assert first["variance"] > 100.0, "the canvas is not blank"
        # Move the slider with the mouse, near its right end: the picture changes.
        box = page.locator("#slider").bounding_box()
        assert box is not None
        page.mouse.click(box["x"] + box["width"] * 0.9, box["y"] + box["height"] / 2)
        moved = page.evaluate(CANVAS_STATS)
        assert page.evaluate("window.replay.frame") > 0
        assert moved["hash"] != first["hash"], "moving the slider changes the picture"
        # The true-obstacle view draws what the robots never saw.
        known = moved["hash"]
        page.click("#view-truth")
        truth = page.evaluate(CANVAS_STATS)
        assert (truth["hash"] != known) == (len(rec.scenario.obstacles) > 0)
        # Play for a moment, then step back one frame by the button.
        page.click("#play")
        page.wait_for_timeout(300)
        page.click("#play")
        f = page.evaluate("window.replay.frame")
        page.click("#back")
        assert page.evaluate("window.replay.frame") == max(f - 1, 0)
        SHOTS.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(SHOTS / f"{field}.png"))
        assert errors == [], f"console errors: {errors}"
        assert remote == [], f"the page asked the network for {remote}"
    finally:
        page.close()


def test_heavy_page_draw_time(browser: Any) -> None:
    """A big page given by SPH_SWARM_REPLAY_HEAVY (docs/replay.md: 1,000 robots × 1,000 s):
    median draw time of a frame while scrubbing, printed; fails above 50 ms."""
    heavy = os.environ.get("SPH_SWARM_REPLAY_HEAVY")
    if not heavy:
        pytest.skip("set SPH_SWARM_REPLAY_HEAVY=page.html to time a big page")
    page, errors, _ = open_page(browser, Path(heavy))
    try:
        n = page.evaluate("window.replay.frames")
        ms = page.evaluate(
            """(n) => { window.replay.drawMs.length = 0;
                for (let k = 0; k < 200; k++) window.replay.setFrame(Math.floor(k * (n - 1) / 199));
                const a = window.replay.drawMs.slice().sort((x, y) => x - y);
                return a[Math.floor(a.length / 2)]; }""",
            n,
        )
        print(f"{heavy}: {n} frames, median draw {ms:.2f} ms")
        assert errors == []
        assert ms < 50.0
    finally:
        page.close()
