"""MessageEncoder: schemas and bytes per encoding, read back by the real decoders."""

from __future__ import annotations

import json

import numpy as np
import pytest
from rosbags.typesys import Stores, get_typestore

from proprio_logs.errors import OutputError
from proprio_logs.writers import MessageEncoder

ARRAY = "std_msgs/msg/Float64MultiArray"


@pytest.mark.parametrize("encoding", ["cdr", "ros1", "json"])
def test_a_strided_array_encodes_as_its_values(encoding: str) -> None:
    values = np.arange(12.0).reshape(3, 4)
    enc = MessageEncoder(encoding)
    strided = enc.encode(ARRAY, {"data": values[:, ::2]})
    assert strided == enc.encode(ARRAY, {"data": values[:, ::2].copy()})
    if encoding == "json":
        assert json.loads(strided)["data"] == [0.0, 2.0, 4.0, 6.0, 8.0, 10.0]
    else:
        ts = get_typestore(Stores.ROS1_NOETIC if encoding == "ros1" else Stores.ROS2_HUMBLE)
        read = ts.deserialize_ros1 if encoding == "ros1" else ts.deserialize_cdr
        assert read(strided, ARRAY).data.tolist() == [0.0, 2.0, 4.0, 6.0, 8.0, 10.0]


def test_json_writes_nan_as_null_unless_asked_not_to() -> None:
    msg = {"data": [1.0, float("nan")]}
    assert json.loads(MessageEncoder("json").encode(ARRAY, msg))["data"] == [1.0, None]
    name, schema_encoding, schema = MessageEncoder("json").schema(ARRAY)
    assert (name, schema_encoding) == (ARRAY, "jsonschema")
    assert json.loads(schema)["properties"]["data"]["items"] == {"type": ["number", "null"]}
    plain = MessageEncoder("json", nan_as_null=False)
    assert plain.encode(ARRAY, msg).endswith(b'"data":[1.0,NaN]}')
    assert json.loads(plain.schema(ARRAY)[2])["properties"]["data"]["items"] == {"type": "number"}


def test_schema_names_and_refusals() -> None:
    assert MessageEncoder("ros1").schema("std_msgs/msg/String")[:2] == ("std_msgs/String", "ros1msg")
    assert MessageEncoder("cdr").schema("std_msgs/msg/String")[:2] == ("std_msgs/msg/String", "ros2msg")
    with pytest.raises(OutputError, match="Unknown message encoding 'xml'"):
        MessageEncoder("xml")
    with pytest.raises(OutputError, match="unknown to the rosbags typestore"):
        MessageEncoder("cdr").encode("my_msgs/msg/Nothing", {})
