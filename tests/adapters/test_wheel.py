"""Wheel / pedal / gamepad input: real pygame (SDL dummy drivers) with posted joystick events.

Only opening a joystick is faked (the ``joystick_factory`` boundary); the event queue, its
ordering and the hot-plug events are pygame's own.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import pytest

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

from dil_app.adapters import wheel as W  # noqa: E402
from dil_app.commands import calibrate as C  # noqa: E402
from dil_app.errors import ConfigError, DilError  # noqa: E402
from fake_devices import G25, FakeJoystick  # noqa: E402

pg = W.init_pygame()


@pytest.fixture(autouse=True)
def empty_queue():
    pg.event.clear()
    yield
    pg.event.clear()


def post(kind, **kw):
    pg.event.post(pg.event.Event(kind, **kw))


def axis(a, v, iid=7):
    post(pg.JOYAXISMOTION, instance_id=iid, axis=a, value=v)


def plug(index=0):
    post(pg.JOYDEVICEADDED, device_index=index)


def unplug(iid=7):
    post(pg.JOYDEVICEREMOVED, instance_id=iid)


def factory_of(*devices):
    return lambda i: devices[i]


# ------------------------------------------------------------------ pure mapping
def test_pedal_mapping_range_inversion_dead_zone_and_curve():
    m = W.AxisMap(axis=0, raw_min=-1.0, raw_max=1.0, invert=True, dead_zone=0.1, gamma=2.0)
    assert W.pedal_value(m, 1.0) == 0.0  # Logitech pedal released reads +1
    assert W.pedal_value(m, 0.85) == 0.0  # 7.5 % of travel: inside the dead zone
    assert W.pedal_value(m, -1.0) == pytest.approx(1.0)
    # half travel (raw 0): u = 0.5 -> (0.5 - 0.1) / 0.9 = 0.444..., squared
    assert W.pedal_value(m, 0.0) == pytest.approx((0.4 / 0.9) ** 2)
    assert W.pedal_value(m, -5.0) == pytest.approx(1.0)  # clipped to the range


def test_combined_pedal_axis_splits_into_throttle_and_brake():
    thr = W.AxisMap(axis=1, raw_min=-1.0, raw_max=0.0, invert=True)
    brk = W.AxisMap(axis=1, raw_min=0.0, raw_max=1.0)
    assert (W.pedal_value(thr, 0.0), W.pedal_value(brk, 0.0)) == (0.0, 0.0)
    assert (W.pedal_value(thr, -0.5), W.pedal_value(brk, -0.5)) == (pytest.approx(0.5), 0.0)
    assert (W.pedal_value(thr, 0.75), W.pedal_value(brk, 0.75)) == (0.0, pytest.approx(0.75))


def test_steering_one_to_one_and_scaled():
    smax = math.radians(100.0)
    one = W.SteeringMap(axis=0, invert=True, mode="one_to_one", rotation_deg=900.0)
    # SDL reports left as negative; 0.1 of the half range of a 900 deg wheel = 45 deg, left +
    assert math.degrees(W.steer_angle(one, -0.1, smax)) == pytest.approx(45.0)
    assert math.degrees(W.steer_angle(one, 0.2, smax)) == pytest.approx(-90.0)
    assert math.degrees(W.steer_angle(one, 0.5, smax)) == pytest.approx(-100.0)  # clipped at the car's lock
    scaled = W.SteeringMap(axis=0, invert=True, mode="scaled", rotation_deg=900.0)
    assert math.degrees(W.steer_angle(scaled, -0.1, smax)) == pytest.approx(10.0)
    assert math.degrees(W.steer_angle(scaled, 1.0, smax)) == pytest.approx(-100.0)
    dz = W.SteeringMap(axis=0, dead_zone=0.1, gamma=1.0, mode="scaled")
    assert W.steer_fraction(dz, 0.05) == 0.0
    assert W.steer_fraction(dz, 0.55) == pytest.approx(0.5)
    assert W.steer_fraction(dz, -0.55) == pytest.approx(-0.5)


def test_shipped_presets_load_and_differ_where_the_devices_do():
    names = W.preset_names()
    assert {"g25", "g27", "g29", "gamepad"} <= set(names)
    g25, g29, pad = W.load_preset("g25"), W.load_preset("g29"), W.load_preset("gamepad")
    assert g25.steering.rotation_deg == 900.0 and g25.steering.mode == "one_to_one"
    assert g29.clutch.axis == 1 and g29.throttle.axis == 2 and g29.brake.axis == 3
    assert pad.clutch is None and pad.steering.mode == "scaled"
    assert W.match_preset("Logitech G29 Driving Force Racing Wheel").name == "Logitech G29"
    assert W.match_preset("Xbox 360 Controller").name == "Generic gamepad"
    assert W.match_preset("Thrustmaster T300RS") is None


# ------------------------------------------------------------------ errors
def test_unknown_preset_is_one_line():
    with pytest.raises(DilError) as e:
        W.WheelInput("g28", joystick_factory=factory_of(FakeJoystick()))
    msg = str(e.value)
    assert "\n" not in msg and "'g28'" in msg and "g25" in msg


def test_preset_naming_a_missing_axis_names_file_field_and_device():
    plug()
    with pytest.raises(ConfigError) as e:  # G29 preset's brake is axis 3; this device has 3 axes
        W.WheelInput("g29", joystick_factory=factory_of(FakeJoystick("Cheap Wheel", axes=3)))
    msg = str(e.value)
    assert "\n" not in msg
    assert "g29.yaml" in msg and "brake.axis" in msg and "Cheap Wheel" in msg


def test_preset_naming_a_missing_button(tmp_path):
    text = (W.PRESETS_DIR / "g25.yaml").read_text().replace("shift_up: {button: 4}", "shift_up: {button: 40}")
    p = tmp_path / "many_buttons.yaml"
    p.write_text(text)
    plug()
    with pytest.raises(ConfigError, match=r"many_buttons.yaml: buttons.shift_up.button: button 40 does not exist"):
        W.WheelInput(p, joystick_factory=factory_of(FakeJoystick()))


def test_bad_preset_field_is_one_line(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text((W.PRESETS_DIR / "g25.yaml").read_text().replace("mode: one_to_one", "mode: linear"))
    with pytest.raises(ConfigError, match=r"bad.yaml: steering.mode: must be one of one_to_one, scaled"):
        W.load_preset(p)
    p.write_text((W.PRESETS_DIR / "g25.yaml").read_text().replace("dead_zone: 0.03", "deadzone: 0.03", 1))
    with pytest.raises(ConfigError, match=r"bad.yaml: throttle.deadzone: unknown field \(did you mean 'dead_zone'"):
        W.load_preset(p)


def test_misfitting_device_plugged_later_is_a_message_not_a_crash():
    wi = W.WheelInput("g29", joystick_factory=factory_of(FakeJoystick("Cheap Wheel", axes=3)))
    plug()
    hc = wi.poll()
    assert not hc.connected and "brake.axis" in hc.message


# ------------------------------------------------------------------ events
def test_axes_buttons_and_hat_through_the_g25_preset():
    wi = W.WheelInput(joystick_factory=factory_of(FakeJoystick()))
    assert not wi.poll().connected
    plug()
    axis(0, -0.1)  # wheel 45 deg left
    axis(1, 0.0)  # throttle half way (rest +1, floor -1), dead zone 0.03
    axis(2, 1.0)  # brake released
    axis(3, -1.0)  # clutch floored
    post(pg.JOYBUTTONDOWN, instance_id=7, button=4)  # right paddle
    post(pg.JOYBUTTONUP, instance_id=7, button=4)
    axis(1, -1.0, iid=99)  # another device's axis: ignored
    hc = wi.poll()
    assert hc.connected and hc.has_clutch
    assert hc.device == f"{G25} (preset g25)"
    assert math.degrees(hc.steer) == pytest.approx(45.0)
    assert hc.throttle == pytest.approx((0.5 - 0.03) / 0.97)
    assert hc.brake == 0.0 and hc.clutch == pytest.approx(1.0)
    assert hc.actions == ("shift_up",)
    assert wi.poll().actions == ()  # edge-triggered: once
    post(pg.JOYBUTTONDOWN, instance_id=7, button=5)
    post(pg.JOYBUTTONDOWN, instance_id=7, button=4)
    assert wi.poll().actions == ("shift_down", "shift_up")  # in the order pressed
    wi.close()


def test_hat_direction_as_a_button(tmp_path):
    text = (W.PRESETS_DIR / "gamepad.yaml").read_text().replace(
        "controller_next: {button: 3}", "controller_next: {hat: 0, direction: up}")
    p = tmp_path / "pad.yaml"
    p.write_text(text)
    wi = W.WheelInput(p, joystick_factory=factory_of(FakeJoystick("Xbox 360 Controller", axes=6, buttons=11)))
    plug()
    post(pg.JOYHATMOTION, instance_id=7, hat=0, value=(0, 1))
    post(pg.JOYHATMOTION, instance_id=7, hat=0, value=(1, 1))  # still up: no second edge
    post(pg.JOYHATMOTION, instance_id=7, hat=0, value=(0, 0))
    post(pg.JOYHATMOTION, instance_id=7, hat=0, value=(0, -1))  # down: not bound
    hc = wi.poll()
    assert hc.actions == ("controller_next",)
    assert not hc.has_clutch


def test_gamepad_triggers_and_stick():
    wi = W.WheelInput(joystick_factory=factory_of(FakeJoystick("Xbox 360 Controller", axes=6, buttons=11)))
    plug()
    hc = wi.poll()
    assert hc.device.endswith("(preset gamepad)")
    assert (hc.throttle, hc.brake, hc.steer) == (0.0, 0.0, 0.0)  # at rest before any motion
    axis(5, 1.0)  # right trigger pulled
    axis(2, 0.0)  # left trigger half: u = 0.5 -> (0.5 - 0.04) / 0.96
    axis(0, 1.0)  # stick full right
    hc = wi.poll()
    assert hc.throttle == pytest.approx(1.0)
    assert hc.brake == pytest.approx(0.46 / 0.96)
    assert math.degrees(hc.steer) == pytest.approx(-100.0)  # scaled: full stick = the car's full lock


def test_unknown_joystick_falls_back_to_the_gamepad_layout_with_a_message():
    wi = W.WheelInput(joystick_factory=factory_of(FakeJoystick("Mystery Stick 3000", axes=6, buttons=12)))
    plug()
    hc = wi.poll()
    assert hc.connected and "(preset gamepad)" in hc.device
    assert "Mystery Stick 3000" in hc.message and "calibrate" in hc.message


def test_unknown_device_the_gamepad_layout_does_not_fit_is_a_message():
    plug()
    wi = W.WheelInput(joystick_factory=factory_of(FakeJoystick("Two Axis Stick", axes=2, buttons=4)))
    hc = wi.poll()
    assert not hc.connected
    assert "Two Axis Stick" in hc.message and "dil calibrate" in hc.message and "\n" not in hc.message


def test_hot_plug_unplug_and_replug():
    dev = FakeJoystick()
    wi = W.WheelInput("g25", joystick_factory=factory_of(dev))
    plug()
    axis(1, -1.0)  # throttle floored
    hc = wi.poll()
    assert hc.connected and hc.active and hc.throttle == pytest.approx(1.0)
    unplug()
    hc = wi.poll()
    assert not hc.connected and not hc.active and hc.throttle == 0.0
    assert "unplugged" in hc.message
    axis(1, -1.0)  # a stale event of the old instance after the removal: ignored
    assert not wi.poll().connected
    plug()
    hc = wi.poll()
    assert hc.connected and hc.throttle == 0.0  # re-plugged: at rest until the pedal moves
    assert dev.opened == 2
    axis(1, 0.0)
    assert wi.poll().throttle > 0.4


def test_unplug_and_replug_in_one_poll_keep_their_order():
    wi = W.WheelInput(joystick_factory=factory_of(FakeJoystick(), FakeJoystick(iid=8)))
    plug(0)
    wi.poll()
    unplug(7)
    plug(1)  # comes back as a new instance
    axis(1, -1.0, iid=8)
    hc = wi.poll()
    assert hc.connected and hc.throttle == pytest.approx(1.0)


def test_active_follows_touches_and_lapses():
    wi = W.WheelInput("g25", joystick_factory=factory_of(FakeJoystick()), active_s=3.0)
    plug()
    assert not wi.poll(t=0.0).active  # plugged, nobody touched it
    axis(0, -0.02)  # a 9 deg turn of the wheel: more than jitter
    assert wi.poll(t=1.0).active
    assert wi.poll(t=3.9).active
    assert not wi.poll(t=4.1).active  # 3 s since the touch
    axis(0, -0.0201)  # sensor jitter: not a touch
    assert not wi.poll(t=4.2).active
    axis(2, 0.0)  # brake held half: someone is there however long
    assert wi.poll(t=20.0).active


# ------------------------------------------------------------------ dil calibrate
def _scripted_user(left=-1.0, right=1.0):
    """ask/say functions that play a user with a G25-like device (pedals +1 at rest)."""
    script = {
        "centre the wheel and release": [(0, 0.0), (1, 1.0), (2, 1.0), (3, 1.0)],
        "fully LEFT": [(0, left)],
        "fully RIGHT": [(0, right)],
        "centre the wheel again": [(0, 0.0)],
        "THROTTLE pedal": [(1, -1.0)],
        "release the throttle": [(1, 1.0)],
        "BRAKE pedal": [(2, -0.98)],
        "release the brake": [(2, 1.0)],
        "CLUTCH pedal": [(3, -1.0)],
        "release the clutch": [(3, 1.0)],
    }
    answers = {"rotation": "900", "one to one": "1", "a name": "My G25"}
    presses = {"SHIFT-UP": ("button", 4), "SHIFT-DOWN": ("button", 5), "NEXT CONTROLLER": ("hat", 0),
               "RESETS": ("button", 0)}  # pause: skipped

    def ask(text):
        for key, moves in script.items():
            if key in text:
                for a, v in moves:
                    axis(a, v)
                return ""
        for key, ans in answers.items():
            if key in text:
                return ans
        raise AssertionError(f"unexpected prompt {text!r}")

    said = []

    def say(text):
        said.append(text)
        for key, (kind, i) in presses.items():
            if key in text:
                if kind == "button":
                    post(pg.JOYBUTTONDOWN, instance_id=7, button=i)
                else:
                    post(pg.JOYHATMOTION, instance_id=7, hat=i, value=(0, 1))

    return ask, say, said


def test_calibrate_round_trip_writes_a_preset_that_loads_and_drives(tmp_path):
    src = C.JoystickEvents(0, joystick_factory=factory_of(FakeJoystick()), sleep=lambda s: None,
                           clock=iter(range(1000)).__next__)
    ask, say, _ = _scripted_user()
    preset = C.run_calibration(src, say, ask, button_timeout=3)
    out = tmp_path / "my_g25.yaml"
    loaded = C.write_preset(preset, out, src.name)
    assert loaded.name == "My G25" and loaded.match == (G25,)
    s = loaded.steering
    assert (s.axis, s.raw_min, s.raw_max, s.invert, s.mode, s.rotation_deg) == (0, -1.0, 1.0, True, "one_to_one", 900.0)
    assert (loaded.throttle.axis, loaded.throttle.raw_min, loaded.throttle.raw_max, loaded.throttle.invert) == (
        1, -1.0, 1.0, True)
    assert (loaded.brake.axis, loaded.brake.raw_min, loaded.brake.invert) == (2, -0.98, True)
    assert loaded.clutch.axis == 3
    b = loaded.buttons
    assert b.shift_up.button == 4 and b.shift_down.button == 5 and b.reset.button == 0
    assert (b.controller_next.hat, b.controller_next.direction) == (0, "up")
    assert b.pause is None
    assert out.read_text().startswith("# Device preset for 'Logitech G25 Racing Wheel'")
    # the written file drives: full left is +450 deg of wheel -> the car's +100 deg lock
    pg.event.clear()
    wi = W.WheelInput(out, joystick_factory=factory_of(FakeJoystick()))
    plug()
    axis(0, -1.0)
    axis(2, -0.98)
    post(pg.JOYBUTTONDOWN, instance_id=7, button=5)
    hc = wi.poll()
    assert math.degrees(hc.steer) == pytest.approx(100.0) and hc.brake == pytest.approx(1.0)
    assert hc.actions == ("shift_down",)


def test_calibrate_reversed_wheel_records_no_inversion(tmp_path):
    src = C.JoystickEvents(0, joystick_factory=factory_of(FakeJoystick()), sleep=lambda s: None,
                           clock=iter(range(1000)).__next__)
    ask, say, _ = _scripted_user(left=0.9, right=-0.9)
    preset = C.run_calibration(src, say, ask, button_timeout=3)
    assert (preset.steering.raw_min, preset.steering.raw_max, preset.steering.invert) == (-0.9, 0.9, False)


def test_calibrate_without_a_device_is_one_line():
    if pg.joystick.get_count():
        pytest.skip("a real joystick is connected")
    from dil_app.cli import main

    with pytest.raises(DilError, match="no joystick or wheel connected"):
        C.JoystickEvents(0)
    assert main(["calibrate", "--out", "/nonexistent/x.yaml"]) == 2
    assert not Path("/nonexistent/x.yaml").exists()
