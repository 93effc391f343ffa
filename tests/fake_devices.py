"""Fakes at the device boundary, shared by the tests: what ``pygame.joystick.Joystick(i)`` returns."""

from __future__ import annotations

G25 = "Logitech G25 Racing Wheel"


class FakeJoystick:
    """A joystick as pygame would open it (the rest, event queue and hot-plug, is pygame's own)."""

    def __init__(self, name: str = G25, axes: int = 4, buttons: int = 20, hats: int = 1, iid: int = 7):
        self.name, self.axes, self.buttons, self.hats, self.iid = name, axes, buttons, hats, iid
        self.opened = 0

    def init(self):
        self.opened += 1

    def get_name(self):
        return self.name

    def get_numaxes(self):
        return self.axes

    def get_numbuttons(self):
        return self.buttons

    def get_numhats(self):
        return self.hats

    def get_instance_id(self):
        return self.iid

    def get_guid(self):
        return "030000006d04000099c2000011010000"
