"""SensorStream: the node's message stream, computed without an executor or DDS."""

import dataclasses
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from gear_vibration_sim import integrate, params
from gear_vibration_sim.errors import ParameterError
from gear_vibration_sim.model import I_ZETA
from gear_vibration_sim.ros import messages
from gear_vibration_sim.ros.stream import TOPICS, SensorStream

CFG = params.defaults()
FS = CFG["sample_rate_hz"]
TICK_S = 1.0 / CFG["publish_rate_hz"]
START_NS = 1_700_000_000_000_000_000


def _run(stream, ticks, first=1):
    out = []
    for k in range(first, first + ticks):
        out.extend(stream.advance_to(k * TICK_S))
    return out


def _waveform(out):
    parts = [messages.parse_waveform(o.message) for o in out if o.topic == "waveform"]
    assert all(channels == list(integrate.CHANNELS) for channels, _ in parts)
    return [rows for _, rows in parts]


def _mesh_frequency_hz(cfg):
    # the driving gear's tooth-passing frequency: teeth × revolutions per second
    return cfg["teeth_sun"] * cfg["speed_rpm"] / 60.0


def test_ticks_carry_every_sample_exactly_once():
    stream = SensorStream(CFG, start_time_ns=START_NS)
    ticks = 60
    batches = _waveform(_run(stream, ticks))
    rows = np.vstack(batches)
    n = int(np.floor(ticks * TICK_S * FS)) + 1   # samples 0 .. floor(t fs) are due at t
    assert rows.shape[0] == n == stream.samples_emitted
    assert [len(b) for b in batches] == [n - (ticks - 1) * 512] + [512] * (ticks - 1)
    np.testing.assert_allclose(rows[:, 0], np.arange(n) / FS, rtol=0, atol=1e-12)
    # the same samples as one uninterrupted run of the core
    whole = integrate.simulate(CFG, n / FS).data
    np.testing.assert_array_equal(rows, whole)


def test_stamped_topics_hold_the_newest_sample():
    stream = SensorStream(CFG, start_time_ns=START_NS)
    out = _run(stream, 3)[-5:]
    assert [o.topic for o in out] == ["waveform", "displacement", "mesh_force",
                                      "friction_torque", "vibration"]
    out = out[:4]
    newest = messages.parse_waveform(out[0].message)[1][-1]
    value = dict(zip(integrate.CHANNELS, newest))
    t_ns = START_NS + round(value["time_s"] * 1e9)
    assert all(o.time_ns == t_ns for o in out)
    js, force, torque = (o.message for o in out[1:])
    assert messages.from_time(js.header.stamp) == t_ns and js.header.frame_id == "gearbox"
    assert list(js.name) == ["y1", "y2", "dte"]
    assert list(js.position) == [value["y1_m"], value["y2_m"], value["dte_m"]]
    assert list(js.velocity) == [value["y1_velocity_m_s"], value["y2_velocity_m_s"],
                                 value["dte_velocity_m_s"]]
    assert (force.wrench.force.x, force.wrench.force.y) == (value["mesh_force_n"],
                                                            value["friction_force_n"])
    assert torque.wrench.torque.z == value["friction_torque_nm"]
    assert all(isinstance(o.message, TOPICS[o.topic]) for o in out)


@pytest.mark.parametrize("changes", [
    {}, {"channels": "time_s,housing_acceleration_m_s2,tacho_driving"},
    {"channels": "time_s,mesh_force_n,friction_force_n", "monitor_revolutions": 0},
    {"channels": "time_s,y1_acceleration_m_s2", "time_scale": 2.0}, {"model": "torsional"}],
    ids=["every channel", "sensor-only", "forces, no monitor", "no view, clock", "torsional"])
def test_the_stream_sends_exactly_the_topics_it_names(changes):
    """``SensorStream.topics`` (what the node advertises) is what 1.5 s of ticks send, no
    more (an advertised topic that stays silent) and no less (a message without a publisher
    would be dropped); a live change of the channels changes both alike."""
    stream = SensorStream(params.updated(CFG, {"monitor_revolutions": 2, **changes}))
    assert {o.topic for o in _run(stream, 75)} == stream.topics
    assert {"waveform", "spectrum", "/diagnostics"} <= stream.topics <= set(TOPICS)
    stream.update(params.updated(stream.cfg, {"channels": "time_s,friction_torque_nm"}))
    assert {o.topic for o in _run(stream, 75, first=76)} == stream.topics
    assert not {"vibration", "displacement", "mesh_force"} & stream.topics
    assert "friction_torque" in stream.topics


def test_torsional_model_has_one_degree_of_freedom():
    stream = SensorStream(params.updated(CFG, {"model": "torsional"}))
    (js,) = [o.message for o in _run(stream, 1) if o.topic == "displacement"]
    assert list(js.name) == ["dte"]


@pytest.mark.parametrize("time_scale, has_clock", [(1.0, False), (0.0, True), (4.0, True)])
def test_clock_is_published_when_time_scale_is_not_one(time_scale, has_clock):
    stream = SensorStream(params.updated(CFG, {"time_scale": time_scale}), start_time_ns=START_NS)
    out = _run(stream, 2)
    clocks = [o for o in out if o.topic == "/clock"]
    assert bool(clocks) is has_clock
    stamps = [o.time_ns for o in out if o.topic == "displacement"]
    assert [messages.from_time(c.message.clock) for c in clocks] == (stamps if has_clock else [])


