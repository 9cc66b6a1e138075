"""`ipu bridge` as a process: it says where it listens, serves the protocol, refuses bad
fault words, and ends on SIGTERM (0) or Ctrl-C (130); hardware imports nothing of ipu."""

import signal
import subprocess
import sys

import pytest

from ipu.hardware import BodySpec, Placement, WorldSettings
from ipu.hardware.tcp_arm import LinkSettings, TcpArm


def interruptible():
    """In the child, before exec: Ctrl-C back to its default. A test worker may run
    with SIGINT ignored, and a process started so would ignore Ctrl-C too."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def start(*options):
    proc = subprocess.Popen([sys.executable, "-m", "ipu.cli.main", "bridge", "--port", "0",
                             *options], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, preexec_fn=interruptible)
    line = proc.stdout.readline()
    assert line.startswith("ipu bridge: listening on 127.0.0.1:"), proc.stderr.read()
    return proc, int(line.rsplit(":", 1)[1])


@pytest.mark.parametrize("stop, status", [(signal.SIGTERM, 0), (signal.SIGINT, 130)])
def test_the_bridge_serves_until_it_is_told_to_stop(stop, status):
    proc, port = start("--token", "t0k", "--heartbeat", "0.1")
    try:
        arm = TcpArm("127.0.0.1", port, LinkSettings(token="t0k", heartbeat=0.1))
        arm.scene([BodySpec("base", 0.1, 0.05, 0.01, 0.0, 0.05, 0.025, fixed=True),
                   BodySpec("a", 0.1, 0.05, 0.01, 0.01, 0.05, 0.025)],
                  [Placement("base", 0, 0.0)], WorldSettings(reach=(-0.3, 0.4),
                                                             storage_x=-0.35))
        assert arm.put("a", 0.0).poses["a"].level == 1
        arm.close()
        proc.send_signal(stop)
        _, err = proc.communicate(timeout=20)
    finally:
        proc.kill()
    assert proc.returncode == status
    assert "Traceback" not in err and "after 2 commands" in err


@pytest.mark.parametrize("options, message", [
    (["--fault", "explode:1"], "unknown fault"),
    (["--fault", "delay:2"], "takes 2 argument"),
    (["--port", "70000"], "must be in 0..65,535"),
])
def test_bad_options_are_one_message_and_exit_2(options, message):
    run = subprocess.run([sys.executable, "-m", "ipu.cli.main", "bridge", *options],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and message in run.stderr and "Traceback" not in run.stderr


def test_a_port_in_use_is_one_message_and_exit_2():
    proc, port = start()
    try:
        run = subprocess.run([sys.executable, "-m", "ipu.cli.main", "bridge", "--port",
                              str(port)], capture_output=True, text=True, timeout=60)
    finally:
        proc.kill()
    assert run.returncode == 2 and "cannot listen" in run.stderr


def test_the_hardware_imports_nothing_of_the_rest_of_ipu():
    code = ("import sys, ipu.hardware, ipu.hardware.tcp_arm, ipu.hardware.bridge; "
            "print(sorted(m for m in sys.modules if m.startswith('ipu.') "
            "and not m.startswith('ipu.hardware')))")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60, check=True)
    assert run.stdout.strip() == "[]"
