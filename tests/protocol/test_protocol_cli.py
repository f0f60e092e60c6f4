"""`rdbot wire`: decode captures to JSON lines, encode packets to hex, one-line errors with status 2."""

import io
import json
import subprocess
import sys

import pytest

from rdbot.cli import main
from rdbot.protocol import Action, CheckedTelemetry, Command, Event, Form, Telemetry

TELEMETRY = Telemetry(170, 5, 19, 200, -90, 1, Event.OBSTACLE, -3, 80)
RDBOT = (sys.executable, "-c", "import sys; from rdbot.cli import main; sys.exit(main())")
CAPTURE = Command(Action.FWD, 180).to_bytes() + b"\x00\xbb\xaa" + TELEMETRY.to_bytes() + Command(5).to_bytes()


def run(capsys, *argv: str) -> tuple[int, str, str]:
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_encode_prints_hex(capsys):
    assert run(capsys, "wire", "encode", "FWD", "180") == (0, "aa 01 b4 00 00 00\n", "")


@pytest.mark.parametrize(
    ("argv", "expected"),
    [(("fwd",), "aa 01 00 00 00 00"), (("5", "-1"), "aa 05 ff ff ff ff"),
     (("Lcd_Msg", "0x6a"), "aa 09 6a 00 00 00"), (("UNLOCK", "007"), "aa 06 07 00 00 00")],
)
def test_encode_takes_names_in_any_case_or_numbers(capsys, argv, expected):
    status, out, _ = run(capsys, "wire", "encode", *argv)
    assert status == 0 and out.strip() == expected


def test_encode_telemetry(capsys):
    status, out, _ = run(
        capsys, "wire", "encode-telemetry", "--left", "170", "--right", "5", "--front", "19", "--imu", "-90",
        "--button", "1", "--event", "obstacle", "--delta", "-3", "--battery", "80",
    )
    assert status == 0 and bytes.fromhex(out) == TELEMETRY.to_bytes()


def decode_lines(out: str) -> tuple[list[dict], dict]:
    lines = [json.loads(line) for line in out.splitlines()]
    return lines[:-1], lines[-1]["summary"]


@pytest.mark.parametrize("as_hex", [True, False])
def test_decode_a_capture_file(capsys, tmp_path, as_hex):
    path = tmp_path / "capture"
    if as_hex:
        path.write_text(CAPTURE.hex(" ", 4) + "\n")
    else:
        path.write_bytes(CAPTURE)
    status, out, _ = run(capsys, "wire", "decode", str(path))
    packets, summary = decode_lines(out)
    assert status == 0
    assert packets == [
        {"offset": 0, "packet": "command", "form": "seed", "action": "FWD", "arg": 180},
        {"offset": 9, "packet": "telemetry", "form": "seed", "left": 170, "right": 5, "front": 19,
         "back": 200, "imu_deg": -90, "button": 1, "event": "OBSTACLE", "delta_cm": -3, "battery": 80},
        {"offset": 21, "packet": "command", "form": "seed", "action": "STOP", "arg": 0},
    ]
    assert summary["format"] == ("hex" if as_hex else "raw")
    # Bytes 170, 5 of the telemetry read "aa 05", a STOP: the command decoder finds it, the output hides it.
    assert summary["telemetry"]["packets"] == 1 and summary["command"]["packets"] == 3
    assert summary["commands_inside_telemetry"] == 1


def test_the_checked_forms_encode_and_decode(capsys, tmp_path):
    status, out, _ = run(capsys, "wire", "encode", "--checked", "FWD", "180")
    assert status == 0 and out.strip() == Command(Action.FWD, 180).to_bytes(Form.CHECKED).hex(" ")
    odometer = CheckedTelemetry(200, 200, 200, 200, 0, 1, Event.NONE, 250, 90)
    path = tmp_path / "capture"
    path.write_bytes(bytes.fromhex(out) + odometer.to_bytes())
    status, out, _ = run(capsys, "wire", "decode", str(path))
    packets, summary = decode_lines(out)
    assert [(p["packet"], p["form"]) for p in packets] == [("command", "checked"), ("telemetry", "checked")]
    assert packets[1]["odometer_cm"] == 250 and summary["command"]["packets"] == 1