def test_diagnostics_about_every_simulated_second():
    stream = SensorStream(CFG, "gear_vibration")
    out = _run(stream, 151)   # 3.02 s
    diags = [o.message for o in out if o.topic == "/diagnostics"
             and o.message.status[0].name == "gear_vibration: gear vibration simulation"]
    assert len(diags) == 3
    for d in diags:
        (status,) = d.status
        values = {kv.key: kv.value for kv in status.values}
        assert status.level == messages.LEVELS["OK"] and status.hardware_id == "gear_vibration"
        assert float(values["mesh_frequency_hz"]) == pytest.approx(_mesh_frequency_hz(CFG))
        assert 0.0 <= float(values["contact_loss_share"]) <= 1.0
        assert values["numerical_health"] == "ok" and values["recording"] == "off"
        assert float(values["real_time_factor"]) > 0.0
        assert values["speed_profile"] == "constant (1500 rpm)"
        assert values["load_profile"] == "constant (100 N*m)"
        assert values["adc_clipped_samples"] == "0" and float(values["adc_clipped_share"]) == 0
        assert float(values["speed_rpm"]) == CFG["speed_rpm"]
    published = [int({kv.key: kv.value for kv in d.status[0].values}["samples_published"])
                 for d in diags]
    assert published == sorted(published) and published[-1] <= stream.samples_emitted
    # stamped at the time simulated so far: the next sample's, one interval after the newest
    ends = {round(rows[-1, 0] * FS) for rows in _waveform(out)}
    for d, n in zip(diags, published):
        assert messages.from_time(d.header.stamp) == stream.start_time_ns + round(n / FS * 1e9)
        assert n - 1 in ends   # the newest sample published before it: the end of a tick


def test_an_offline_recording_is_the_same_bytes_every_time(tmp_path):
    """record_run (record, dataset) of one configuration twice over 2.1 s (two diagnostics):
    the same bytes (the real-time factor measured on the wall clock made every file differ,
    an outside review; offline it is nan)."""
    from gear_vibration_sim.ros.offline import record_run

    cfg = params.updated(CFG, {"crack_depth_m": 1e-3})
    paths = [tmp_path / f"{name}.mcap" for name in "ab"]
    for path in paths:
        record_run(cfg, 2.1, path, final_name="run.mcap", start_time_ns=START_NS)
    assert paths[0].read_bytes() == paths[1].read_bytes()
    stream = SensorStream(cfg, wall_clock=False)
    (diag,) = [o.message for o in _run(stream, 51) if o.topic == "/diagnostics"
               and o.message.status[0].name.endswith("gear vibration simulation")]
    assert {kv.key: kv.value for kv in diag.status[0].values}["real_time_factor"] == "nan"
    assert [o.topic for o in stream.tick(10, diagnostics=True)][-1] == "/diagnostics"
    assert not _statuses(stream.tick(10, diagnostics=False),
                         "gear_vibration: gear vibration simulation")


def test_live_speed_change_is_continuous():
    stream = SensorStream(CFG)
    before = np.vstack(_waveform(_run(stream, 10)))
    faster = params.updated(CFG, {"speed_rpm": 3000.0})
    stream.update(faster)
    after = np.vstack(_waveform(_run(stream, 10, first=11)))
    rows = np.vstack([before, after])
    np.testing.assert_allclose(np.diff(rows[:, 0]), 1.0 / FS, rtol=1e-9)
    # the mesh phase advances f_mesh / fs cycles per sample, at the old speed up to the change
    dphase = np.mod(np.diff(rows[:, integrate.CHANNELS.index("mesh_phase")]), 1.0)
    n = len(before)
    np.testing.assert_allclose(dphase[:n - 1], _mesh_frequency_hz(CFG) / FS, rtol=1e-6)
    np.testing.assert_allclose(dphase[n:], _mesh_frequency_hz(faster) / FS, rtol=1e-6)
    assert stream.cfg["speed_rpm"] == 3000.0


def test_the_configuration_is_one_copy_the_stepper_holds():
    stream = SensorStream(CFG)
    prepared = stream.prepare(params.updated(CFG, {"speed_rpm": 900.0}))
    assert stream.cfg["speed_rpm"] == 1500.0   # preparing changes nothing
    stream.apply(prepared)
    assert stream.cfg["speed_rpm"] == stream.stepper.config["speed_rpm"] == 900.0
    assert dict(stream.cfg) == dict(stream.stepper.config)
    with pytest.raises(TypeError):
        stream.cfg["speed_rpm"] = 1.0   # read-only: no copy can drift from the stepper's


def test_divergence_stops_the_stream_with_an_error():
    stream = SensorStream(CFG)
    good = _run(stream, 2)
    system = stream.stepper.system
    unstable = system.params.copy()
    unstable[I_ZETA] = -2.0   # negative mesh damping: the state grows without bound
    stream.stepper.apply(stream.stepper.prepared(stream.cfg, dataclasses.replace(
        system, params=unstable)))
    emitted = stream.samples_emitted
    failed = _run(stream, 3, first=3)
    assert [o.topic for o in failed] == ["/diagnostics"]   # at once, and only once
    (status,) = failed[0].message.status
    assert status.level == messages.LEVELS["ERROR"] and "diverged" in status.message
    assert not stream.healthy and stream.samples_emitted == emitted
    later = stream.tick(100, diagnostics=True)
    assert [o.topic for o in later] == ["/diagnostics"]
    assert later[0].message.status[0].level == messages.LEVELS["ERROR"]
    for rows in _waveform(good):
        assert np.isfinite(rows).all()


