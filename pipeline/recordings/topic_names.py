"""Message type names as this package uses them: the ROS 2 ones."""

from __future__ import annotations

#: ROS 2 message types under the names this package uses (ROS 1 names are mapped to them).
ROS1_TO_ROS2 = {
    "sensor_msgs/Image": "sensor_msgs/msg/Image",
    "sensor_msgs/CameraInfo": "sensor_msgs/msg/CameraInfo",
    "tf2_msgs/TFMessage": "tf2_msgs/msg/TFMessage",
}


def ros2_name(msgtype: str) -> str:
    """``msgtype`` under its ROS 2 name (``sensor_msgs/Image`` -> ``sensor_msgs/msg/Image``)."""
    if msgtype in ROS1_TO_ROS2:
        return ROS1_TO_ROS2[msgtype]
    parts = msgtype.split("/")
    return f"{parts[0]}/msg/{parts[1]}" if len(parts) == 2 else msgtype
