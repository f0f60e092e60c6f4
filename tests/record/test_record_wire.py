"""`rdbot wire decode` reads a recording's two wire channels: every packet, with its time."""

from __future__ import annotations

import json
from pathlib import Path

from rdbot.cli import main
from rdbot.protocol import Command, Decoder


def _decode(capsys, *argv: str) -> tuple[list[dict], dict, str]:
    assert main(["wire", "decode", *argv]) == 0
    captured = capsys.readouterr()
    lines = [json.loads(line) for line in captured.out.splitlines()]
    return lines[:-1], lines[-1]["summary"], captured.err


def test_every_packet_of_both_wires_is_decoded_with_its_time(recorded, capsys):
    packets, summary, err = _decode(capsys, str(recorded.path))
    assert err == ""
    commands = [p for p in packets if p["packet"] == "command"]
    telemetry = [p for p in packets if p["packet"] == "telemetry"]
    assert len(telemetry) * 12 == recorded.tally.telemetry_bytes == summary["telemetry"]["bytes_in"]
    sent = Decoder(Command).feed(b"".join(c for _, c in recorded.tally.commands))
    assert [(c["action"], c["arg"]) for c in commands] == [(p.action.name, p.arg) for p in sent]
    times = [p["time_s"] for p in packets]
    assert times == sorted(times) and times[-1] <= round(recorded.sim.now, 6)  # times are to the µs
    assert {c["time_s"] for c in commands} <= {round(now, 6) for now, _ in recorded.tally.commands}
    assert summary["format"] == "mcap" and summary["command"]["crc_failures"] == 0


def test_one_wire_only_and_a_cut_recording(recorded, tmp_path: Path, capsys):
    cut = tmp_path / "cut.mcap"
    data = recorded.path.read_bytes()
    cut.write_bytes(data[: len(data) // 3])
    packets, summary, err = _decode(capsys, str(cut), "--kind", "command")
    assert packets and {p["packet"] for p in packets} == {"command"} and "telemetry" not in summary
    assert err.startswith("rdbot: warning: ") and err.count("\n") == 1 and "damage" in summary


def test_a_recording_on_standard_input_is_refused(recorded, capsys, monkeypatch):
    import io
    import sys

    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(recorded.path.read_bytes())))
    assert main(["wire", "decode"]) == 2
    assert "must be given as a file" in capsys.readouterr().err