def test_the_first_real_time_factor_counts_from_the_first_samples(monkeypatch):
    """Made at wall time 100 s, first stepped at 200 s, a second of samples reported at 201 s:
    a real-time factor of 1 (it counted from the stream's making: 0.01)."""
    from gear_vibration_sim.ros import stream as stream_module

    wall = [100.0]
    monkeypatch.setattr(stream_module.time, "monotonic", lambda: wall[0])
    stream = SensorStream(CFG, "gear_vibration")
    wall[0] = 200.0
    stream.tick(round(CFG["sample_rate_hz"]) - 1, diagnostics=False)
    wall[0] = 201.0
    out = stream.tick(1, diagnostics=True)
    (status,) = _statuses(out, "gear_vibration: gear vibration simulation")
    values = {kv.key: kv.value for kv in status.values}
    assert float(values["real_time_factor"]) == pytest.approx(1.0, abs=1e-3)


def test_diagnostics_show_the_profile_position_and_adc_clipping():
    cfg = params.updated(CFG, {"speed_profile": "ramp", "speed_profile_end_rpm": 2500.0,
                               "speed_profile_duration_s": 2.0, "adc_full_scale_m_s2": 5.0})
    stream = SensorStream(cfg, "gear_vibration")
    out = _run(stream, 51)   # 1.02 s
    (status,) = [s for o in out if o.topic == "/diagnostics" for s in o.message.status
                 if s.name == "gear_vibration: gear vibration simulation"]
    values = {kv.key: kv.value for kv in status.values}
    t = float(values["simulated_time_s"])
    speed = 1500.0 + 1000.0 * t / 2.0
    assert values["speed_profile"] == f"ramp {100 * t / 2.0:.0f} % ({speed:.6g} rpm)"
    assert float(values["speed_rpm"]) == pytest.approx(speed, rel=1e-5)   # not the nominal
    assert float(values["load_torque_nm"]) == CFG["load_torque_nm"]
    # the span of ±2.5 m/s² clips most of the housing signal: the status says so
    assert status.level == messages.LEVELS["WARN"] and "ADC clipping" in status.message
    assert 0.5 < float(values["adc_clipped_share"]) <= 1.0
    assert float(values["mesh_frequency_hz"]) == pytest.approx(
        cfg["teeth_sun"] * speed / 60.0, rel=1e-5)   # printed to 6 digits
    assert 0 < int(values["adc_clipped_samples"]) <= stream.stepper.adc_clipped_samples


# --- derived topics: vibration, spectrum, condition indicators, faults ------------------------

def _topic(out, topic):
    return [o for o in out if o.topic == topic]


def _statuses(out, name):
    return [s for o in _topic(out, "/diagnostics") for s in o.message.status if s.name == name]


def test_vibration_topic_is_channel_major_and_holds_the_waveform_columns():
    stream = SensorStream(CFG)
    out = _run(stream, 5)
    views = _topic(out, "vibration")
    assert len(views) == len(_topic(out, "waveform")) == 5
    for view, rows in zip(views, _waveform(out), strict=True):
        msg = view.message
        channels = msg.layout.dim[0].label.split(",")
        n = msg.layout.dim[1].size
        assert msg.layout.dim[1].label == messages.SAMPLES_LABEL and n == len(rows)
        assert channels[0] == next(c for c in ("housing_acceleration_m_s2",
                                               "y1_acceleration_m_s2") if c in integrate.CHANNELS)
        assert channels[-1] == "time_s" and msg.layout.dim[1].stride == n
        data = np.asarray(msg.data)
        for j, name in enumerate(channels):   # channel j is the contiguous slice j n .. (j+1) n
            np.testing.assert_array_equal(data[j * n:(j + 1) * n],
                                          rows[:, integrate.CHANNELS.index(name)])


def test_recent_samples_hold_the_last_window_in_order_and_measure_a_tone():
    from gear_vibration_sim.ros.live_views import RecentSamples

    fs, amplitude, f_hz = 1000.0, 2.5, 123.0
    t = np.arange(3500) / fs
    x = 0.7 + amplitude * np.sin(2 * np.pi * f_hz * t + 0.3)
    recent = RecentSamples(1000)
    for chunk in np.split(x, [7, 700, 1999, 2000, 3100]):   # wraps around, one chunk > window
        recent.push(chunk)
    assert recent.full and recent.count == x.size
    np.testing.assert_array_equal(recent.values(), x[-1000:])
    spec = recent.spectrum(fs)
    k = int(np.argmax(spec.amplitude))
    assert spec.frequency[k] == f_hz and spec.amplitude[k] == pytest.approx(amplitude, rel=1e-9)
    assert spec.amplitude[0] == pytest.approx(0.0, abs=1e-9)   # the mean is removed


def test_spectrum_of_the_last_second_shows_the_mesh_frequency():
    # a noise-free ideal accelerometer: the housing's steady response is periodic too
    stream = SensorStream(params.updated(CFG, {"accelerometer_noise_density": 0.0,
                                               "adc_bits": 0}))
    out = _run(stream, 101)   # 2.02 s: diagnostics at 1 s and 2 s
    spectra = _topic(out, "spectrum")
    assert len(spectra) == len(_statuses(out, "gear_vibration: gear vibration simulation")) == 2
    rows = np.vstack(_waveform(out))
    channel = integrate.CHANNELS.index(spectra[-1].message.layout.dim[0].label)
    # the last second before the spectrum's time
    last = rows[rows[:, 0] <= (spectra[-1].time_ns) / 1e9 + 1e-12][-round(FS):, channel]
    msg = spectra[-1].message
    amplitude = np.asarray(msg.data)
    label, first, df = msg.layout.dim[1].label.split(":")
    assert (label, float(first), float(df)) == ("frequency_hz", 0.0, 1.0)
    assert msg.layout.dim[1].size == amplitude.size == round(FS) // 2 + 1
    # a second method: the amplitude of the mesh-frequency component by a rectangular-window
    # projection (the steady response is periodic in the shaft period, 1/25 s: every
    # component sits on a 1 Hz bin, where the Hann window neither leaks nor loses)
    f_mesh = _mesh_frequency_hz(CFG)
    t = np.arange(last.size) / FS
    projected = 2 * abs(np.mean((last - last.mean()) * np.exp(-2j * np.pi * f_mesh * t)))
    k = round(f_mesh / float(df))
    assert amplitude[k] == pytest.approx(projected, rel=1e-6)
    assert amplitude[k] > 10 * np.median(amplitude) and amplitude[k] == amplitude[k - 3:k + 4].max()


