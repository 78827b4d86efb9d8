"""A reader of MCAP recordings that has no project messages and no rclpy: a script for
`python -I -c`, the `rosbags` type store built from the recording's own schemas. The tests
that check a recording opens in stock tools give it the lines that turn one decoded message
(`msg`, of schema `schema`, on `channel`) into a JSON row of `out`."""
from __future__ import annotations

import textwrap

_HEAD = """
import json, sys
from mcap.reader import make_reader
from rosbags.typesys import Stores, get_typestore, get_types_from_msg
store, out = get_typestore(Stores.EMPTY), {}
with open(sys.argv[1], "rb") as f:
    for schema, channel, message in make_reader(f).iter_messages(topics=sys.argv[2:]):
        types = get_types_from_msg(schema.data.decode(), schema.name)
        store.register({k: v for k, v in types.items() if k not in store.fielddefs})
        msg = store.deserialize_cdr(message.data, next(iter(types)))   # the top-level type
"""


def stock_reader(row_code: str) -> str:
    """The script; `row_code` runs once per message (indented into the loop for you);
    argv: FILE TOPIC..., prints {topic: [rows]} as JSON."""
    body = textwrap.indent(textwrap.dedent(row_code).strip("\n"), " " * 8)
    return _HEAD + body + "\nprint(json.dumps(out))\n"
