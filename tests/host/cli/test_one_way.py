"""One way in, one way out (issue 20): every file a command reads is refused by name when it is
a device, a FIFO, a directory, not UTF-8 or too large (exit 2, never a hang or a traceback), and
no command replaces an existing file without --force. Each observed case has its test here."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import pytest

from helpers.descriptions import random_raster_description
from scpg.codegen.load import default_robot_path
from scpg.host.cli.main import main

GAITS = default_robot_path().parent / "gaits" / "quadruped.toml"


def run_cli(capsys, *argv) -> tuple[int, str, str]:
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def scpg(*argv, timeout: float = 120) -> subprocess.CompletedProcess:
    """A whole `scpg` process: a command that hangs or grows fails by the timeout."""
    command = [sys.executable, "-m", "scpg.host.cli.main", *map(str, argv)]
    return subprocess.run(command, capture_output=True, text=True, timeout=timeout)


@pytest.fixture
def fifo(tmp_path):
    path = tmp_path / "robot.toml"
    os.mkfifo(path)
    return path


# --- in: the description ---------------------------------------------------------------------


@pytest.mark.parametrize("command", ["design", "check"])
@pytest.mark.parametrize("source", ["/dev/zero", "fifo", "directory"])
def test_a_description_that_is_not_a_file_is_refused_at_once(tmp_path, fifo, command, source):
    """`design /dev/zero` reached ~24 GB; `design FIFO` and `check FIFO` hung."""
    path = {"/dev/zero": "/dev/zero", "fifo": fifo, "directory": tmp_path}[source]
    done = scpg(command, path, timeout=60)
    assert done.returncode == 2, done.stderr
    assert str(path) in done.stderr and "not a file" in done.stderr and "Traceback" not in done.stderr


def test_design_refuses_a_description_that_is_not_utf8(capsys, tmp_path):
    """A traceback: design did not read through the one load path."""
    path = tmp_path / "latin1.toml"
    path.write_bytes(GAITS.read_bytes().replace(b"# A quadruped", b"# A quadrup\xe8d"))
    code, out, err = run_cli(capsys, "design", path)
    assert code == 2 and out == ""
    assert f"{path}: file: is not UTF-8 text" in err and "Traceback" not in err


def test_an_oversized_description_is_refused(capsys, tmp_path):
    path = tmp_path / "huge.toml"
    with path.open("wb") as handle:
        handle.truncate(17 * 2**20)  # sparse: no disk used
    code, _, err = run_cli(capsys, "check", path)
    assert code == 2 and "larger than" in err and str(path) in err


# --- design ------------------------------------------------------------------------------------


@pytest.mark.parametrize("margin", ["1e400", "1e9", "-1", "nan", "inf"])
def test_design_refuses_a_margin_no_potential_reaches(capsys, margin):
    """--margin 1e400 was an OverflowError."""
    code, out, err = run_cli(capsys, "design", GAITS, "--margin", margin)
    assert code == 2 and out == "" and "--margin" in err and "Traceback" not in err


@pytest.mark.parametrize("limit", ["0", "-1", "nan", "1e9"])
def test_design_refuses_a_time_limit_that_is_not_one(capsys, limit):
    code, _, err = run_cli(capsys, "design", GAITS, "--time-limit", limit)
    assert code == 2 and "--time-limit" in err


@pytest.mark.realtime
def test_a_hard_design_stops_at_its_time_limit_and_says_what_it_found(capsys, tmp_path):
    """Random rasters kept design busy for minutes without a word. Here 16 neurons of period 8,
    which the solver rarely proves within 10 s: on an idle machine every row finds weights in its
    share and the best network comes with its gap (which may close); on a very busy one a row may
    find none in time, and the command says so. Either way it stops, says what it did, and never
    hangs."""
    source, out = tmp_path / "random.toml", tmp_path / "designed.toml"
    source.write_text(random_raster_description(16, 8, seed=3))
    start = time.monotonic()
    code, printed, err = run_cli(capsys, "design", source, "--time-limit", "10", "--json", "--out", out)
    assert time.monotonic() - start < 10 + 60  # HiGHS checks its clock often: only a hang gets here
    assert "scpg design: row N" in err or "still solving" in err  # progress on a long solve
    if code == 1:  # the time ran out before some row had any weights
        assert "STOPPED after --time-limit 10 s: row N" in err and not out.exists()
        return
    assert code == 0, err
    summary = json.loads(printed)
    assert summary["status"] == "time_limit" and summary["time_limit"] == 10
    # the best network and the fewest synapses proven possible (equal when the solver closed the
    # gap of every row in time, which a fast idle machine can)
    assert 0 < summary["synapses_proven_min"] <= summary["synapses"]
    assert "time limit (10 s) stopped" in out.read_text()
    assert run_cli(capsys, "check", out)[0] == 0  # the best network found is a proven one


def test_design_at_the_default_time_limit_still_proves_its_network_optimal(capsys):
    code, printed, _ = run_cli(capsys, "design", GAITS, "--margin", "1/4", "--mask", "no-self", "--json")
    summary = json.loads(printed)
    assert code == 0 and summary["status"] == "optimal"
    assert summary["synapses_proven_min"] == summary["synapses"] == 18  # README's figure


@pytest.mark.parametrize("option", ["--out", "--plot"])
def test_design_never_replaces_an_out_or_plot_file_without_force(capsys, tmp_path, option):
    """--pareto --plot replaced an existing file."""
    target = tmp_path / ("front.png" if option == "--plot" else "new.toml")
    target.write_bytes(b"keep me")
    pareto = ["--pareto"] if option == "--plot" else []
    code, out, err = run_cli(capsys, "design", GAITS, *pareto, option, target)
    assert code == 2 and out == "" and f"{target}: already exists" in err
    assert target.read_bytes() == b"keep me"
    code, _, err = run_cli(capsys, "design", GAITS, *pareto, option, target, "--force")
    assert code == 0, err
    assert target.read_bytes() != b"keep me"


# --- out: plot, export-sketch -------------------------------------------------------------------


def test_plot_never_replaces_its_out_without_force(capsys, tmp_path):
    target = tmp_path / "gaits.png"
    target.write_bytes(b"keep me")
    code, _, err = run_cli(capsys, "plot", "--out", target)
    assert code == 2 and f"{target}: already exists" in err and target.read_bytes() == b"keep me"
    assert run_cli(capsys, "plot", "--out", target, "--force")[0] == 0
    assert target.read_bytes().startswith(b"\x89PNG")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["gaits.png"]  # no temporary left


def test_export_sketch_keeps_the_users_own_sketch(capsys, tmp_path):
    """export-sketch DIR replaced the user's DIR/DIR.ino."""
    sketch = tmp_path / "walker"
    sketch.mkdir()
    (sketch / "walker.ino").write_text("// my own sketch\n")
    code, _, err = run_cli(capsys, "export-sketch", sketch)
    assert code == 2 and "walker.ino: already exists" in err
    assert [p.name for p in sketch.iterdir()] == ["walker.ino"]  # nothing else written either
    assert (sketch / "walker.ino").read_text() == "// my own sketch\n"
    assert run_cli(capsys, "export-sketch", sketch, "--force")[0] == 0
    assert "scpg_robot.h" in {p.name for p in sketch.iterdir()}


