"""Every real log under the real-data folder: which are read (and how many messages) and which are
refused, and why; broken files made here (truncated, empty) too."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from pipeline.recordings.formats import Recording, RecordingError, find_recordings
from tests.conftest import REALDATA, require

#: Recording (relative to realdata) -> total messages an inventory counts.
READ = {
    "rosbag/ros1/evo/tf_example.bag": 518,
    "rosbag/ros1/rosbag_js/example.bag": 8647,
    "rosbag/ros1/rosbag_js/example-bz2.bag": 8647,
    "rosbag/ros1/rosbag_js/example-lz4.bag": 8647,
    "rosbag/ros1/rosbag_js/example-unsorted-chunks.bag": 3,
    "rosbag/ros1/rosbag_js/no-messages.bag": 0,
    "rosbag/ros2_sqlite3/evo/tf_example": 518,
    "rosbag/ros2_sqlite3/rosbag2/cdr_test": 7,
    "rosbag/ros2_sqlite3/rosbag2/empty_bag": 0,
    "rosbag/ros2_sqlite3/rosbag2/talker": 0,
    "mcap/evo/nav2_turtlebot.mcap": 8197,
    "mcap/ros2_sensor_msgs/rosbag2_2025_09_10-13_03_56_0.mcap": 194,
    "mcap/rosbag2/cdr_test": 7,
    "mcap/rosbag2/reindex_multiple_files_no_metadata": 3177,  # no metadata.yaml: the files are read together
    "mcap/rosbag2/single_files/only_topics.mcap": 7,
    "mcap/rosbag2/talker": 0,
    "mcap/rosbag2/wbag": 6074,  # one bag split over five files
    "mcap/conformance/TenMessages.mcap": 10,
    "mcap/conformance/TenMessages-ch-chx-st-sum.mcap": 10,  # mcap 1.6's indexed reader fails on it
    "mcap/protobuf/simple-protobuf.mcap": 293,
    "mcap/protobuf/simple_protobuf_vec3.mcap": 5,
}
#: Recording -> a phrase its refusal must contain.
REFUSED = {
    "rosbag/ros1/rosbag_js/empty-file.bag": "empty file",
    "rosbag/ros2_sqlite3/rosbag2/single_files/topics_and_services.db3": "AddTwoInts_Event",
    "mcap/rosbag2/bag_with_topics_and_service_events": "Could not parse",
    "mcap/rosbag2/single_files/only_services.mcap": "Could not parse",
    "mcap/rosbag2/single_files/topics_and_services.mcap": "Could not parse",
    "mcap/rosbag2/wrong_rmw_test": "wrong_format",
}


def test_every_real_recording_is_either_read_or_refused() -> None:
    root = require(REALDATA)
    found = {
        p.relative_to(root).as_posix()
        for p in find_recordings(root / "rosbag") + find_recordings(root / "mcap")
    }
    conformance = {f for f in found if "/conformance/" in f}
    assert found - conformance - set(READ) - set(REFUSED) == set()
    assert (set(READ) | set(REFUSED)) - found == set()


@pytest.mark.parametrize("name", sorted(READ))
def test_readable_recordings_and_their_message_counts(name: str) -> None:
    recording = Recording(require(REALDATA / name))
    inventory = recording.inventory()
    assert sum(count for _, count in inventory.topics.values()) == READ[name]
    decodable = sum(
        count for topic, (_, count) in inventory.topics.items() if topic not in inventory.undecodable
    )
    assert sum(1 for _ in recording.messages()) == decodable


def test_non_ros_channels_are_listed_not_decoded() -> None:
    inventory = Recording(require(REALDATA / "mcap/protobuf/simple_protobuf_vec3.mcap")).inventory()
    assert inventory.undecodable and all("not ROS" in why for why in inventory.undecodable.values())


@pytest.mark.parametrize("name", sorted(REFUSED))
def test_broken_recordings_are_refused_with_the_reason(name: str) -> None:
    path = require(REALDATA / name)
    with pytest.raises(RecordingError) as caught:
        recording = Recording(path)
        recording.inventory()
        list(recording.messages())  # the .db3 lists its topics but cannot decode service events
    assert REFUSED[name] in str(caught.value)
    assert str(path) in str(caught.value)


@pytest.mark.parametrize("name", ["mcap/evo/nav2_turtlebot.mcap", "rosbag/ros1/evo/tf_example.bag"])
def test_a_truncated_file_is_refused(name: str, tmp_path: Path) -> None:
    source = require(REALDATA / name)
    cut = tmp_path / source.name
    cut.write_bytes(source.read_bytes()[: source.stat().st_size // 2])
    with pytest.raises(RecordingError) as caught:
        list(Recording(cut).messages())
    assert cut.name in str(caught.value)


def test_a_folder_without_storage_files_is_refused(tmp_path: Path) -> None:
    (tmp_path / "bag").mkdir()
    (tmp_path / "bag" / "notes.txt").write_text("no bag here")
    with pytest.raises(RecordingError, match=r"no metadata\.yaml"):
        Recording(tmp_path / "bag")


def test_a_split_bag_without_metadata_reads_as_one(tmp_path: Path) -> None:
    source = require(REALDATA / "mcap/rosbag2/reindex_multiple_files_no_metadata")
    shutil.copytree(source, tmp_path / "bag")
    assert find_recordings(tmp_path) == [tmp_path / "bag"]
