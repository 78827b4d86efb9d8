"""Let the pure cores be imported from src/ even before colcon has built the workspace.

ROS-facing tests still need the built interface package (make test builds it first)."""
import pathlib
import sys

_SRC = pathlib.Path(__file__).parent / "src"
for pkg in sorted(_SRC.iterdir()):
    if (pkg / "setup.py").exists() and str(pkg) not in sys.path:
        sys.path.insert(0, str(pkg))
