"""bag_render: an animation of one episode of a recording, one frame per tick, from the
recording alone: `bag_render FILE.mcap --episode K --out FILE.gif`.

Each frame shows the world as it stood at that tick (the UAVs at the tick's cells, the tasks
and routes as dispatched in it); the last frame also has the episode's payments. Owner kinds
come from the recorded /viz/uavs markers when the run had a viz node (else UAVs are grey).
Writes to a temporary file beside the output and renames it: nothing half-written."""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
from typing import List

from tqdm import tqdm

from sim_world.recording.replay import iter_messages
from sim_world.recording.summary import summarize
from uav_crowd_common import names

from .draw import FrameDrawer, cell_px_for
from .feed import INPUTS, REQUIRED, feed
from .scene import Scene

FORMATS = (".gif",)


class RenderError(ValueError):
    """Bad input: one line for the user, exit code 2."""


def check_output(out: str) -> str:
    ext = os.path.splitext(out)[1].lower()
    if ext == ".mp4":
        raise RenderError("--out: mp4 needs a video writer (imageio-ffmpeg or av), which is not "
                          "among the pinned requirements; write a .gif")
    if ext not in FORMATS:
        raise RenderError(f"--out: {out!r} must end in .gif")
    folder = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(folder) or not os.access(folder, os.W_OK) or os.path.isdir(out):
        raise RenderError(f"--out: cannot write {out} (folder {folder} missing or not writable)")
    return out


def episode_ticks(path: str, episode: int) -> int:
    """Ticks of `episode` in the recording; RenderError if the recording cannot be drawn."""
    try:
        topics = set(summarize(path).counts())
    except Exception as err:   # not an MCAP file, unreadable
        raise RenderError(f"{path}: not a readable recording ({err})") from err
    missing = [t for t in REQUIRED if t not in topics]
    if missing:
        raise RenderError(f"{path}: no {', '.join(missing)} recorded; a recording of a run "
                          f"(launcher --record) has them")
    counts: dict = {}
    for _t, _type, msg, _ in iter_messages(path, [names.WORLD_TICK]):
        counts[int(msg.episode)] = counts.get(int(msg.episode), 0) + 1
    if episode not in counts:
        have = ", ".join(str(k) for k in sorted(counts)) or "none"
        raise RenderError(f"--episode {episode}: not in {path} (episodes recorded: {have})")
    return counts[episode]


def render_frames(path: str, episode: int, cell_px: int = 0, progress=None) -> List:
    """The PIL frames of `episode`, one per recorded tick."""
    scene, drawer, frames = Scene(), None, []
    ticking = False   # the scene holds a tick of `episode` not drawn yet
    wanted = list(INPUTS) + [names.VIZ_UAVS]

    def draw() -> None:
        frames.append(drawer.draw(scene))
        if progress is not None:
            progress.update(1)

    for topic, _type, msg, _ in iter_messages(path, wanted):
        if ticking and (topic == names.WORLD_TICK or topic == names.WORLD_MAP):
            draw()
            ticking = False
            if topic == names.WORLD_MAP:
                break
        feed(scene, topic, msg)
        if topic == names.WORLD_MAP and scene.episode == episode:
            drawer = FrameDrawer(scene, cell_px or cell_px_for(scene.grid.size))
        if topic == names.WORLD_TICK and scene.episode == episode and int(msg.episode) == episode:
            ticking = drawer is not None
    if ticking:
        draw()
    return frames


def write_gif(frames: List, out: str, frame_ms: int) -> None:
    folder = os.path.dirname(os.path.abspath(out))
    fd, tmp = tempfile.mkstemp(prefix=".bag_render-", suffix=".gif", dir=folder)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    try:
        os.chmod(tmp, 0o666 & ~umask)   # as an ordinary new file, not mkstemp's 0600
        frames[0].save(tmp, save_all=True, append_images=frames[1:], duration=frame_ms, loop=0,
                       optimize=True)
        os.replace(tmp, out)
    except BaseException:
        os.unlink(tmp)
        raise


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(prog="bag_render", description=__doc__.splitlines()[0])
    parser.add_argument("path", help="MCAP recording of a run")
    parser.add_argument("--episode", type=int, required=True, help="episode index K")
    parser.add_argument("--out", required=True, help="animation to write (.gif)")
    parser.add_argument("--frame-ms", type=int, default=150, help="milliseconds per frame (tick)")
    parser.add_argument("--cell-px", type=int, default=0, help="pixels per cell (0: about 360 px wide)")
    args = parser.parse_args(argv)
    try:
        if not 10 <= args.frame_ms <= 10_000:
            raise RenderError(f"--frame-ms must be in 10..10000, got {args.frame_ms}")
        if not 0 <= args.cell_px <= 64:
            raise RenderError(f"--cell-px must be in 0..64, got {args.cell_px}")
        check_output(args.out)
        if not os.path.isfile(args.path):
            raise RenderError(f"{args.path}: no such file")
        n = episode_ticks(args.path, args.episode)
        with tqdm(total=n, unit="tick", desc=f"episode {args.episode}", file=sys.stderr,
                  disable=n < 50) as bar:
            frames = render_frames(args.path, args.episode, args.cell_px, bar)
        write_gif(frames, args.out, args.frame_ms)
    except (RenderError, OSError) as err:
        print(f"error: {err}", file=sys.stderr)
        sys.exit(2)
    print(f"wrote {args.out}: episode {args.episode}, {len(frames)} frames (one per tick)")


if __name__ == "__main__":
    main()
