"""Look at a Meshcat recording (``relafford run --record FILE.html``) the way a user does: in a
real browser, at a chosen point of its timeline.

:func:`screenshot` opens the self-contained HTML in headless Chromium (Debian's ``chromium``;
WebGL through SwiftShader, no GPU needed), pauses the animation at ``time_s``, optionally
hides scene paths (``/drake/illustration/panda``), and saves a PNG. The tests use it to check
from the pixels that the robot, the object and the overlay are drawn and that the scene
moves; ``docs/`` keeps one such screenshot.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import tempfile
from pathlib import Path

from relafford_drake.errors import RelaffordError

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome")
_SEEK = """<script>
window.addEventListener('load', function () {
  setTimeout(function () {
    viewer.animator.pause();
    viewer.animator.seek(%(time)r);
    for (const path of %(hidden)s) {
      viewer.scene_tree.find(path.split('/').filter(s => s.length)).set_property('visible', false);
    }
    viewer.set_dirty();
  }, %(delay_ms)d);
});
</script>"""


class BrowserError(RelaffordError):
    """No headless browser, or it did not write the screenshot."""


def find_chromium() -> str | None:
    for name in CHROMIUM_NAMES:
        path = shutil.which(name)
        if path:
            return path
    return None


def screenshot(
    html: str | Path,
    time_s: float,
    png: str | Path,
    hidden: tuple[str, ...] = (),
    size: tuple[int, int] = (960, 720),
    timeout_s: float = 180.0,
) -> Path:
    """Save ``png``: the recording ``html`` paused at ``time_s`` (s of simulation), with the
    scene paths ``hidden`` made invisible. Raises BrowserError without a browser or image."""
    browser = find_chromium()
    if browser is None:
        raise BrowserError(
            "no headless browser: install Debian's 'chromium' package (apt-get install chromium)"
        )
    text = Path(html).read_text()
    script = _SEEK % {"time": float(time_s), "hidden": json.dumps(list(hidden)), "delay_ms": 800}
    png = Path(png)
    with tempfile.TemporaryDirectory() as tmp:
        page = Path(tmp) / "page.html"
        page.write_text(text.replace("</body>", script + "</body>", 1))
        cmd = [
            browser,
            "--headless=new",
            "--no-sandbox",
            "--disable-gpu",
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            f"--user-data-dir={tmp}/profile",
            f"--window-size={size[0]},{size[1]}",
            "--virtual-time-budget=15000",
            f"--screenshot={png.resolve()}",
            page.as_uri(),
        ]
        try:
            subprocess.run(cmd, capture_output=True, timeout=timeout_s, check=False)
        except subprocess.TimeoutExpired as e:
            raise BrowserError(f"{browser} took longer than {timeout_s} s") from e
    if not png.exists() or png.stat().st_size == 0:
        raise BrowserError(f"{browser} wrote no screenshot of {html}")
    return png
