"""Who drives the car: the learning autopilot, a person at the controls, and scripted maneuvers."""
