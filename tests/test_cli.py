"""The ``relafford run`` command line: scenario resolution, one-line errors, Meshcat binding.

Nothing here simulates: a fake ``relafford_drake.episode`` module stands in for the episode
(``make_episode_diagram`` and ``simulate``) and records how the CLI called it, so each test
runs in well under a second. The full episode is tested in test_episode.py.
"""

from __future__ import annotations

import ipaddress
import os
import socket
import subprocess
import sys
import types
from pathlib import Path
from types import SimpleNamespace

import pytest

import relafford_drake
from relafford_drake.cli import format_result, format_topology, main, make_meshcat
from relafford_drake.errors import InstructionError
from relafford_drake.graph import Action, AxisRule, Direction, EpisodeResult, JointType, Topology
from relafford_drake.scenes.scenario import dump_scenario, load_scenario

TOPOLOGY = Topology(
    category="microwave",
    primary="door handle",
    anchor="microwave body",
    action=Action.ROTATE,
    joint=JointType.REVOLUTE,
    axis_rule=AxisRule.FAR_EDGE_OF_FRONT,
    direction=Direction.OPEN,
    q_target=1.0472,
)

# A `make demo` result (seed 0) of an earlier commit.
RESULT = EpisodeResult(
    instruction="open the microwave door",
    seed=0,
    success=True,
    joint_type="revolute",
    joint_delta=1.0551,
    q_target=1.0472,
    topology=TOPOLOGY.to_dict(),
    phases=[
        {"phase": "perceive", "t": 0.0},
        {"phase": "reach", "t": 0.01},
        {"phase": "grasp", "t": 5.12},
        {"phase": "execute", "t": 5.32},
        {"phase": "release", "t": 10.07},
        {"phase": "done", "t": 11.07},
    ],
    replans=0,
    latency_ms={
        "init": 958.1,
        "topology": 115.7,
        "perception": 29.9,
        "tracking": 59.9,
        "replan": None,
        "control": 0.2,
        "tracking_hz_sim": 10.0,
        "detail": {"tracking": {"n": 3}},
    },
    failure_reason=None,
    category="microwave",
    reached_target=True,
    axis_error_deg=0.0,
    axis_distance_cm=0.3,
    sim_time_s=11.6,
    wall_time_s=26.7,
)

DEMO_LINES = [
    "topology: microwave: primary 'door handle' -> anchor 'microwave body', revolute (rotate, "
    "open, q_target +1.047, axis rule far_edge_of_front)",
    "phases: perceive@0.00s -> reach@0.01s -> grasp@5.12s -> execute@5.32s -> release@10.07s "
    "-> done@11.07s",
    "latency (ms): init 958.1, topology 115.7, perception 29.9, tracking 59.9, control 0.2",
    "axis error: 0.00 deg, 0.30 cm",
    "joint moved +1.055 rad (target +1.047); replans 0; 11.6 s simulated in 26.7 s: SUCCESS",
]


@pytest.fixture
def episode(monkeypatch):
    """A stand-in ``relafford_drake.episode``; ``.calls`` lists (what, scenario, meshcat/record)."""
    fake = types.ModuleType("relafford_drake.episode")
    fake.calls = []

    def make_episode_diagram(scenario, meshcat=None, show_truth=False):
        fake.calls.append(("build", scenario, meshcat))
        if scenario.instruction.strip() in ("", "make me coffee"):
            raise InstructionError("not a manipulation request")
        return SimpleNamespace(topology=TOPOLOGY, scenario=scenario, meshcat=meshcat)

    def simulate(built, record=None):
        fake.calls.append(("simulate", built.scenario, record))
        if record is not None and built.meshcat is not None:
            Path(record).write_text("<html>recording</html>")
        return RESULT

    fake.make_episode_diagram = make_episode_diagram
    fake.simulate = simulate
    monkeypatch.setitem(sys.modules, "relafford_drake.episode", fake)
    monkeypatch.setattr(relafford_drake, "episode", fake, raising=False)
    return fake


