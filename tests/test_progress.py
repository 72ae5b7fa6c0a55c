"""Slow first-time work says what it is doing, on stderr, only where a person asked for it."""

import io
import logging

from relafford_drake import progress
from relafford_drake.scenes.scenario import load_scenario
from relafford_drake.scenes.station import make_station


def _reset():
    log = logging.getLogger("relafford_drake.progress")
    for h in list(log.handlers):
        log.removeHandler(h)
    log.setLevel(logging.NOTSET)
    log.propagate = True


def test_a_cache_being_built_is_announced_once_shown(tmp_path, monkeypatch, capsys):
    _reset()
    try:
        monkeypatch.setenv("RELAFFORD_CACHE_DIR", str(tmp_path / "a"))
        make_station(load_scenario("microwave", seed=0))  # a library call prints nothing
        assert capsys.readouterr().err == ""
        stream = io.StringIO()
        progress.show_on_stderr(stream)
        progress.show_on_stderr(stream)  # idempotent: one handler
        monkeypatch.setenv("RELAFFORD_CACHE_DIR", str(tmp_path / "b"))
        make_station(load_scenario("microwave", seed=0))  # builds the camera meshes
        make_station(load_scenario("microwave", seed=0))  # reads them back: nothing to say
        assert stream.getvalue().splitlines() == [
            "relafford: decimating 7 of the robot's meshes for the cameras (once; cached)"
        ]
    finally:
        _reset()
