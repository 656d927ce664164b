"""The shipped message definitions and hashes are those of rosbags' Jazzy typestore."""

from __future__ import annotations

import pytest

from thrust_estimator.bag.metadata import typestore
from thrust_estimator.bag.msgdefs import MSGDEFS


@pytest.mark.parametrize("msgtype", sorted(MSGDEFS))
def test_msgdefs_are_the_typestores(msgtype: str) -> None:
    store = typestore()
    msgdef, _ = store.generate_msgdef(msgtype, ros_version=2)
    assert MSGDEFS[msgtype] == (msgdef, store.hash_rihs01(msgtype))