def test_diagnostics_label_the_run_with_its_faults():
    from gear_vibration_sim.faults import Faults, describe

    def values(cfg):
        (status,) = SensorStream(cfg).tick(1, diagnostics=True)[-1].message.status
        return {kv.key: kv.value for kv in status.values}

    def faults_value(cfg):
        return values(cfg)["faults"]

    assert faults_value(CFG) == "none" == describe(Faults())
    cracked = params.updated(CFG, {"crack_tooth": 3, "crack_depth_m": 1e-3,
                                   "accuracy_grade": 6, "accuracy_seed": 7})
    assert faults_value(cracked) == ("crack driving tooth 3 depth 1 mm at 45°; "
                                     "accuracy grade 6 seed 7")
    # what each gear's monitor is to find: the crack on the driving gear's teeth only
    assert (values(cracked)["condition_driving"], values(cracked)["condition_driven"]) == (
        "crack", "healthy")
    worn = Faults(wear_depth_driven_m=1e-5, eccentricity_driving_m=2e-5,
                  eccentricity_phase_driving_deg=30.0, spall_gear="driven", spall_tooth=2,
                  spall_length_m=2e-3, spall_width_ratio=0.25, breakage_tooth=4,
                  breakage_ratio=0.5)
    assert describe(worn) == ("spall driven tooth 2 length 2 mm width 0.25 of the face at 0 mm; "
                              "breakage driving tooth 4 0.5 of the addendum; wear driven 0.01 mm; "
                              "eccentricity driving 0.02 mm at 30°")


needs_angle = pytest.mark.skipif(
    "driving_angle_rad" not in integrate.CHANNELS,
    reason="the live condition indicators need the waveform channel driving_angle_rad "
           "(integrate.CHANNELS has none yet)")


@needs_angle
def test_indicators_once_per_block_as_the_whole_run_gives_them():
    from gear_vibration_sim.integrate import vibration_channel
    from gear_vibration_sim.monitoring import FIELDS, NAMES, monitor_signal

    revolutions = 5
    cfg = params.updated(CFG, {"monitor_revolutions": revolutions})
    stream = SensorStream(cfg, "gear_vibration")
    out = _run(stream, 75)   # 1.5 s: 37.5 revolutions of the driving gear at 1500 rpm
    numeric = _topic(out, "condition_indicators")
    statuses = _statuses(out, "gear_vibration: condition indicators")
    assert len(numeric) == len(statuses) >= 6
    rows = np.vstack(_waveform(out))
    x = rows[:, integrate.CHANNELS.index(vibration_channel(integrate.CHANNELS))]
    angle = rows[:, integrate.CHANNELS.index("driving_angle_rad")]
    whole = monitor_signal(rows[:, 0], x, angle, CFG["teeth_sun"], revolutions,
                           points=stream.monitor.points, settle_s=stream.monitor.settle_s)
    assert whole[0].start_s >= stream.monitor.settle_s > 0
    assert len(whole) >= len(numeric)   # the live ones wait for the interpolation's margin
    for msg, status, block in zip(numeric, statuses, whole[:len(numeric)], strict=True):
        assert msg.message.layout.dim[0].label.split(",") == list(FIELDS)
        values = dict(zip(FIELDS, msg.message.data, strict=True))
        text = {kv.key: float(kv.value) for kv in status.values}
        assert values["first_revolution"] == block.first_revolution
        assert values["revolutions"] == revolutions
        assert values["shaft_speed_rpm"] == pytest.approx(CFG["speed_rpm"], rel=1e-9)
        for name in NAMES:
            expected = getattr(block.indicators, name)
            assert values[name] == pytest.approx(expected, rel=1e-9, nan_ok=True)
            assert text[name] == pytest.approx(expected, rel=1e-8, nan_ok=True)
        assert text["start_s"] == pytest.approx(block.start_s, abs=1e-9)
        assert status.level == messages.LEVELS["OK"] and "clipped" not in status.message


@needs_angle
def test_only_the_blocks_that_hold_a_clipped_sample_are_marked(monkeypatch):
    """Ticks of a second (time_scale 0 publishes such), the ADC clipping only each tick's
    first and last sample: the blocks that span a tick's edge are WARN, the others OK (a span
    per tick marked every block, an outside review)."""
    import itertools

    from gear_vibration_sim.ros import stream as stream_module

    stream = SensorStream(params.updated(CFG, {"monitor_revolutions": 5}), "gear_vibration")
    count = itertools.count(1)          # the ADC's count: it clipped in every tick
    monkeypatch.setattr(type(stream.stepper), "adc_clipped_samples",
                        property(lambda self: next(count)))

    def edges_only(values, full_scale, bits):
        mask = np.zeros(np.shape(values), dtype=bool)
        mask[[0, -1]] = True
        return mask
    monkeypatch.setattr(stream_module.sensor, "at_end_codes", edges_only)
    out = []
    for _ in range(4):
        out += stream.tick(round(CFG["sample_rate_hz"]))
    edges = [t for rows in _waveform(out) for t in (rows[0, 0], rows[-1, 0])]
    statuses = _statuses(out, "gear_vibration: condition indicators")
    assert len(statuses) > 10
    for status in statuses:
        values = {kv.key: float(kv.value) for kv in status.values if kv.key.endswith("_s")}
        spans = any(values["start_s"] <= t <= values["end_s"] for t in edges)
        assert status.level == messages.LEVELS["WARN" if spans else "OK"], values
    assert sum(s.level == messages.LEVELS["WARN"] for s in statuses) <= 6


