"""Write requirements.txt from the working venv: every pip-installed distribution, pinned.

The ros-jazzy wheels also drop egg-info folders (rclpy, *_msgs) into site-packages; those
are not installable names and are left out. Run with the venv's python."""
import importlib.metadata as md
import pathlib

HEADER = "# Every dependency pinned. Regenerate with: .venv/bin/python tools/freeze_requirements.py\n"
SKIP = {"pip"}
LOCAL_SUFFIX = {"torch": "2.13.0"}  # the CPU wheel on disk is 2.13.0+cpu; pip matches it by 2.13.0


def main() -> None:
    pins = {}
    for dist in md.distributions():
        installer = (dist.read_text("INSTALLER") or "").strip()
        if not str(dist._path).endswith(".dist-info") or installer != "pip":
            continue
        name = dist.metadata["Name"].lower()
        if name not in SKIP:
            pins[name] = LOCAL_SUFFIX.get(name, dist.version)
    lines = [f"{n}=={v}" for n, v in sorted(pins.items())]
    out = pathlib.Path(__file__).resolve().parent.parent / "requirements.txt"
    out.write_text(HEADER + "\n".join(lines) + "\n")
    print(f"wrote {len(lines)} pins to {out}")


if __name__ == "__main__":
    main()
