"""Running an installed executable the way a user does, in a folder of its own."""
from __future__ import annotations

import os
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
INSTALL = ROOT / "install"


def executables() -> list[pathlib.Path]:
    """Every executable under install/*/lib/*/ (what `ros2 run` finds)."""
    found = [p for p in sorted(INSTALL.glob("*/lib/*/*"))
             if p.is_file() and os.access(p, os.X_OK) and p.parent.name == p.parent.parent.parent.name]
    assert found, f"no executables under {INSTALL}: is the workspace built?"
    return found


def run(cmd, cwd, timeout_s: float = 60.0, env=None) -> subprocess.CompletedProcess:
    """`cmd` with cwd, HOME and ROS_LOG_DIR in `cwd` (so any file it writes lands there)."""
    env = {**os.environ, "HOME": str(cwd), "ROS_LOG_DIR": str(pathlib.Path(cwd) / "ros_log"),
           **(env or {})}
    env.pop("UAV_CROWD_DEBUG", None)
    return subprocess.run([str(c) for c in cmd], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=timeout_s, stdin=subprocess.DEVNULL)


def exe(package: str, name: str) -> pathlib.Path:
    return INSTALL / package / "lib" / package / name


def module(name: str) -> list[str]:
    return [sys.executable, "-m", name]


def one_error_line(result, prog: str) -> str:
    """The single line a user mistake gives (exit 2, no traceback); returns it. Progress
    lines ("waiting for ...") may come before it."""
    lines = [l for l in result.stderr.splitlines() if l.strip() and not l.startswith("waiting for ")]
    assert result.returncode == 2, (result.returncode, result.stdout[-2000:], result.stderr[-2000:])
    assert "Traceback" not in result.stderr + result.stdout, result.stderr
    assert len(lines) == 1 and lines[0].startswith(f"{prog}: error: "), lines
    return lines[0]