@needs_angle
def test_samples_at_an_end_code_the_adc_did_not_clip_leave_the_blocks_ok(monkeypatch):
    """Every sample reads as at an end code, but the ADC's own count stays 0 (an end code is
    reached unclipped within half a step of it): no block is WARN."""
    from gear_vibration_sim.ros import stream as stream_module

    monkeypatch.setattr(stream_module.sensor, "at_end_codes",
                        lambda values, full_scale, bits: np.ones(np.shape(values), dtype=bool))
    stream = SensorStream(params.updated(CFG, {"monitor_revolutions": 5}), "gear_vibration")
    statuses = _statuses(_run(stream, 50), "gear_vibration: condition indicators")
    assert statuses and stream.stepper.adc_clipped_samples == 0
    assert all(s.level == messages.LEVELS["OK"] for s in statuses)


@needs_angle
def test_a_block_the_adc_clipped_is_marked():
    """Indicators of a clipped channel (a saturated housing signal reads kurtosis 1.2, crest
    factor 1.41: a square wave's) are WARN, from the block that holds the first clipped
    sample; the blocks before stay OK."""
    stream = SensorStream(params.updated(CFG, {"monitor_revolutions": 5}), "gear_vibration")
    before = _statuses(_run(stream, 50), "gear_vibration: condition indicators")
    changed_s = stream.sim_time_s
    stream.update(params.updated(stream.cfg, {"adc_full_scale_m_s2": 5.0}))
    after = _statuses(_run(stream, 50, first=51), "gear_vibration: condition indicators")
    assert before and after
    for status in before + after:
        end_s = float({kv.key: kv.value for kv in status.values}["end_s"])
        clipped = end_s > changed_s
        assert status.level == messages.LEVELS["WARN" if clipped else "OK"], end_s
        assert ("the ADC clipped the channel within the block" in status.message) is clipped


@needs_angle
def test_the_monitor_grid_holds_the_slowest_speed_of_the_run():
    """The monitor's points are those of the slowest speed (live_views.monitor_points): a live
    drop from 1500 to 600 rpm (2560 samples per revolution, which 1024 points fold) puts the
    monitor on 4096 points; a rise keeps its grid; a speed profile down to 600 rpm starts on
    4096."""
    stream = SensorStream(params.updated(CFG, {"monitor_revolutions": 2}))
    assert stream.monitor is not None and stream.monitor.points == 1024
    stream.update(params.updated(stream.cfg, {"speed_rpm": 3000.0}))
    assert stream.monitor.points == 1024
    stream.update(params.updated(stream.cfg, {"speed_rpm": 600.0}))
    assert stream.monitor.points == 4096
    stream.update(params.updated(stream.cfg, {"speed_rpm": 1500.0}))
    assert stream.monitor.points == 4096
    ramp = params.updated(CFG, {"monitor_revolutions": 2, "speed_profile": "ramp",
                                "speed_profile_end_rpm": 600.0,
                                "speed_profile_duration_s": 10.0})
    assert SensorStream(ramp).monitor.points == 4096


@needs_angle
@pytest.mark.parametrize("start, change", [({}, {"load_torque_nm": 300.0}),
                                           ({"accuracy_grade": 6}, {"accuracy_grade": 0})],
                         ids=["load", "other_gears"])
