"""The browser view and dashboard of `dil drive` (viser): see :mod:`.viewer`.

``Viewer(course, car, host=, port=, controllers=, gains=)`` serves the course, the car, a
dashboard, the controller panel, live plots and keyboard/mouse driving; the pure parts
(geometry, cameras, dashboard text, plot buffers, the command queue) live in their own
modules and import no viser.
"""

from dil_app.adapters.viewer.viewer import ReplayPanel, Viewer, check_port

__all__ = ["Viewer", "ReplayPanel", "check_port"]
