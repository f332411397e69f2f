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