def test_a_live_change_restarts_the_blocks_after_its_transient_and_a_growing_fault_keeps_na4(
        start, change):
    """A live load change (100 -> 300 N·m: another operating condition) or other gears put in
    (ISO class 6 teeth, then class 0: faults.replacement): the monitor's blocks after it are those
    that the samples from the change alone give, from a settling time after it (the transient
    stays out) with NA4's own ensemble, the revolutions counted from the run's start
    (monitor_signal of those samples on the run's unwrapped angle: a second run of the same
    pipeline). A live crack later is damage on the running gears: no block holds its switch
    either (the next starts a settling time after it; a block holding a wear step's transient
    had inflated the ensemble's variance: NA4 0.005-0.010 for the rest of the run, an outside
    review), and NA4's ensemble goes on, trending the fault: each later block's NA4 is its
    residual's fourth moment over the mean squared variance of every block since the first
    change (Zakrajsek 1993, computed here from the blocks' residuals). Each block is labelled
    with the load it ran at. With the class 6 ensemble kept (an outside review), the perfect
    teeth's NA4 read 0.32, then 1e-15 to 5e-15, against 2.6-3.2 for their near-Gaussian
    residue."""
    from gear_vibration_sim.monitoring import FIELDS, monitor_signal
    from gear_vibration_sim.monitoring.indicators import central_moment
    from gear_vibration_sim.ros import live_views

    stream = SensorStream(params.updated(CFG, {"monitor_revolutions": 2, **start}))
    out = _run(stream, 25)
    change_s = stream.stepper.time_s
    stream.update(params.updated(stream.cfg, change))
    since = _run(stream, 40, first=26)
    crack_s = stream.stepper.time_s
    stream.update(params.updated(stream.cfg, {"crack_depth_m": 1e-3}))
    since += _run(stream, 20, first=66)
    rows = np.vstack(_waveform(out + since))
    angle = np.unwrap(rows[:, integrate.CHANNELS.index("driving_angle_rad")])
    angle[np.searchsorted(rows[:, 0], crack_s)] = np.nan      # the crack's cut
    x = rows[:, integrate.CHANNELS.index(integrate.vibration_channel(integrate.CHANNELS))]
    settle_s = live_views.monitor_settling_s(stream.cfg, integrate.CHANNELS,
                                             stream.stepper.system)
    later = rows[:, 0] >= change_s - 0.5 / FS
    load = rows[:, integrate.CHANNELS.index("load_torque_nm")]
    alone = monitor_signal(rows[later, 0], x[later], angle[later], CFG["teeth_sun"], 2,
                           points=stream.monitor.points, settle_s=change_s + settle_s,
                           step_settle_s=settle_s, load_torque_nm=load[later],
                           kept_s=(crack_s,))
    cracked = [b for b in alone if b.start_s > crack_s]
    assert len(cracked) >= 3 and cracked[0].start_s >= crack_s + settle_s
    assert all(b.end_s <= crack_s or b.start_s >= crack_s + settle_s for b in alone)
    variances = [central_moment(b.components.residual, 2) for b in alone]
    for b in cracked:
        k = alone.index(b)
        assert b.indicators.na4 == pytest.approx(
            central_moment(b.components.residual, 4) / np.mean(variances[:k + 1]) ** 2,
            rel=1e-9)
    live = [dict(zip(FIELDS, m.message.data, strict=True))
            for m in _topic(since, "condition_indicators")]
    assert len(live) >= 12 and len(alone) - 1 <= len(live) <= len(alone)
    # the first whole revolution after the transient, counted from the run's start (25 rev/s)
    assert live[0]["start_s"] >= change_s + settle_s
    assert live[0]["first_revolution"] == math.ceil((change_s + settle_s) * 25.0)
    assert [v["load_torque_nm"] for v in live] == pytest.approx(
        [change.get("load_torque_nm", 100.0)] * len(live))
    for values, block in zip(live, alone[:len(live)], strict=True):
        np.testing.assert_allclose([values[n] for n in FIELDS], block.values(), rtol=1e-9,
                                   atol=1e-12)     # speed_variation: round-off of 0
    if "accuracy_grade" in change:     # the healthy blocks before the crack's
        healthy = [v["na4"] for v in live if v["end_s"] <= change_s + 40 * TICK_S]
        assert len(healthy) >= 8 and all(2.0 < v < 4.5 for v in healthy), healthy


@needs_angle
def test_a_live_change_of_the_block_length_counts_the_revolutions_on():
    """monitor_revolutions 2 -> 3 while the node runs (25 rev/s): the blocks after the change
    are of 3 revolutions, back to back, their first revolution counted from the run's start
    (the first whole revolution after the change, ceil(25 t)) as the blocks before it were,
    not from 1 again (an outside review: a new monitor counted from its first sample), and
    their start times agree with their numbers."""
    from gear_vibration_sim.monitoring import FIELDS

    stream = SensorStream(params.updated(CFG, {"monitor_revolutions": 2}))
    before = [dict(zip(FIELDS, m.message.data, strict=True))
              for m in _topic(_run(stream, 25), "condition_indicators")]
    change_s = stream.stepper.time_s
    stream.update(params.updated(stream.cfg, {"monitor_revolutions": 3}))
    after = [dict(zip(FIELDS, m.message.data, strict=True))
             for m in _topic(_run(stream, 30, first=26), "condition_indicators")]
    assert before and [b["revolutions"] for b in before] == [2] * len(before)
    assert len(after) >= 4 and [a["revolutions"] for a in after] == [3] * len(after)
    first = [a["first_revolution"] for a in after]
    assert first[0] >= before[-1]["first_revolution"] + 2
    assert first[0] == math.ceil(change_s * 25.0) or first[0] == math.ceil(change_s * 25.0) + 1
    assert np.all(np.diff(first) == 3)
    np.testing.assert_allclose([a["start_s"] for a in after], np.array(first) / 25.0,
                               atol=2 / FS)


_LOADED_PROBE = """
from gear_vibration_sim import model, params
from gear_vibration_sim.ros.stream import SensorStream
before = len(model._pair_columns.signatures)
SensorStream(params.defaults())
print(before, len(model._pair_columns.signatures))
"""


@pytest.mark.skipif(os.environ.get("NUMBA_DISABLE_JIT") == "1", reason="needs compilation")
def test_the_stream_loads_a_live_faults_kernel_at_start_up():
    """A live fault with deviations (wear, eccentricity, an accuracy grade) needs the per-pair
    kernel tables (model._pair_columns): a new process's stream has it loaded before its first
    tick, as it has the stepping kernel, so the first such change does not load it (0.1 s from
    the cache, a compilation on a cold one: an outside review measured 1.94 s)."""
    out = subprocess.run([sys.executable, "-c", _LOADED_PROBE], capture_output=True,
                         text=True, check=True, timeout=600).stdout.split()
    assert out[-2:] == ["0", "1"]


@needs_angle
@pytest.mark.parametrize("change", [{"monitor_revolutions": 3},
                                    {"monitor_settle_time_constants": 10.1},
                                    {"monitor_revolutions": 0}])
