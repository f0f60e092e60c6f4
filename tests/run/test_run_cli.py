"""Every CLI mistake a newcomer makes is one `rdbot: error:` line naming the option, exit 2, no traceback."""

import io
import json
import os
import re
import socket
import subprocess
import sys
import tty
from pathlib import Path

import pytest

from rdbot.cli import main


@pytest.fixture(autouse=True)
def _own_data_home(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "home"))


@pytest.fixture
def serial_port() -> str:
    master, slave = os.openpty()
    tty.setraw(slave)
    yield os.ttyname(slave)
    os.close(master)
    os.close(slave)


@pytest.fixture
def damaged(tmp_path: Path) -> Path:
    folder = tmp_path / "damaged"
    folder.mkdir()
    (folder / "accounts.json").write_text("garbage\n")
    return folder


@pytest.fixture
def a_file(tmp_path: Path) -> Path:
    path = tmp_path / "notes.txt"
    path.write_text("not a folder\n")
    return path


def refused(capsys: pytest.CaptureFixture[str], argv: list[str], *named: str) -> str:
    """Run `rdbot argv`; check it is refused in one line naming `named`; that line."""
    status = main(argv)
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert status == 2, (out, err)
    assert len(lines) == 1 and lines[0].startswith("rdbot: error: "), err
    assert "Traceback" not in err and out == ""
    for word in named:
        assert word in lines[0], lines[0]
    return lines[0]


def test_a_damaged_accounts_file_is_refused_once_by_the_supervised_brain(damaged: Path, serial_port: str):
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = str(probe.getsockname()[1])
    result = subprocess.run(
        [sys.executable, "-m", "rdbot", "brain", "--serial", serial_port, "--port", port,
         "--data", str(damaged)],
        capture_output=True, text=True, timeout=120,  # a hang guard: a restart loop would never end
    )
    assert result.returncode == 2, result.stderr
    assert result.stderr.count("rdbot: error:") == 1 and "Traceback" not in result.stderr
    assert "--data" in result.stderr and "accounts.json" in result.stderr


def test_a_damaged_accounts_file_is_refused_by_the_simulation(capsys, damaged: Path):
    refused(capsys, ["sim", "--data", str(damaged), "--port", "0"], "--data", "accounts.json", "delete it")


@pytest.mark.parametrize(("argv", "named"), [
    (["--port", "-1"], ("--port", "0-65535")),
    (["--port", "99999"], ("--port", "0-65535")),
    (["--host", "999.1.1.1"], ("999.1.1.1", "--host")),
])
def test_the_simulation_refuses_an_address_it_cannot_serve(capsys, tmp_path: Path, argv, named):
    refused(capsys, ["sim", "--data", str(tmp_path), *argv], *named)


def test_the_simulation_says_when_its_port_is_taken(capsys, tmp_path: Path):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        line = refused(capsys, ["sim", "--data", str(tmp_path), "--port", str(port)], f"127.0.0.1:{port}")
    assert "in use" in line and "--port" in line


def test_the_brain_hints_at_the_host_for_a_bad_host(capsys, serial_port: str, tmp_path: Path):
    line = refused(capsys, ["brain", "--serial", serial_port, "--host", "999.1.1.1", "--data", str(tmp_path)],
                   "--host")
    assert "--port" not in line


@pytest.mark.parametrize(("argv", "named"), [
    (["scenario", "run", "--battery", "-10"], "--battery"),
    (["scenario", "run", "--battery", "150"], "--battery"),
    (["scenario", "run", "--seed", "-1"], "--seed"),
    (["sim", "--seed", "-1"], "--seed"),
    (["base", "--serial", "/dev/null", "--seed", "-1"], "--seed"),
    (["scenario", "run", "--max-sim-s", "0"], "--max-sim-s"),
    (["scenario", "run", "--max-sim-s", "-5"], "--max-sim-s"),
    (["scenario", "run", "--json", "/nonexistent/out.json"], "--json"),
    (["base", "--serial", "/dev/null", "--duration", "-3"], "--duration"),
])
def test_numbers_and_paths_out_of_range_are_refused_before_any_run(capsys, argv, named):
    refused(capsys, argv, named)


@pytest.mark.parametrize("argv", [
    ["scenario", "run", "--data", "FILE"], ["sim", "--data", "FILE"], ["users", "list", "--data", "FILE"],
    ["users", "--data", "FILE", "list"],
])
def test_a_file_given_as_the_data_folder_is_called_a_file(capsys, a_file: Path, argv):
    argv = [str(a_file) if word == "FILE" else word for word in argv]
    line = refused(capsys, argv, "--data", str(a_file), "is a file")
    assert "serve" not in line


