"""A recorded episode, looked at in a real browser (headless Chromium, relafford_drake/
recording.py): the scene is drawn, the robot, the object and the overlay are visible, and the
scene moves between two points of the timeline. Skipped where no Chromium is installed
(``make test`` installs Debian's ``chromium`` when it runs as root with apt)."""

import numpy as np
import pytest

from relafford_drake.recording import find_chromium, screenshot

pytestmark = pytest.mark.skipif(find_chromium() is None, reason="no chromium to look with")

EARLY, LATE = 0.5, 7.9  # s: the arm at home; the door being pulled open


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    from relafford_drake.cli import make_meshcat
    from relafford_drake.episode import run_episode
    from relafford_drake.scenes.scenario import load_scenario

    html = tmp_path_factory.mktemp("recording") / "episode.html"
    scenario = load_scenario("microwave", seed=0, scenario_text="{max_sim_time: 8.0}")
    result = run_episode(scenario, make_meshcat(), record=str(html))
    assert result.joint_delta > 0.05  # the door has started to move by LATE
    return html


def _image(png) -> np.ndarray:
    import cv2

    return cv2.imread(str(png)).astype(float)


def _changed(a: np.ndarray, b: np.ndarray) -> float:
    """Fraction of pixels that differ by more than a little between two screenshots."""
    return float(np.mean(np.abs(a - b).max(axis=2) > 25))


def test_the_recording_shows_the_robot_the_object_and_the_overlay_and_moves(recording, tmp_path):
    shot = lambda name, t, hidden=(): _image(  # noqa: E731
        screenshot(recording, t, tmp_path / f"{name}.png", hidden=hidden)
    )
    early, late = shot("early", EARLY), shot("late", LATE)
    # Drawn, not blank: many distinct colours, no single colour covering almost everything.
    pixels = early.reshape(-1, 3)
    assert len(np.unique(pixels, axis=0)) > 500
    assert pixels.std(axis=0).max() > 20
    # Each of robot, object and overlay covers pixels of its own: hiding it changes them.
    for path in ("/drake/visualizer/panda", "/drake/visualizer/microwave", "/relafford"):
        assert _changed(early, shot(path.strip("/").replace("/", "_"), EARLY, (path,))) > 0.002
    # The arm reached and pulled the door between the two points of the timeline.
    assert _changed(early, late) > 0.01