@pytest.mark.parametrize("transient", ["profile step", "live load change"])
def test_a_live_monitor_change_keeps_the_wait_for_a_transient(change, transient):
    """A load step at 0.6 s (a steps profile, or a live change of load_torque_nm), then, 0.02 s
    later, a live change of monitor_revolutions or monitor_settle_time_constants, or the
    monitor switched off and on again at once: no block starts within the step's settling time (an
    outside review: the change reset the wait to the settling time from the run's start, and
    the first block started at 0.64 s instead of after 0.659)."""
    from gear_vibration_sim.monitoring import FIELDS
    from gear_vibration_sim.ros import live_views

    steps = {"load_profile": "steps", "load_profile_steps": "0.6:300"}
    stream = SensorStream(params.updated(CFG, {"monitor_revolutions": 2,
                                               **(steps if transient == "profile step"
                                                  else {})}))
    _run(stream, 30)
    if transient == "live load change":
        stream.update(params.updated(stream.cfg, {"load_torque_nm": 300.0}))
    _run(stream, 1, first=31)
    stream.update(params.updated(stream.cfg, change))
    if change.get("monitor_revolutions") == 0:                    # and on again at once
        stream.update(params.updated(stream.cfg, {"monitor_revolutions": 2}))
    settle_s = live_views.monitor_settling_s(stream.cfg, integrate.CHANNELS,
                                             stream.stepper.system)
    after = [dict(zip(FIELDS, m.message.data, strict=True))
             for m in _topic(_run(stream, 25, first=32), "condition_indicators")]
    assert after and after[0]["start_s"] >= 0.6 + settle_s - 1 / FS


@needs_angle
@pytest.mark.parametrize("first", [0, 2])         # off from the start; on, then off at 0.3 s
def test_a_monitor_switched_on_within_a_run_counts_from_the_runs_start(first):
    """monitor_revolutions 0 -> 2 at 0.5 s (25 rev/s): the new monitor's first block starts at
    the first whole revolution after its settling time (from t = 0), numbered from the run's
    start as a monitor running from it numbers it (an outside review: from 1 again), whether
    the monitor was off from the start or switched off at 0.3 s (the stream then counts on
    from the old monitor's angle)."""
    from gear_vibration_sim.monitoring import FIELDS

    stream = SensorStream(params.updated(CFG, {"monitor_revolutions": first}))
    if first:
        _run(stream, 15)
        stream.update(params.updated(stream.cfg, {"monitor_revolutions": 0}))
        _run(stream, 10, first=16)
    else:
        _run(stream, 25)
    assert stream.monitor is None
    stream.update(params.updated(stream.cfg, {"monitor_revolutions": 2}))
    after = [dict(zip(FIELDS, m.message.data, strict=True))
             for m in _topic(_run(stream, 20, first=26), "condition_indicators")]
    first = [a["first_revolution"] for a in after]
    assert len(after) >= 3 and first[0] >= 13 and np.all(np.diff(first) == 2)
    np.testing.assert_allclose([a["start_s"] for a in after], np.array(first) / 25.0,
                               atol=2 / FS)


@needs_angle
def test_the_node_restarts_its_blocks_at_a_step_of_its_load_profile():
    """A ``steps`` load profile (100 -> 300 N·m at 0.6 s) of a cracked gear: no block spans the
    step, the first after it starts a settling time later, and NA4 (its own ensemble) reads
    the steady gear's within 2 % (an outside review: the block over the step read 421 and
    every later one 0.03-0.09)."""
    from gear_vibration_sim.monitoring import FIELDS
    from gear_vibration_sim.ros import live_views

    cfg = params.updated(CFG, {"monitor_revolutions": 2, "crack_depth_m": 1e-3,
                               "load_profile": "steps", "load_profile_steps": "0.6:300"})
    stream = SensorStream(cfg)
    blocks = [dict(zip(FIELDS, m.message.data, strict=True))
              for m in _topic(_run(stream, 60), "condition_indicators")]
    settle_s = live_views.monitor_settling_s(cfg, integrate.CHANNELS, stream.stepper.system)
    before = [b for b in blocks if b["end_s"] <= 0.6]
    after = [b for b in blocks if b["start_s"] > 0.6]
    assert len(before) + len(after) == len(blocks) and len(before) >= 5 and len(after) >= 5
    assert after[0]["start_s"] >= 0.6 + settle_s
    steady = np.mean([b["na4"] for b in before])
    np.testing.assert_allclose([b["na4"] for b in after], steady, rtol=0.02)


@needs_angle
def test_the_steps_of_a_long_file_are_searched_as_the_samples_come(tmp_path):
    """A 600 s load file with a jump every 7 s: the stream searches its steps a window of
    STEP_SEARCH_WINDOWS settling times at a time as the ticks reach them (a search of the
    whole file on every live change, between two ticks, took seconds and a gigabyte), and
    the windows together give the steps of one search over the run, each once."""
    from gear_vibration_sim import operating
    from gear_vibration_sim.ros.stream import STEP_SEARCH_WINDOWS

    t = np.arange(0.0, 600.0, 0.01)
    load = 200.0 + 50.0 * (np.floor(t / 7.0) % 2)
    path = tmp_path / "load.csv"
    np.savetxt(path, np.column_stack([t, load]), delimiter=",",
               header="time_s,load_torque_nm", comments="")
    stream = SensorStream(params.updated(CFG, {"monitor_revolutions": 2,
                                               "load_profile": "file",
                                               "load_profile_file": str(path)}))
    window_s = STEP_SEARCH_WINDOWS * stream._settle_s
    assert 10.0 < window_s < 300.0 and stream._steps_s.size == 0   # nothing searched yet
    whole = operating.profile_steps(stream.stepper.load_profile, -1.0 / FS, 700.0,
                                    stream._settle_s)
    assert len(whole) == 2 * 85   # each jump's two rows
    for to_s in np.arange(0.0, 650.0, 3.7):
        stream._search_steps(float(to_s))
        assert stream._steps_searched_s > to_s
        found = stream._steps_s[stream._steps_s <= to_s]
        assert list(found) == [s for s in whole if s <= to_s]
    assert stream._steps_searched_s < 650.0 + window_s + 1.0
    assert list(stream._steps_s) == whole


