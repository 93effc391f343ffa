"""Engine-sound synthesis from engine speed and load: pure numpy, testable without a sound card."""

from dil_app.audio.preset import SoundPreset, load_sound_preset, shipped_presets
from dil_app.audio.synth import EngineSynth, firing_frequency, sound_cues

__all__ = [
    "EngineSynth", "SoundPreset", "firing_frequency", "load_sound_preset", "shipped_presets", "sound_cues",
]
