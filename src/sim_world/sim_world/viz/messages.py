"""sim_world.viz.standard contents -> nav_msgs / visualization_msgs messages."""
from __future__ import annotations

from geometry_msgs.msg import Point, Pose, PoseStamped
from nav_msgs.msg import OccupancyGrid, Path
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from uav_crowd_common.names import VIZ_FRAME

from . import standard, style
from .scene import GridView

_KINDS = {standard.SPHERE: Marker.SPHERE, standard.CYLINDER: Marker.CYLINDER,
          standard.TEXT: Marker.TEXT_VIEW_FACING, standard.LINE_STRIP: Marker.LINE_STRIP}


def header(stamp) -> Header:
    return Header(stamp=stamp, frame_id=VIZ_FRAME)


def occupancy_grid(grid: GridView, stamp) -> OccupancyGrid:
    msg = OccupancyGrid(header=header(stamp))
    msg.info.map_load_time = stamp
    msg.info.resolution = float(style.RESOLUTION_M)
    msg.info.width = msg.info.height = int(grid.size)
    msg.info.origin.orientation.w = 1.0
    msg.data = standard.occupancy(grid)
    return msg


def _point(p) -> Point:
    return Point(x=float(p[0]), y=float(p[1]), z=float(p[2]))


def marker(mark: standard.Mark, stamp) -> Marker:
    m = Marker(header=header(stamp), ns=mark.ns, id=int(mark.id), type=_KINDS[mark.kind],
               action=Marker.ADD, text=mark.text)
    m.pose = Pose(position=_point(mark.position))
    m.pose.orientation.w = 1.0
    m.scale.x, m.scale.y, m.scale.z = (float(v) for v in mark.scale)
    m.color = ColorRGBA(r=float(mark.color[0]), g=float(mark.color[1]), b=float(mark.color[2]),
                        a=float(mark.color[3]))
    m.points = [_point(p) for p in mark.points]
    return m


def marker_array(marks, stamp) -> MarkerArray:
    """DELETEALL first: markers of UAVs or tasks gone since the last array disappear."""
    clear = Marker(header=header(stamp), action=Marker.DELETEALL)
    return MarkerArray(markers=[clear] + [marker(m, stamp) for m in marks])


def path(points, stamp) -> Path:
    poses = []
    for p in points:
        pose = PoseStamped(header=header(stamp))
        pose.pose.position = _point(p)
        pose.pose.orientation.w = 1.0
        poses.append(pose)
    return Path(header=header(stamp), poses=poses)
