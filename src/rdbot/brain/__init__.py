"""The brain (ESP32 role): `core.BrainCore` wiring localisation, the pilot, safety and the mission."""
