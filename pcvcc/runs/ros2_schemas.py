"""The ROS 2 message definitions a run's MCAP log uses (the .msg text of the ROS 2 interfaces, each
with the definitions it depends on, in the concatenated form MCAP's ros2msg encoding takes: the
type's own fields, then `MSG: <type>` sections separated by a line of '=')."""

from __future__ import annotations

_SEP = "=" * 80

_TIME = "int32 sec\nuint32 nanosec\n"
_HEADER = "builtin_interfaces/Time stamp\nstring frame_id\n"
_POINT = "float64 x\nfloat64 y\nfloat64 z\n"
_QUATERNION = "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"
_VECTOR3 = "float64 x\nfloat64 y\nfloat64 z\n"
_POSE = "Point position\nQuaternion orientation\n"
_TWIST = "Vector3 linear\nVector3 angular\n"

DEFINITIONS = {
    "std_msgs/Header": _HEADER,
    "builtin_interfaces/Time": _TIME,
    "geometry_msgs/Point": _POINT,
    "geometry_msgs/Quaternion": _QUATERNION,
    "geometry_msgs/Vector3": _VECTOR3,
    "geometry_msgs/Pose": _POSE,
    "geometry_msgs/Twist": _TWIST,
    "geometry_msgs/PoseWithCovariance": "Pose pose\nfloat64[36] covariance\n",
    "geometry_msgs/TwistWithCovariance": "Twist twist\nfloat64[36] covariance\n",
    "diagnostic_msgs/KeyValue": "string key\nstring value\n",
    "diagnostic_msgs/DiagnosticStatus": ("byte OK=0\nbyte WARN=1\nbyte ERROR=2\nbyte STALE=3\nbyte level\nstring name\n"
                                         "string message\nstring hardware_id\nKeyValue[] values\n"),
}

MESSAGES = {
    "sensor_msgs/msg/JointState": ("std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\n"
                                   "float64[] effort\n", ("std_msgs/Header", "builtin_interfaces/Time")),
    "nav_msgs/msg/Odometry": ("std_msgs/Header header\nstring child_frame_id\n"
                              "geometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist\n",
                              ("std_msgs/Header", "builtin_interfaces/Time", "geometry_msgs/PoseWithCovariance",
                               "geometry_msgs/Pose", "geometry_msgs/Point", "geometry_msgs/Quaternion",
                               "geometry_msgs/TwistWithCovariance", "geometry_msgs/Twist", "geometry_msgs/Vector3")),
    "geometry_msgs/msg/PointStamped": ("std_msgs/Header header\ngeometry_msgs/Point point\n",
                                       ("std_msgs/Header", "builtin_interfaces/Time", "geometry_msgs/Point")),
    "diagnostic_msgs/msg/DiagnosticArray": ("std_msgs/Header header\ndiagnostic_msgs/DiagnosticStatus[] status\n",
                                            ("std_msgs/Header", "builtin_interfaces/Time",
                                             "diagnostic_msgs/DiagnosticStatus", "diagnostic_msgs/KeyValue")),
}


def msgdef(datatype: str) -> str:
    """The concatenated definition of `datatype` ("sensor_msgs/msg/JointState")."""
    text, deps = MESSAGES[datatype]
    parts = [text]
    for dep in deps:
        parts.append(f"{_SEP}\nMSG: {dep}\n{DEFINITIONS[dep]}")
    return "\n".join(parts)