@pytest.mark.parametrize("before", [True, False])
def test_users_takes_the_data_folder_before_or_after_the_action(capsys, tmp_path: Path, before: bool):
    data = ["--data", str(tmp_path)]
    assert main(["users", *data, "list"] if before else ["users", "list", *data]) == 0
    assert f"accounts file: {tmp_path / 'accounts.json'}" in capsys.readouterr().out


def test_a_pin_for_a_fresh_folder_says_how_to_make_the_rooms_known(capsys, tmp_path: Path, monkeypatch):
    monkeypatch.setattr(sys, "stdin", io.StringIO("2468\n"))
    line = refused(capsys, ["users", "set-pin", "F-024", "--pin-stdin", "--data", str(tmp_path)], "--site")
    assert "no rooms are known yet" in line and "rdbot sim" in line


def test_a_pin_is_set_for_a_room_typed_in_any_case_with_the_site_given(capsys, tmp_path: Path, monkeypatch):
    monkeypatch.setattr(sys, "stdin", io.StringIO("2468\n"))
    status = main(["users", "set-pin", " f024 ", "--pin-stdin", "--site", "floor-f", "--data", str(tmp_path)])
    assert status == 0 and "PIN of room F-024 set" in capsys.readouterr().out


def test_a_scenario_cut_short_tells_unfinished_orders_apart_with_their_rooms(capsys, tmp_path: Path):
    out = tmp_path / "summary.json"
    status = main(["scenario", "run", "--orders", "f032, F-024", "--max-sim-s", "200", "--json", str(out)])
    shown = capsys.readouterr().out
    result = json.loads(out.read_text())
    assert status == 1
    assert (result["delivered"], result["failed"], result["unfinished"]) == (1, 0, 1)
    assert [d["room"] for d in result["deliveries"]] == ["F-032", "F-024"]
    assert "1 delivered, 0 failed, 1 unfinished" in shown
    assert re.search(r"F-032 +delivered, took \d+ s from order to delivery", shown), shown
    assert re.search(r"F-024 +unfinished", shown) and "?" not in shown


@pytest.mark.parametrize(("argv", "named"), [
    (["scenario", "run", "--faults", "flip=0.5,flip=0.1"], ("--faults", "flip is given twice")),
    (["scenario", "run", "--faults", "drop=2"], ("--faults", "drop must be a probability in 0..1")),
    (["base-sim", "--script", "0:FWD 0", "--faults", "drop=0.1,drop=0"], ("--faults", "drop is given twice")),
])
def test_a_fault_given_twice_or_out_of_range_is_refused_by_its_spec_name(capsys, argv, named):
    line = refused(capsys, argv, *named)
    assert "_rate" not in line


@pytest.mark.parametrize("argv", [
    ["users", "set"], ["users", "set-pin"], ["users", "list"], ["store", "orders"], ["store", "audit"],
    ["scenario"], ["scenario", "run"], ["brain"], ["base"], ["base-sim"],
])
def test_every_action_has_a_description_and_shows_its_defaults(capsys, argv):
    with pytest.raises(SystemExit):
        main([*argv, "--help"])
    text = capsys.readouterr().out
    blocks = text.split("\n\n")  # usage, then the description, then the arguments
    assert blocks[0].startswith("usage: ") and not blocks[1].startswith(("options:", "positional")), text
    shown = " ".join(text.split())
    assert "default None" not in shown and "%(default)" not in shown
    expected = {"scenario run": ["(default 0)", "(default F-032,F-024,F-041)", "0-100", "900 per order"],
                "brain": ["(default 30.0 s)", "accounts folder (default"],
                "base": ["(default http://127.0.0.1:8080)", "(default 1.0)", "run until stopped"],
                "base-sim": ["(default 30.0)"], "users set": ["USER"], "users set-pin": ["ROOM"]}
    for words in expected.get(" ".join(argv), []):
        assert words in shown, shown


def test_rooms_are_taken_in_any_case_by_the_map_path(capsys, tmp_path: Path):
    picture = tmp_path / "floor.png"
    assert main(["map", "render", "floor-f", "-o", str(picture), "--path", " f024:kitchen"]) == 0
    assert picture.exists() and "path  f024:kitchen" in capsys.readouterr().out


def test_unknown_rooms_are_listed_in_the_site_order(capsys):
    from rdbot.sites import resolve_site

    line = refused(capsys, ["scenario", "run", "--orders", "F-999"], "--orders", "F-999")
    assert line.endswith(", ".join(resolve_site("floor-f").rooms))


def test_no_command_shows_the_commands_and_fails_as_a_usage_error(capsys):
    assert main([]) == 2
    err = capsys.readouterr().err
    assert "sim " in err and "scenario" in err  # the list of commands
    assert err.rstrip().endswith("rdbot: error: give a command, for example `rdbot sim`")
