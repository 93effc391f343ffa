"""The runtime: loops, sessions, replay and headless runs, wiring the rooms below together."""
