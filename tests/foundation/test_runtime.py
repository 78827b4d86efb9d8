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
