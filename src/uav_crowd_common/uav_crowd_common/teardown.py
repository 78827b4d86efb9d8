"""How a node process ends when rcl's teardown hangs (runtime._tear_down), in a module the
launcher can import without rclpy."""
import signal

TEARDOWN_S = 4   # whole seconds (an alarm); below the launcher's stop timeout (10 s)
TEARDOWN_SIGNAL = signal.SIGALRM   # its default action ends the process, GIL or not