def test_a_sample_rate_change_is_refused_naming_the_field():
    stream = SensorStream(CFG)
    with pytest.raises(ParameterError, match=r"sample_rate_hz.*fixed while streaming"):
        stream.prepare(params.updated(CFG, {"sample_rate_hz": 20000.0}))


@needs_angle
def test_each_profile_step_restarts_the_monitor_once_whatever_the_ticks():
    """A step belongs to the tick that holds the first sample at or after it: split across
    ticks of any size, at a late time where a tick's own bounds differ by an ulp (an outside
    review: at 100 kHz after 591 s a step fell between two ticks and was lost), each step
    restarts the monitor exactly once, at that sample."""
    stream = SensorStream(params.updated(CFG, {"monitor_revolutions": 2}))
    fs = stream.sample_rate_hz
    first = 59090556 + 10000
    times = (first + np.arange(20000)) / fs
    steps = np.array([(first + 9999) / fs + 0.1 - 0.1, times[12345] - 0.3 / fs])
    restarts, fed = [], []

    class Monitor:
        def feed(self, t, x, a, load):
            fed.append(t.copy())
            return []

        def restart(self, settle_s, continuous=False, points=None):
            restarts.append((len(np.concatenate(fed)) if fed else 0, settle_s))

    stream.monitor, stream._steps_s, stream._fed_s = Monitor(), steps, times[0] - 1 / fs
    rows = np.zeros((times.size, len(integrate.CHANNELS)))
    rows[:, 0] = times
    for cuts in ([9999, 10000], [5000, 10000, 12345, 12346, 17000]):
        restarts.clear()
        fed.clear()
        stream._fed_s = times[0] - 1 / fs
        for part in np.split(np.arange(times.size), cuts):
            stream._monitor_rows(stream.monitor, rows[part], rows[part, 1])
            stream._fed_s = float(times[part[-1]])
        at = [int(np.searchsorted(times, s - 1e-6 / fs)) for s in steps]
        assert [n for n, _ in restarts] == at
        np.testing.assert_array_equal(np.concatenate(fed), times)


@needs_angle
def test_a_live_drop_below_the_grid_refines_it_after_the_transient():
    """A live drop to 600 rpm, slower than the 1024 points hold: the next block is on 4096
    points, starts a settling time after the change and counts the revolutions on."""
    from gear_vibration_sim.monitoring import FIELDS
    from gear_vibration_sim.ros import live_views

    stream = SensorStream(params.updated(CFG, {"monitor_revolutions": 2}))
    before = [dict(zip(FIELDS, m.message.data, strict=True))
              for m in _topic(_run(stream, 21), "condition_indicators")]
    change_s = stream.stepper.time_s
    stream.update(params.updated(stream.cfg, {"speed_rpm": 600.0}))
    settle_s = live_views.monitor_settling_s(stream.cfg, integrate.CHANNELS,
                                             stream.stepper.system)
    after = [dict(zip(FIELDS, m.message.data, strict=True))
             for m in _topic(_run(stream, 30, first=22), "condition_indicators")]
    assert stream.monitor.points == 4096 and after
    assert after[0]["start_s"] >= change_s + settle_s
    assert after[0]["first_revolution"] > before[-1]["first_revolution"]
    np.testing.assert_allclose([v["shaft_speed_rpm"] for v in after], 600.0, rtol=1e-9)


@needs_angle
def test_indicators_are_off_at_zero_revolutions_and_restart_on_a_live_change():
    stream = SensorStream(params.updated(CFG, {"monitor_revolutions": 0}))
    assert stream.monitor is None and not _topic(_run(stream, 30), "condition_indicators")
    stream.update(params.updated(stream.cfg, {"monitor_revolutions": 2}))
    assert stream.monitor is not None and stream.monitor.revolutions == 2
    later = _topic(_run(stream, 30, first=31), "condition_indicators")
    assert later
    for m in later:
        values = dict(zip(m.message.layout.dim[0].label.split(","), m.message.data, strict=True))
        assert values["revolutions"] == 2


@pytest.mark.parametrize("channels", ["", "time_s,housing_acceleration_m_s2,tacho_driving"],
                         ids=["every channel", "sensor-only"])
def test_building_a_ticks_messages_runs_no_python_per_sample(channels):
    """The fleet issue's "messages built without per-sample Python work": the lines of the
    package's Python that SensorStream.tick executes for rows already advanced (as the fleet
    hands them over) are as many for 2560 samples as for 256 (sys.settrace counts every line
    run; numpy's work on the arrays runs none)."""
    import sys
    from pathlib import Path

    package = str(Path(integrate.__file__).parent)

    def lines_run(n: int) -> int:
        stream = SensorStream(params.updated(params.defaults(), {
            "channels": channels, "monitor_revolutions": 0}))
        stream.tick(64, diagnostics=False)                       # past the first tick's setup
        rows = integrate.advance_all([stream.stepper], [n])[0]
        count = 0

        def trace(frame, event, _arg):
            nonlocal count
            if frame.f_code.co_filename.startswith(package):
                count += event == "line"
                return trace
            return None

        sys.settrace(trace)
        try:
            out = stream.tick(n, False, rows)
        finally:
            sys.settrace(None)
        assert sum(messages.parse_waveform(m.message)[1].shape[0] for m in out
                   if m.topic == "waveform") == n
        return count

    few, many = lines_run(256), lines_run(2560)
    assert few > 50 and many == few, (few, many)   # the trace sees the package: > 50 lines