# --- twin ----------------------------------------------------------------------------------------


def test_twin_refuses_a_time_shorter_than_one_sample(capsys, tmp_path):
    """`twin --seconds 0.001` was a KeyError 't' (no sample in the series)."""
    code, _, err = run_cli(capsys, "twin", "--seconds", "0.001", "--out", tmp_path / "run")
    assert code == 2 and "--seconds" in err and "0.01" in err
    assert not (tmp_path / "run").exists()


def test_twin_refuses_a_course_that_is_not_a_file(capsys, tmp_path, fifo):
    code, _, err = run_cli(capsys, "twin", "--seconds", "1", "--course", fifo, "--out", tmp_path / "run")
    assert code == 2 and f"{fifo}: is a FIFO" in err


# --- sim: inputs checked before the harness runs ----------------------------------------------------

SCENARIO = "sand 3\n"


@pytest.fixture
def scenario(tmp_path):
    path = tmp_path / "scenario.txt"
    path.write_text(SCENARIO)
    return path


@pytest.mark.parametrize(
    ("line", "problem"),
    [
        ("1 flood 30000", "at most 60 seconds"),  # was an OverflowError
        ("1 raw ", "sends no bytes"),  # was the harness's rx_schedule.txt:2
        ("1 flood 0", "sends no bytes"),
        ("1e300 pause", "64-bit cycle count"),  # was the harness's rx_schedule.txt:2
    ],
)
def test_sim_commands_are_refused_naming_the_users_file_and_line(capsys, tmp_path, scenario, line, problem):
    commands = tmp_path / "session.txt"
    commands.write_text(f"0.5 status\n{line}\n")
    argv = [
        "sim",
        "--scenario",
        scenario,
        "--seconds",
        "1",
        "--out",
        tmp_path / "run",
        "--commands",
        commands,
    ]
    code, _, err = run_cli(capsys, *argv)
    assert code == 2 and f"{commands}:2: " in err and problem in err, err
    assert "rx_schedule" not in err and "Traceback" not in err
    assert not (tmp_path / "run").exists()


