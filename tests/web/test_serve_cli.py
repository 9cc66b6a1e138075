"""`ipu serve` refuses what it cannot serve with one message and exit 2, before it
listens: a broken task, a taken port, an output folder that is a file."""

import socket
from pathlib import Path

import pytest

from ipu.cli.main import main
from ipu.cli.serve_cmd import served_hosts

pytest.importorskip("uvicorn")

TASK = Path(__file__).resolve().parents[2] / "tasks" / "box_stacking.yaml"


def test_a_broken_task_is_a_positioned_error(tmp_path, capsys):
    broken = tmp_path / "broken.yaml"
    broken.write_text("ipu: 1\ntask: t\ntypes: [\n")
    assert main(["serve", str(broken), "--port", "0", "--out", str(tmp_path / "o")]) == 2
    assert f"{broken}:" in capsys.readouterr().err


def test_a_bad_parameter_is_refused(tmp_path, capsys):
    assert main(["serve", str(TASK), "-p", "boxes=99", "--port", "0",
                 "--out", str(tmp_path / "o")]) == 2
    assert "boxes" in capsys.readouterr().err


def test_a_taken_port(tmp_path, capsys):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        assert main(["serve", str(TASK), "--port", str(port), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert f"cannot listen on 127.0.0.1:{port}" in err and "hint:" in err


def test_an_output_folder_that_is_a_file(tmp_path, capsys):
    (tmp_path / "file").write_text("")
    assert main(["serve", str(TASK), "--port", "0", "--out", str(tmp_path / "file")]) == 2
    assert "--out" in capsys.readouterr().err


def test_the_hosts_it_answers():
    assert served_hosts("127.0.0.1", 8765) == {"127.0.0.1:8765", "localhost:8765"}
    assert served_hosts("::1", 9) == {"[::1]:9"}
    assert "192.168.1.5:80" in served_hosts("192.168.1.5", 80)


def test_a_missing_task_is_bad_input_and_creates_nothing(tmp_path, capsys):
    assert main(["serve", str(tmp_path / "none.yaml"), "--port", "0",
                 "--out", str(tmp_path / "o")]) == 2
    assert "none.yaml" in capsys.readouterr().err and not (tmp_path / "o").exists()
