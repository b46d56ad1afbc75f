"""The shipped Foxglove layout (config/foxglove/gear_vibration.json) against a recording.

Every message path of the layout's panels is resolved on the messages of an offline recording
(``record_run``, read back with rosbags: no ROS), with Foxglove's message-path rules: the
topic, then ``.field``, ``[i]``, inclusive slices ``[a:b]`` / ``[:]`` and filters
``{field=="text"}``; a Plot path must give numbers on every message of its topic, and an
index-axis path a non-empty array. The Diagnostics panels' topic and selected status must be
in the file too.
"""

from __future__ import annotations

import json
import re
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from gear_vibration_sim import integrate, params
from gear_vibration_sim.monitoring import FIELDS
from gear_vibration_sim.recordings.typestore import TYPESTORE
from gear_vibration_sim.ros.live_views import MONITOR_ANGLE
from gear_vibration_sim.ros.offline import record_run

LAYOUT = Path(__file__).resolve().parents[1] / "config" / "foxglove" / "gear_vibration.json"
PANELS = json.loads(LAYOUT.read_text(encoding="utf-8"))["configById"]
PLOT_PATHS = [(panel, path["value"]) for panel, cfg in PANELS.items()
              if panel.startswith("Plot!") for path in cfg["paths"]]
DIAGNOSTIC_PANELS = [p for p in PANELS if p.startswith("Diagnostic")]
NEEDS_MONITOR = ("/condition_indicators", ": condition indicators")
"""What only a run with the live monitor has (the waveform channel driving_angle_rad)."""

TOKEN = re.compile(r'\.(?P<field>\w+)|\[(?P<index>-?\d+)\]|\[(?P<lo>-?\d*):(?P<hi>-?\d*)\]'
                   r'|\{(?P<key>\w+)==(?P<literal>"[^"]*"|-?[\d.]+)\}')


@pytest.fixture(scope="module")
def recording(tmp_path_factory) -> dict[str, list]:
    """Topic → deserialised messages of a 1.3 s offline run at the defaults."""
    path = tmp_path_factory.mktemp("foxglove") / "run.mcap"
    record_run(params.defaults(), 1.3, path)
    messages = defaultdict(list)
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages(log_time_order=True):
            messages[channel.topic].append(TYPESTORE.deserialize_cdr(message.data, schema.name))
    return dict(messages)


def _skip_without_monitor(text: str) -> None:
    if any(marker in text for marker in NEEDS_MONITOR) and \
            MONITOR_ANGLE not in integrate.CHANNELS:
        pytest.skip(f"{text}: the condition indicators need the waveform channel "
                    f"{MONITOR_ANGLE} (integrate.CHANNELS has none yet)")


def resolve(path: str, recording: dict[str, list]) -> tuple[str, list[list]]:
    """The topic of a message path and, per message of that topic, the values it selects."""
    topics = [t for t in recording if path == t or (path.startswith(t) and path[len(t)] in ".[{")]
    assert topics, f"{path}: no topic of the recording ({', '.join(sorted(recording))})"
    topic = max(topics, key=len)
    rest = path[len(topic):]
    tokens = list(TOKEN.finditer(rest))
    assert "".join(m.group(0) for m in tokens) == rest, f"{path}: not a message path we read"
    selected = []
    for message in recording[topic]:
        values = [message]
        for m in tokens:
            if m["field"]:
                assert all(hasattr(v, m["field"]) for v in values), f"{path}: no {m['field']}"
                values = [getattr(v, m["field"]) for v in values]
            elif m["index"]:
                values = [v[int(m["index"])] for v in values]
            elif m["key"]:
                literal = json.loads(m["literal"])
                values = [item for v in values for item in v
                          if getattr(item, m["key"]) == literal]
            else:   # Foxglove slices include their end
                lo = int(m["lo"]) if m["lo"] else 0
                hi = int(m["hi"]) if m["hi"] else -1
                stop = None if hi == -1 else hi + 1
                values = [item for v in values for item in list(v)[lo:stop]]
        selected.append(values)
    return topic, selected


@pytest.mark.parametrize(("panel", "path"), PLOT_PATHS)
def test_every_plot_path_gives_numbers(recording, panel, path):
    _skip_without_monitor(path)
    topic, selected = resolve(path, recording)
    assert selected, f"{path}: no message on {topic}"
    for values in selected:
        assert values and all(isinstance(v, (int, float, np.number)) and not isinstance(v, bool)
                              for v in values), f"{path}: {values[:3]} are not numbers"
    if PANELS[panel]["xAxisVal"] == "timestamp":
        assert all(len(values) == 1 for values in selected), f"{path}: one value per message"


