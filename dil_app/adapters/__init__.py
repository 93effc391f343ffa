"""Adapters at the edge: input devices, force feedback, the browser viewer, sound output."""
