"""What crane-bag says about a path that is not a bag."""

from __future__ import annotations

import pytest

from crane_bringup.bag import BagError, info


def test_a_plain_file_is_not_a_bag_and_is_not_called_missing(tmp_path):
    notes = tmp_path / "notes.txt"
    notes.write_text("hello")
    with pytest.raises(BagError, match=r"notes.txt: not a bag: a bag is a directory"):
        info(notes)


def test_a_missing_path_and_an_empty_directory_are_told_apart(tmp_path):
    with pytest.raises(BagError, match=r"nothing: no such bag directory"):
        info(tmp_path / "nothing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(BagError, match=r"empty: not a bag: no .mcap file in it"):
        info(tmp_path / "empty")


def test_a_flushed_bag_is_readable_before_it_is_closed(tmp_path):
    """What a SIGKILL leaves: every message written before the last flush is in the file,
    though the chunk was far from the 1 MiB at which rosbags closes one by itself."""
    from crane_bringup.bag import BagWriter, read_messages, typestore

    types = typestore().types
    msgtype = "crane_interfaces/msg/DriveForce"
    writer = BagWriter(tmp_path / "bag")
    try:
        for k in range(5):
            stamp = types["builtin_interfaces/msg/Time"](0, k * 10_000_000)
            header = types["std_msgs/msg/Header"](stamp=stamp, frame_id="world")
            msg = types[msgtype](header=header, trolley=float(k), gantry=0.0, hoist_rate=0.0)
            writer.write("/crane/drive_force", msgtype, k * 10_000_000, msg)
        writer.flush()
        got = [m.msg.trolley for m in read_messages(tmp_path / "bag")]  # not closed yet
        assert got == pytest.approx([0.0, 1.0, 2.0, 3.0, 4.0])
    finally:
        writer.close()