def test_the_vibration_plot_is_the_vibration_channel(recording):
    (path,) = [p["value"] for p in PANELS["Plot!vibration"]["paths"]]
    _, selected = resolve(path, recording)
    for msg, values in zip(recording["/vibration"], selected, strict=True):
        n = msg.layout.dim[1].size
        assert len(values) <= n   # within channel 0, the vibration channel
        np.testing.assert_array_equal(values, msg.data[:len(values)])
    assert msg.layout.dim[0].label.split(",")[0] in ("housing_acceleration_m_s2",
                                                     "y1_acceleration_m_s2")


def test_the_spectrum_plot_covers_every_bin_with_the_index_in_hz(recording):
    (path,) = [p["value"] for p in PANELS["Plot!spectrum"]["paths"]]
    _, selected = resolve(path, recording)
    for msg, values in zip(recording["/spectrum"], selected, strict=True):
        assert len(values) == msg.layout.dim[1].size
        assert msg.layout.dim[1].label == "frequency_hz:0:1"


def test_indicator_series_are_labelled_with_their_field():
    for series in PANELS["Plot!indicators"]["paths"]:
        index = int(re.fullmatch(r"/condition_indicators\.data\[(\d+)\]", series["value"])[1])
        assert series["label"] == FIELDS[index]


@pytest.mark.parametrize("panel", DIAGNOSTIC_PANELS)
def test_diagnostics_panels_show_statuses_of_the_recording(recording, panel):
    cfg = PANELS[panel]
    _skip_without_monitor(cfg.get("selectedName", ""))
    assert cfg["topicToRender"] in recording
    arrays = recording[cfg["topicToRender"]]
    statuses = {(s.hardware_id, s.name) for a in arrays for s in a.status}
    if "selectedName" in cfg:
        assert (cfg["selectedHardwareId"], cfg["selectedName"]) in statuses


@pytest.fixture(scope="module")
def gearbox_recording(tmp_path_factory) -> dict[str, list]:
    """A fleet gearbox's recording: the offline run of the node ``gearbox_01/gear_vibration``
    (its statuses so named) with its topics in the gearbox's namespace, as the fleet's
    recorder writes them (``/gearbox_01/vibration``; ``/diagnostics`` is the fleet's one)."""
    path = tmp_path_factory.mktemp("foxglove_fleet") / "gearbox.mcap"
    record_run(params.defaults(), 1.3, path, node_name="gearbox_01/gear_vibration")
    messages = defaultdict(list)
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages(log_time_order=True):
            topic = channel.topic if channel.topic == "/diagnostics" else \
                "/gearbox_01" + channel.topic
            messages[topic].append(TYPESTORE.deserialize_cdr(message.data, schema.name))
    return dict(messages)


def test_the_layout_for_a_fleet_gearbox_resolves_on_its_recording(gearbox_recording):
    """``gear-vibration-sim layout --node /gearbox_01/gear_vibration``: every plot path gives
    numbers on the gearbox's topics, the diagnostics panels select its statuses, and nothing
    of it reads the root namespace's topics but /diagnostics."""
    from gear_vibration_sim.recordings import foxglove

    panels = foxglove.for_node("/gearbox_01/gear_vibration")["configById"]
    assert panels.keys() == PANELS.keys()
    for panel, cfg in panels.items():
        for series in cfg.get("paths", []):
            _skip_without_monitor(series["value"])
            assert series["value"].startswith("/gearbox_01/"), series
            topic, selected = resolve(series["value"], gearbox_recording)
            assert selected and all(values for values in selected), (panel, topic)
        if "selectedName" in cfg:
            assert cfg["topicToRender"] == "/diagnostics"
            statuses = {(s.hardware_id, s.name) for a in gearbox_recording["/diagnostics"]
                        for s in a.status}
            assert (cfg["selectedHardwareId"], cfg["selectedName"]) in statuses
            assert cfg["selectedName"].startswith("gearbox_01/gear_vibration: ")
    assert foxglove.for_node("/gear_vibration") == json.loads(LAYOUT.read_text())  # identity


def test_the_layout_command_writes_one_layout_per_gearbox(tmp_path):
    from gear_vibration_sim.cli import main

    fleet = tmp_path / "fleet.yaml"
    fleet.write_text("fleet:\n  gearboxes: [pump_a, fan_1]\n")
    assert main(["layout", "--fleet", str(fleet), "--out", str(tmp_path / "layouts")]) == 0
    written = sorted(p.name for p in (tmp_path / "layouts").iterdir())
    assert written == ["fan_1.json", "pump_a.json"]
    fan = json.loads((tmp_path / "layouts" / "fan_1.json").read_text())
    assert fan["configById"]["Plot!vibration"]["paths"][0]["value"].startswith("/fan_1/vibration")
    assert main(["layout", "--node", "gearbox 1", "--out", str(tmp_path / "x.json")]) == 2
    assert not (tmp_path / "x.json").exists()
