"""The RViz drawing of the mechanism (visualization_msgs/MarkerArray), for the mock and the bed."""

from __future__ import annotations

import math

from geometry_msgs.msg import Point
from visualization_msgs.msg import Marker, MarkerArray

from ..runtime.messages import from_ns
from ..runtime.mock import mechanism_points, singularity_colour


def mechanism_markers(mech, q, pose, stamp_ns: int, frame_id: str) -> MarkerArray:
    """
    Return links, platform, rail and carriage of positions ``q`` (4,) at ``pose``.

    The links and the platform go from green (|det A| >= 0.1) to red (0) as the pose nears
    a type-2 singularity; in ``frame_id``, stamped ``stamp_ns``.
    """
    g, m, p = mechanism_points(mech, q[:3], float(q[3]), pose)
    det = mech.det_a(pose, float(q[3]))
    r, gg, b = singularity_colour(abs(det) if math.isfinite(det) else math.nan)
    stamp = from_ns(stamp_ns)
    arr = MarkerArray()

    def marker(mid, kind, ns, scale, colour):
        mk = Marker()
        mk.header.frame_id = frame_id
        mk.header.stamp = stamp
        mk.ns, mk.id, mk.type, mk.action = ns, mid, kind, Marker.ADD
        mk.pose.orientation.w = 1.0
        mk.scale.x = mk.scale.y = mk.scale.z = scale
        mk.color.r, mk.color.g, mk.color.b = colour
        mk.color.a = 1.0
        arr.markers.append(mk)
        return mk

    links = marker(0, Marker.LINE_LIST, 'links', 0.01, (r, gg, b))
    for i in range(3):
        links.points += [Point(x=g[i][0], y=g[i][1]), Point(x=m[i][0], y=m[i][1]),
                         Point(x=m[i][0], y=m[i][1]), Point(x=p[i][0], y=p[i][1])]
    plat = marker(1, Marker.LINE_STRIP, 'platform', 0.01, (r, gg, b))
    plat.points = [Point(x=p[i % 3][0], y=p[i % 3][1]) for i in range(4)]
    rail = marker(2, Marker.LINE_LIST, 'rail', 0.005, (0.5, 0.5, 0.5))
    for pa in mech.prismatic:
        g0 = mech.base_joints[pa.chain - 1]
        ux, uy = pa.direction
        rail.points += [Point(x=g0[0] + pa.stroke[0] * ux, y=g0[1] + pa.stroke[0] * uy),
                        Point(x=g0[0] + pa.stroke[1] * ux, y=g0[1] + pa.stroke[1] * uy)]
        car = marker(3, Marker.CUBE, 'carriage', 0.04, (0.2, 0.2, 0.8))
        car.pose.position.x, car.pose.position.y = (float(v) for v in g[pa.chain - 1])
    return arr
