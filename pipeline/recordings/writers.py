"""Writing recordings in the four formats the pipeline reads, with the same messages in each.

``ros1`` (a ROS 1 bag), ``ros2_sqlite3`` and ``ros2_mcap`` (ROS 2 bag folders through
rosbags) and ``mcap`` (a plain MCAP file of ROS 2 CDR messages through the ``mcap``
package). Everything is written under a temporary name and renamed when complete.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
from numpy.typing import NDArray
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from scipy.spatial.transform import Rotation

TF_MESSAGE = "geometry_msgs/TransformStamped[] transforms"
FORMATS = ("ros1", "ros2_sqlite3", "ros2_mcap", "mcap")
#: File name suffix (or none, for bag folders) of each format.
SUFFIX = {"ros1": ".bag", "ros2_sqlite3": "", "ros2_mcap": "", "mcap": ".mcap"}


class RecordingWriter:
    """Writes messages to one recording; use as a context manager."""

    def __init__(self, path: str | Path, fmt: str) -> None:
        if fmt not in FORMATS:
            raise ValueError(f"unknown recording format {fmt!r} (known: {', '.join(FORMATS)})")
        self.format = fmt
        self.path = Path(path)
        self.temporary = self.path.with_name(f".{self.path.name}.tmp")
        self.store = get_typestore(Stores.ROS1_NOETIC if fmt == "ros1" else Stores.ROS2_HUMBLE)
        if "tf2_msgs/msg/TFMessage" not in self.store.types:  # the noetic store lacks it
            self.store.register(get_types_from_msg(TF_MESSAGE, "tf2_msgs/msg/TFMessage"))
        self._channels: dict[str, Any] = {}
        self._writer: Any = None
        self._file: Any = None
        self._seq = 0

    def __enter__(self) -> RecordingWriter:
        if self.temporary.is_dir():
            shutil.rmtree(self.temporary)
        self.temporary.unlink(missing_ok=True)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if self.format == "ros1":
            from rosbags.rosbag1 import Writer as Ros1Writer

            self._writer = Ros1Writer(self.temporary)
            self._writer.open()
        elif self.format in ("ros2_sqlite3", "ros2_mcap"):
            from rosbags.rosbag2 import StoragePlugin
            from rosbags.rosbag2 import Writer as Ros2Writer

            plugin = StoragePlugin.SQLITE3 if self.format == "ros2_sqlite3" else StoragePlugin.MCAP
            self._writer = Ros2Writer(self.temporary, version=9, storage_plugin=plugin)
            self._writer.open()
        else:
            from mcap.writer import Writer as McapWriter

            self._file = self.temporary.open("wb")
            self._writer = McapWriter(self._file)
            self._writer.start(profile="ros2", library="oksm-pipeline")
        return self

    def _channel(self, topic: str, msgtype: str) -> Any:
        if topic not in self._channels:
            if self.format == "mcap":
                definition = self.store.generate_msgdef(msgtype)[0]
                schema = self._writer.register_schema(
                    name=msgtype, encoding="ros2msg", data=definition.encode()
                )
                self._channels[topic] = self._writer.register_channel(
                    topic=topic, message_encoding="cdr", schema_id=schema
                )
            else:
                self._channels[topic] = self._writer.add_connection(topic, msgtype, typestore=self.store)
        return self._channels[topic]

    def write(self, topic: str, message: Any, log_time_ns: int) -> None:
        """Write a message built by this writer's ``store`` (see the builders below)."""
        msgtype = message.__msgtype__
        channel = self._channel(topic, msgtype)
        if self.format == "ros1":
            self._writer.write(channel, log_time_ns, self.store.serialize_ros1(message, msgtype))
        elif self.format == "mcap":
            data = self.store.serialize_cdr(message, msgtype)
            self._writer.add_message(
                channel_id=channel, log_time=log_time_ns, data=data, publish_time=log_time_ns
            )
        else:
            self._writer.write(channel, log_time_ns, self.store.serialize_cdr(message, msgtype))

    def __exit__(
        self, kind: type[BaseException] | None, error: BaseException | None, tb: TracebackType | None
    ) -> None:
        if self.format == "mcap":
            self._writer.finish()
            self._file.close()
        else:
            self._writer.close()
        if error is not None:
            shutil.rmtree(
                self.temporary, ignore_errors=True
            ) if self.temporary.is_dir() else self.temporary.unlink(missing_ok=True)
            return
        if self.path.is_dir():
            shutil.rmtree(self.path)
        elif self.path.exists():
            self.path.unlink()
        if self.format in ("ros2_sqlite3", "ros2_mcap"):  # rosbags names the storage file after the folder
            for file in self.temporary.iterdir():
                if file.name.startswith(self.temporary.name):
                    file.rename(file.with_name(self.path.name + file.name[len(self.temporary.name) :]))
            metadata = self.temporary / "metadata.yaml"
            metadata.write_text(metadata.read_text().replace(self.temporary.name, self.path.name))
        self.temporary.rename(self.path)

    # --- message builders -------------------------------------------------------------------
    def header(self, stamp_ns: int, frame_id: str) -> Any:
        """A std_msgs Header of this writer's ROS version."""
        types = self.store.types
        stamp = types["builtin_interfaces/msg/Time"](
            sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000
        )
        if self.format == "ros1":
            self._seq += 1
            return types["std_msgs/msg/Header"](seq=self._seq, stamp=stamp, frame_id=frame_id)
        return types["std_msgs/msg/Header"](stamp=stamp, frame_id=frame_id)

    def image(self, stamp_ns: int, frame_id: str, pixels: NDArray[Any], encoding: str) -> Any:
        """A sensor_msgs Image of ``pixels`` as ``encoding`` says: rgb8/bgr8 (h, w, 3) or bgra8
        (h, w, 4) uint8, 16UC1 (h, w) uint16, 32FC1 (h, w) float32."""
        pixels = np.ascontiguousarray(pixels)
        height, width = pixels.shape[:2]
        data = pixels.view(np.uint8).reshape(-1)
        return self.store.types["sensor_msgs/msg/Image"](
            header=self.header(stamp_ns, frame_id),
            height=height,
            width=width,
            encoding=encoding,
            is_bigendian=0,
            step=data.size // height,
            data=data,
        )

    def camera_info(
        self,
        stamp_ns: int,
        frame_id: str,
        width: int,
        height: int,
        K: NDArray[np.float64],
        distortion: NDArray[np.float64],
    ) -> Any:
        """A plumb_bob sensor_msgs CameraInfo."""
        types = self.store.types
        P = np.zeros((3, 4))
        P[:, :3] = K
        roi = types["sensor_msgs/msg/RegionOfInterest"](
            x_offset=0, y_offset=0, height=0, width=0, do_rectify=False
        )
        fields = {
            "d": np.asarray(distortion, float),
            "k": K.reshape(-1).astype(float),
            "r": np.eye(3).reshape(-1),
            "p": P.reshape(-1),
        }
        if self.format == "ros1":
            fields = {name.upper(): value for name, value in fields.items()}
        return types["sensor_msgs/msg/CameraInfo"](
            header=self.header(stamp_ns, frame_id),
            height=height,
            width=width,
            distortion_model="plumb_bob",
            binning_x=0,
            binning_y=0,
            roi=roi,
            **fields,
        )

    def tf(self, stamp_ns: int, transforms: list[tuple[str, str, NDArray[np.float64]]]) -> Any:
        """A tf2_msgs TFMessage of (parent, child, parent_from_child) transforms."""
        types = self.store.types
        items = []
        for parent, child, matrix in transforms:
            x, y, z, w = Rotation.from_matrix(matrix[:3, :3]).as_quat()
            transform = types["geometry_msgs/msg/Transform"](
                translation=types["geometry_msgs/msg/Vector3"](
                    x=matrix[0, 3], y=matrix[1, 3], z=matrix[2, 3]
                ),
                rotation=types["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=w),
            )
            items.append(
                types["geometry_msgs/msg/TransformStamped"](
                    header=self.header(stamp_ns, parent), child_frame_id=child, transform=transform
                )
            )
        return types["tf2_msgs/msg/TFMessage"](transforms=items)
