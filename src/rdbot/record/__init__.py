"""Recordings of R.D (MCAP, opened by Foxglove), the live Foxglove view, exact replay, scenario reports.

- `recorder.Recorder`: taps a running brain (and a simulated world) and logs to `sinks`;
- `reader`: reads a recording back, up to the damage of a cut file;
- `replay`: feeds a fresh brain a recording's inputs and compares the commands it sends;
- `report`: a scenario's self-contained HTML page with pictures.
See docs/recording.md.
"""