# --- output -------------------------------------------------------------------------------


def test_format_topology_and_result_reproduce_the_demo_lines():
    assert [format_topology(TOPOLOGY), *format_result(RESULT)] == DEMO_LINES


def test_run_prints_topology_then_the_result(episode, capsys):
    assert main(["run", "open the microwave door", "--seed", "0"]) == 0
    out, err = capsys.readouterr()
    assert out.splitlines() == DEMO_LINES and err == ""
    assert [c[0] for c in episode.calls] == ["build", "simulate"]
    assert episode.calls[0][2] is None  # no Meshcat unless asked for


def test_run_quiet_prints_nothing_but_errors(episode, capsys, tmp_path):
    record = tmp_path / "run.html"
    assert main(["run", "open the microwave door", "--quiet", "--record", str(record)]) == 0
    assert capsys.readouterr() == ("", "")  # no Meshcat URL, topology, result or recording line
    assert [c[0] for c in episode.calls] == ["build", "simulate"] and record.exists()
    # An error is still one line on stderr, exit code 2.
    assert main(["run", "make me coffee", "--quiet"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and len(err.splitlines()) == 1 and "not a manipulation" in err
    # --quiet and --json contradict each other.
    assert main(["run", "--quiet", "--json"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.startswith("relafford: error: ") and "--json" in err


def test_run_json_prints_one_object(episode, capsys):
    import json

    assert main(["run", "open the microwave door", "--json"]) == 0
    out, _ = capsys.readouterr()
    assert json.loads(out) == RESULT.to_dict() and len(out.splitlines()) == 1


# --- scenario resolution -----------------------------------------------------------------


def test_flags_set_scenario_fields(episode):
    argv = ["run", "close the microwave door", "--seed", "7", "--object", "cabinet"]
    argv += ["--robot", "rm75", "--reasoner", "rules", "--start", "open", "--distractors", "3"]
    argv += ["--disturb", "0.12"]
    assert main(argv) == 0
    s = episode.calls[0][1]
    assert (s.instruction, s.random_seed, s.object, s.robot) == (
        "close the microwave door",
        7,
        "cabinet",
        "rm75",
    )
    assert (s.reasoner, s.object_state, s.distractors) == ("rules", "open", 3)
    assert s.disturbance is not None and s.disturbance.distance == pytest.approx(0.12)


def test_scenario_text_is_laid_over_the_named_scenario_and_flags_over_it(episode):
    text = "{random_seed: 3, tracker: {period: 0.2}, disturbance: {delay: 2.0}}"
    assert main(["run", "--scenario", "microwave", "--scenario_text", text, "--seed", "4"]) == 0
    s = episode.calls[0][1]
    assert s.instruction == "open the microwave door"  # from the named scenario
    assert s.tracker.period == pytest.approx(0.2) and s.disturbance.delay == pytest.approx(2.0)
    assert s.random_seed == 4  # the flag wins over the text


def test_ablation_flags_set_their_fields_over_the_scenario_text(episode):
    text = "{tracker: {period: 0.2}, replanner: {max_completions: 1}}"
    argv = ["run", "--scenario_text", text, "--open-loop", "--anchor-free", "--no-reach-planner"]
    assert main(argv) == 0
    s = episode.calls[0][1]
    assert s.replanner.enabled is False and s.replanner.max_completions == 1  # merged
    assert s.tracker.track_anchor is False and s.tracker.period == pytest.approx(0.2)
    assert s.sequencer.planner.enabled is False
    assert main(["run", "--oracle"]) == 0
    assert episode.calls[-1][1].oracle is True
    assert main(["run"]) == 0  # without the flags: the full system
    s = episode.calls[-1][1]
    assert s.replanner.enabled and s.tracker.track_anchor and s.sequencer.planner.enabled
    assert s.oracle is False


def test_print_scenario_prints_reloadable_yaml_and_does_not_build(episode, capsys):
    argv = ["run", "open the cabinet door", "--object", "cabinet", "--distractors", "2"]
    assert main([*argv, "--scenario", "microwave_disturbed", "--print-scenario"]) == 0
    out, err = capsys.readouterr()
    assert episode.calls == [] and err == ""
    # Given back over the default named scenario, the printed YAML is the same scenario.
    assert main(["run", "--scenario_text", out, "--print-scenario"]) == 0
    assert capsys.readouterr().out == out
    s = load_scenario("", scenario_text=out)
    assert (s.object, s.distractors, s.disturbance is not None) == ("cabinet", 2, True)


@pytest.mark.parametrize(
    "scenario",
    [
        load_scenario("microwave"),
        load_scenario("microwave_disturbed", seed=5, distractors=4, object="refrigerator"),
        load_scenario(
            "microwave",
            scenario_text="{tracker: {period: 0.2}, cameras: {static_camera: {fov_y_deg: 50.0}}}",
            robot="arm/my_arm.urdf#tool0",
            object="tests/fixtures/partnet/cabinet_door",
            instruction="open the cabinet door",
            disturbance=0.05,
            object_state="open",
            reasoner="rules",
        ),
        load_scenario("", scenario_text="{random_seed: 4294967295}"),
    ],
    ids=["microwave", "disturbed_with_distractors", "partnet_urdf_overrides", "largest_seed"],
)
def test_dump_scenario_loads_back_to_the_same_scenario(scenario):
    assert load_scenario("", scenario_text=dump_scenario(scenario)) == scenario


# --- one-line errors, before anything is built ------------------------------------------

BAD_INPUTS = {
    "negative_seed": ["--seed", "-1"],
    "nan_disturbance": ["--disturb", "nan"],
    "negative_disturbance": ["--disturb", "-0.1"],
    "negative_distractors": ["--distractors", "-5"],
    "record_into_missing_folder": ["--record", "/nonexistent-relafford/run.html"],
    "record_into_a_folder": ["--record", "."],
    "malformed_scenario_text": ["--scenario_text", "{random_seed: [1, 2"],
    "scenario_text_not_a_mapping": ["--scenario_text", "[1, 2]"],
    "scenario_text_unknown_field": ["--scenario_text", "{no_such_field: 1}"],
    "scenario_text_wrong_type": ["--scenario_text", "{random_seed: abc}"],
    "scenario_text_bad_value": ["--scenario_text", "{tracker: {period: 0}}"],
    "unknown_scenario": ["--scenario", "no_such_scenario"],
    "unknown_flag": ["--no-such-flag"],
    "missing_argument": ["--seed"],
    "bad_int": ["--seed", "one"],
    "bad_choice": ["--start", "ajar"],
}


@pytest.mark.parametrize("extra", BAD_INPUTS.values(), ids=BAD_INPUTS.keys())
def test_bad_input_exits_2_with_one_line_before_building(extra, episode, capsys):
    assert main(["run", "open the microwave door", *extra]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert len(err.splitlines()) == 1 and err.startswith("relafford: error: "), err
    assert episode.calls == []


@pytest.mark.parametrize("text", ["- 1\n- 2\n", "one line\n", ""], ids=["list", "text", "empty"])
def test_a_scenario_file_that_is_not_a_mapping_is_one_line(text, tmp_path, episode, capsys):
    path = tmp_path / "scenarios.yaml"
    path.write_text(text)
    assert main(["run", "--scenario_file", str(path)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and len(err.splitlines()) == 1, err
    assert "is not a YAML mapping of named scenarios" in err and episode.calls == []


@pytest.mark.parametrize("argv", [[], ["fly"], ["objects", "--bogus"], ["topology"]])
def test_top_level_argparse_errors_are_one_line(argv, capsys):
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert out == "" and len(err.splitlines()) == 1 and err.startswith("relafford: error: ")


def test_bad_instruction_exits_2_and_prints_nothing_on_stdout(episode, capsys):
    assert main(["run", "make me coffee", "--meshcat"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and len(err.splitlines()) == 1 and "not a manipulation" in err
    assert [c[0] for c in episode.calls] == ["build"]


def test_help_still_prints_usage_and_exits_0(capsys):
    assert main(["run", "--help"]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert out.startswith("usage: relafford run")
    assert "--scenario_text YAML" in out and "--print-scenario" in out
    assert "--meshcat-host ADDR" in out and "exposes the viewer to that network" in out


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "relafford_drake.cli", *args],
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_subprocess_unknown_flag_is_one_line_on_stderr():
    proc = _cli("run", "open the microwave door", "--no-such-flag")
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.splitlines() == [
        "relafford: error: unrecognized arguments: --no-such-flag (see 'relafford --help')"
    ]


def test_subprocess_print_scenario_round_trip():
    argv = ["run", "--scenario", "microwave_disturbed", "--distractors", "3", "--seed", "9"]
    proc = _cli(*argv, "--print-scenario")
    assert proc.returncode == 0 and proc.stderr == ""
    s = load_scenario("", scenario_text=proc.stdout)
    assert s == load_scenario("microwave_disturbed", distractors=3, seed=9)


# --- Meshcat ------------------------------------------------------------------------------


def _decode_proc_address(hex_address: str) -> ipaddress.IPv4Address | ipaddress.IPv6Address:
    """/proc/net/tcp{,6} print an address as host-order 32-bit words in hex."""
    words = [bytes.fromhex(hex_address[i : i + 8])[::-1] for i in range(0, len(hex_address), 8)]
    return ipaddress.ip_address(b"".join(words))


def _listening_addresses(port: int, tables: dict[str, str], inodes: set[str]) -> list:
    """Local addresses of the sockets in ``inodes`` that LISTEN (state 0A) on ``port``."""
    found = []
    for text in tables.values():
        for line in text.splitlines()[1:]:
            fields = line.split()
            address, hex_port = fields[1].split(":")
            if fields[3] == "0A" and int(hex_port, 16) == port and fields[9] in inodes:
                found.append(_decode_proc_address(address))
    return found


def _is_loopback(address) -> bool:
    mapped = getattr(address, "ipv4_mapped", None)
    return (mapped or address).is_loopback


def _own_listening_addresses(port: int) -> list:
    tables = {}
    for name in ("tcp", "tcp6"):
        path = Path("/proc/net") / name
        if path.exists():
            tables[name] = path.read_text()
    inodes = set()
    for fd in os.listdir("/proc/self/fd"):
        try:
            link = os.readlink(f"/proc/self/fd/{fd}")
        except OSError:
            continue
        if link.startswith("socket:["):
            inodes.add(link[len("socket:[") : -1])
    return _listening_addresses(port, tables, inodes)


def _non_loopback_addresses() -> list[str]:
    """This machine's IPv4 addresses other than loopback (none on an isolated sandbox)."""
    found = set()
    try:
        for info in socket.getaddrinfo(socket.gethostname(), None, socket.AF_INET):
            found.add(info[4][0])
    except OSError:
        pass
    try:  # the source address of the default route; a UDP connect sends nothing
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.connect(("10.255.255.255", 1))
            found.add(s.getsockname()[0])
    except OSError:
        pass
    return sorted(a for a in found if not ipaddress.ip_address(a).is_loopback)


def test_the_proc_net_reader_tells_a_wildcard_from_loopback():
    header = "  sl  local_address rem_address   st tx_queue rx_queue tr tm->when retrnsmt   uid  "
    header += "timeout inode\n"
    row = "   0: {}:1B58 00000000:0000 0A 00000000:00000000 00:00000000 00000000  1000 0 {} 1\n"
    tables = {
        "tcp": header + row.format("0100007F", "11") + row.format("00000000", "12"),
        "tcp6": header + row.format("00000000000000000000000001000000", "13"),
    }
    got = _listening_addresses(7000, tables, {"11", "12", "13"})
    assert [str(a) for a in got] == ["127.0.0.1", "0.0.0.0", "::1"]
    assert [_is_loopback(a) for a in got] == [True, False, True]
    assert _listening_addresses(7000, tables, {"11"}) == [ipaddress.ip_address("127.0.0.1")]


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="reads Linux's /proc/net/tcp")
@pytest.mark.parametrize("host", ["localhost", "127.0.0.1"])
def test_make_meshcat_listens_on_loopback_only(host):
    """The kernel's own table of listening sockets is the robust check: /proc/net/tcp and tcp6
    list every socket's bound address, and the socket inodes behind /proc/self/fd single out
    this process's Meshcat among other users' servers on the machine. Every socket listening
    on Meshcat's port must be bound to a loopback address (127.0.0.0/8 or ::1), not to the
    wildcard 0.0.0.0/:: that Drake's default host "*" gives. Connecting is the cross-check:
    the page answers on localhost, and is refused on each non-loopback address the machine
    has (an isolated machine may have none, so that half can be vacuous; the /proc check
    is not)."""
    meshcat = make_meshcat(host)
    port = meshcat.port()
    addresses = _own_listening_addresses(port)
    assert addresses, f"no listening socket of this process on port {port}"
    assert all(_is_loopback(a) for a in addresses), addresses
    assert meshcat.web_url().startswith("http://") and str(port) in meshcat.web_url()
    with socket.create_connection(("localhost", port), timeout=2.0):
        pass
    for address in _non_loopback_addresses():
        with pytest.raises(OSError), socket.create_connection((address, port), timeout=2.0):
            pass


def test_record_serves_meshcat_on_localhost_and_passes_it_to_the_episode(episode, tmp_path, capsys):
    from pydrake.geometry import Meshcat

    record = tmp_path / "run.html"
    assert main(["run", "open the microwave door", "--record", str(record)]) == 0
    (_, _, meshcat), (_, _, recorded) = episode.calls
    assert isinstance(meshcat, Meshcat) and recorded == str(record) and record.exists()
    out = capsys.readouterr().out.splitlines()
    assert out[0] == f"Meshcat: {meshcat.web_url()}" and out[1:] == [
        *DEMO_LINES,
        f"recording: {record}",
    ]
    if Path("/proc/net/tcp").exists():
        addresses = _own_listening_addresses(meshcat.port())
        assert addresses and all(_is_loopback(a) for a in addresses)


def test_meshcat_host_flag_serves_there(episode, capsys):
    assert main(["run", "--meshcat-host", "127.0.0.1", "--json"]) == 0
    meshcat = episode.calls[0][2]
    assert meshcat is not None
    out, err = capsys.readouterr()
    assert err.strip() == f"Meshcat: {meshcat.web_url()}"  # stdout stays pure JSON
    if Path("/proc/net/tcp").exists():
        addresses = _own_listening_addresses(meshcat.port())
        assert [str(a) for a in addresses] == ["127.0.0.1"]


def test_an_unresolvable_meshcat_host_is_one_line(episode, capsys):
    assert main(["run", "--meshcat-host", "no-such-host.invalid"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and len(err.splitlines()) == 1 and "no-such-host.invalid" in err
    assert episode.calls == []


def test_a_bug_prints_one_line_and_keeps_the_traceback_in_a_file(monkeypatch, capsys):
    # An internal error is no traceback in the user's face: one line naming the file that
    # holds it, exit 1; RELAFFORD_DEBUG=1 lets it through.
    from relafford_drake import cli

    def broken(args):
        raise ZeroDivisionError("a bug in the code")

    monkeypatch.setitem(cli._COMMANDS, "topology", broken)
    monkeypatch.delenv("RELAFFORD_DEBUG", raising=False)
    assert cli.main(["topology", "open the microwave door"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("relafford: internal error: ZeroDivisionError")
    path = err[0].split("traceback is in ")[1].split(",")[0]
    with open(path) as f:
        assert "Traceback" in f.read()
    os.remove(path)
    monkeypatch.setenv("RELAFFORD_DEBUG", "1")
    with pytest.raises(ZeroDivisionError):
        cli.main(["topology", "open the microwave door"])
