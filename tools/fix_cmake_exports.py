"""Point the ros-jazzy wheels' exported CMake files at this interpreter.

The wheels were built in a manylinux image whose Python lives in /opt/python/cp311-cp311;
their *Export.cmake files name its include folders, which CMake's generate step requires.
"""
import pathlib
import sys
import sysconfig

import numpy

BUILD_PY = "/opt/python/cp311-cp311"
REPLACEMENTS = {
    f"{BUILD_PY}/include/python3.11": sysconfig.get_paths()["include"],
    f"{BUILD_PY}/lib/python3.11/site-packages/numpy/_core/include": numpy.get_include(),
}


def main() -> None:
    venv = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else sys.prefix)
    changed = 0
    for path in (venv / "share").glob("*/cmake/*.cmake"):
        text = path.read_text()
        new = text
        for old, repl in REPLACEMENTS.items():
            new = new.replace(old, repl)
        if new != text:
            path.write_text(new)
            changed += 1
    print(f"[bootstrap] fixed {changed} CMake export files")


if __name__ == "__main__":
    main()