def test_sim_never_replaces_an_earlier_runs_logs_without_force(capsys, tmp_path, scenario):
    out = tmp_path / "run"
    out.mkdir()
    (out / "uart.log").write_bytes(b"an earlier run")
    code, _, err = run_cli(capsys, "sim", "--scenario", scenario, "--seconds", "1", "--out", out)
    assert code == 2 and f"{out / 'uart.log'}: already exists" in err
    assert (out / "uart.log").read_bytes() == b"an earlier run"


def test_sim_refuses_a_short_eeprom_before_touching_the_logs(capsys, tmp_path, scenario):
    """The 10-byte --eeprom was refused by the harness after it had truncated DIR/uart.log."""
    out, store = tmp_path / "run", tmp_path / "eeprom.bin"
    out.mkdir()
    (out / "uart.log").write_bytes(b"an earlier run")
    store.write_bytes(bytes(10))
    argv = ["sim", "--scenario", scenario, "--seconds", "1", "--out", out, "--eeprom", store, "--force"]
    code, _, err = run_cli(capsys, *argv)
    assert code == 2 and f"{store}: has 10 bytes, not the EEPROM's 1024" in err
    assert (out / "uart.log").read_bytes() == b"an earlier run" and store.read_bytes() == bytes(10)


@pytest.mark.parametrize("option", ["--scenario", "--commands", "--eeprom"])
def test_sim_refuses_a_fifo_for_any_input(capsys, tmp_path, scenario, fifo, option):
    argv = {"--scenario": fifo, "--commands": None, "--eeprom": None}
    extra = [option, fifo] if option != "--scenario" else []
    chosen = argv["--scenario"] if option == "--scenario" else scenario
    code, _, err = run_cli(
        capsys, "sim", "--scenario", chosen, "--seconds", "1", "--out", tmp_path / "r", *extra
    )
    assert code == 2 and f"{fifo}: is a FIFO" in err, err


def test_verify_refuses_an_i2c_log_that_is_a_fifo(capsys, tmp_path, fifo):
    log = tmp_path / "uart.log"
    log.write_bytes(b"")
    code, _, err = run_cli(capsys, "verify", log, "--i2c", fifo)
    assert code == 2 and str(fifo) in err and "FIFO" in err


@pytest.mark.parametrize("option", ["--reset-at", "--stall-step-clock"])
@pytest.mark.parametrize("value", ["inf", "nan", "-1", "1e400"])
def test_sim_refuses_a_time_that_is_not_one_before_anything_runs(capsys, tmp_path, scenario, option, value):
    """The harness refused these after sim had written its ADC schedule, with its whole usage."""
    out = tmp_path / "run"
    with pytest.raises(SystemExit) as exit_:
        main(["sim", "--scenario", str(scenario), "--seconds", "1", "--out", str(out), option, value])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and f"argument {option}" in err and "scpg-simavr" not in err
    assert not out.exists()
