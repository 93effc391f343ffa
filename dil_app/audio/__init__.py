"""Engine-sound synthesis from engine speed and load: pure numpy, testable without a sound card.

The presets (``sounds/*.yaml``) are read by :mod:`dil_app.config.sound_file`.
"""

from dil_app.audio.preset import SoundPreset
from dil_app.audio.synth import EngineSynth, firing_frequency, sound_cues

__all__ = ["EngineSynth", "SoundPreset", "firing_frequency", "sound_cues"]
