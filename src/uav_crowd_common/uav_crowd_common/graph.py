"""Watching the ROS graph: which of the expected peers have been discovered."""
from __future__ import annotations


def missing_peers(node, expected: list[str]) -> list[str]:
    """Names in `expected` that `node` does not yet see in the graph."""
    seen = set(node.get_node_names())
    return [name for name in expected if name not in seen]