def test_decode_reads_stdin(capsys, monkeypatch):
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(TELEMETRY.to_bytes().hex().encode())))
    status, out, _ = run(capsys, "wire", "decode", "--kind", "telemetry")
    packets, summary = decode_lines(out)
    assert status == 0 and [p["imu_deg"] for p in packets] == [-90]
    assert "command" not in summary


def test_decode_of_pure_garbage_reports_the_drops(capsys):
    status, out, _ = run(capsys, "wire", "decode", "--kind", "telemetry", "/dev/null")
    assert status == 0 and decode_lines(out)[0] == []


@pytest.mark.parametrize(
    ("argv", "stdin", "words"),
    [(("encode", "JUMP", "1"), b"", "unknown action 'JUMP'"),
     (("encode", "FWD", "fast"), b"", "ARG must be"),
     (("encode", "FWD", "2147483648"), b"", "arg must be in"),
     (("encode-telemetry", "--imu", "40000"), b"", "--imu"),
     (("encode-telemetry", "--event", "fire"), b"", "unknown event 'fire'"),
     (("encode-telemetry", "--left", "many"), b"", "--left must be an integer"),
     (("decode",), b"bb 01 0", "odd number of digits"),
     (("decode", "/no/such/capture"), b"", "cannot read capture")],
)
def test_bad_input_is_one_line_and_status_2(capsys, monkeypatch, argv, stdin, words):
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(stdin)))
    status, out, err = run(capsys, "wire", *argv)
    assert status == 2 and out == ""
    assert words in err and len(err.strip().splitlines()) == 1


def test_a_real_process_answers_bad_input_without_a_traceback():
    done = subprocess.run([*RDBOT, "wire", "decode"], input=b"bb 01 0", capture_output=True, check=False)
    err = done.stderr.decode()
    assert done.returncode == 2 and "Traceback" not in err
    assert err.strip() == "rdbot: error: hex capture has an odd number of digits (5): every byte needs two"


@pytest.mark.parametrize(("text", "where"), [
    (b"bb c8 zz 12\n", "not hex: 'zz' at line 1 column 7"),
    (b"hello world\n", "not hex: 'hello' at line 1 column 1"),
    (b"aa 01 b4\n00 0x 00\n", "not hex: '0x' at line 2 column 4"),
])
def test_text_that_is_almost_hex_is_refused_where_it_is_not(capsys, tmp_path, text, where):
    path = tmp_path / "capture.txt"
    path.write_bytes(text)
    status, out, err = run(capsys, "wire", "decode", str(path))
    assert status == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert err.startswith(f"rdbot: error: {where}") and "--format raw" in err


def test_format_forces_raw_or_hex(capsys, tmp_path):
    text, binary = tmp_path / "text.txt", tmp_path / "capture.bin"
    text.write_bytes(b"hello world\n")
    binary.write_bytes(CAPTURE)
    status, out, _ = run(capsys, "wire", "decode", "--format", "raw", str(text))
    assert status == 0 and decode_lines(out)[1]["format"] == "raw"
    status, _, err = run(capsys, "wire", "decode", "--format", "hex", str(binary))
    assert status == 2 and "not hex" in err


def test_a_raw_binary_capture_is_still_detected(capsys, tmp_path):
    noise = bytes(range(256)) * 4
    path = tmp_path / "capture.bin"
    path.write_bytes(noise + CAPTURE + noise)
    status, out, _ = run(capsys, "wire", "decode", str(path))
    packets, summary = decode_lines(out)
    assert status == 0 and summary["format"] == "raw"
    assert any(p["packet"] == "telemetry" and p["left"] == 170 and p["imu_deg"] == -90 for p in packets)
    assert any(p["packet"] == "command" and p["action"] == "FWD" and p["arg"] == 180 for p in packets)
