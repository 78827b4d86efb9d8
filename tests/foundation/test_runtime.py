"""run_nodes: the exit code every uav-crowd executable returns, shutdown races included."""
from __future__ import annotations

import pytest
import rclpy
from rclpy.node import Node
from uav_crowd_msgs.srv import StartEpisode

from uav_crowd_common.runtime import run_nodes


class _ShutsDownThenCallsRcl(Node):
    """A callback that is inside an rcl call when the context goes away (as on SIGINT)."""

    def __init__(self):
        super().__init__("runtime_race_probe")
        self.client = self.create_client(StartEpisode, "nobody_serves_this")
        self.create_timer(0.01, self._tick)

    def _tick(self):
        rclpy.shutdown()
        self.client.service_is_ready()  # raises RCLError: the context is invalid


class _Broken(Node):
    def __init__(self):
        super().__init__("runtime_bug_probe")
        self.create_timer(0.01, self._tick)

    def _tick(self):
        raise RuntimeError("a real bug")


def test_an_rcl_error_after_shutdown_is_a_clean_exit():
    assert run_nodes([_ShutsDownThenCallsRcl]) == 0


def test_an_error_while_the_context_is_up_still_propagates():
    with pytest.raises(RuntimeError, match="a real bug"):
        run_nodes([_Broken])
    assert not rclpy.ok(), "the context is shut down even so"


def _refuses_its_parameters():
    raise ValueError("uav_index: must be in [0, 4]")


def test_bad_input_while_starting_is_exit_code_2_with_the_reason(capsys):
    assert run_nodes([_refuses_its_parameters]) == 2
    assert "error: uav_index: must be in [0, 4]" in capsys.readouterr().err


_HANGS_IN_TEARDOWN = '''
import sys, time
import rclpy
from rclpy.node import Node
from uav_crowd_common.runtime import run_nodes

class Done(Node):
    """Ends the run at once, then hangs in destroy_node as rcl's teardown did here (in C,
    holding the GIL: a blocking sleep stands in for it)."""
    exit_code = 3
    def __init__(self):
        super().__init__("runtime_teardown_probe")
        self.create_timer(0.01, rclpy.shutdown)
    def close(self):
        print("closed: results written", flush=True)
    def destroy_node(self):
        time.sleep(60)

sys.exit(run_nodes([Done], args=["probe"]))
'''


def test_a_teardown_that_hangs_is_ended_by_its_watchdog_after_saying_where(tmp_path):
    import subprocess
    import sys

    from uav_crowd_common.teardown import TEARDOWN_SIGNAL

    script = tmp_path / "probe.py"
    script.write_text(_HANGS_IN_TEARDOWN)
    run = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=30)
    assert run.returncode == -TEARDOWN_SIGNAL, run.stderr   # not the 60 s sleep, not a kill
    assert "closed: results written" in run.stdout
    assert "in destroy_node" in run.stderr   # faulthandler's stacks: where it hung
