"""`params`: a running node's ROS parameters through its parameter services (no ros2cli).

  params                              # the nodes running in this domain
  params orchestrator                 # name, type, value, read-only, what it does
  params uav_0 --get tick_timeout_s
  params planner --set max_time_budget_s=4.0    # typed by the node's descriptor
Same domain as the launch: `source tools/env.sh DOMAIN_ID` (the launcher prints the id).
"""
from __future__ import annotations

import argparse
import os
import sys
import time

from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters, SetParameters

from uav_crowd_common.cli import add_debug, guarded

_FIELDS = {ParameterType.PARAMETER_BOOL: ("bool", "bool_value"),
           ParameterType.PARAMETER_INTEGER: ("int", "integer_value"),
           ParameterType.PARAMETER_DOUBLE: ("double", "double_value"),
           ParameterType.PARAMETER_STRING: ("string", "string_value")}


class ParamClient:
    """The four parameter services of the node `target`, called from `node`."""

    def __init__(self, node, target: str, timeout_s: float):
        self.node, self.target, self.timeout_s = node, target.lstrip("/"), timeout_s
        base = "/" + self.target
        self.clients = {kind: node.create_client(srv, f"{base}/{kind}") for kind, srv in (
            ("list_parameters", ListParameters), ("describe_parameters", DescribeParameters),
            ("get_parameters", GetParameters), ("set_parameters", SetParameters))}

    def wait(self) -> None:
        deadline = time.monotonic() + self.timeout_s
        shown = time.monotonic()
        for client in self.clients.values():
            while not client.wait_for_service(timeout_sec=0.2):
                left = deadline - time.monotonic()
                if left <= 0:
                    seen = sorted(self.node.get_node_names())
                    raise LookupError(f"no node {self.target!r} answered within {self.timeout_s:g} s "
                                      f"(nodes seen: {', '.join(seen) or 'none'}; same "
                                      f"ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID', '0')}?)")
                if time.monotonic() - shown >= 2.0:
                    print(f"waiting for {self.target}'s parameter services ({left:.0f} s left)",
                          file=sys.stderr, flush=True)
                    shown = time.monotonic()

    def call(self, kind: str, request):
        import rclpy

        future = self.clients[kind].call_async(request)
        rclpy.spin_until_future_complete(self.node, future, timeout_sec=self.timeout_s)
        if not future.done():
            raise LookupError(f"{self.target}/{kind}: no answer within {self.timeout_s:g} s")
        return future.result()

    def names(self) -> list[str]:
        return sorted(self.call("list_parameters", ListParameters.Request()).result.names)

    def describe(self, names: list[str]) -> list:
        return list(self.call("describe_parameters", DescribeParameters.Request(names=names)).descriptors)

    def values(self, names: list[str]) -> list:
        return list(self.call("get_parameters", GetParameters.Request(names=names)).values)

    def set(self, name: str, value: ParameterValue):
        req = SetParameters.Request(parameters=[Parameter(name=name, value=value)])
        return self.call("set_parameters", req).results[0]


def show(value: ParameterValue) -> str:
    if value.type not in _FIELDS:
        return "(not set)" if value.type == ParameterType.PARAMETER_NOT_SET else "(array)"
    v = getattr(value, _FIELDS[value.type][1])
    return ("true" if v else "false") if isinstance(v, bool) else (v if v != "" else "''") if isinstance(v, str) else str(v)


def typed_value(ptype: int, text: str, name: str) -> ParameterValue:
    """`text` as a ParameterValue of the node's declared type."""
    if ptype not in _FIELDS:
        raise ValueError(f"{name}: only bool, int, double and string parameters can be set here")
    type_name, field = _FIELDS[ptype]
    try:
        if ptype == ParameterType.PARAMETER_BOOL:
            if text.lower() not in ("true", "false"):
                raise ValueError
            v = text.lower() == "true"
        else:
            v = {"int": int, "double": float, "string": str}[type_name](text)
    except ValueError:
        raise ValueError(f"{name}={text}: must be {'an' if type_name == 'int' else 'a'} {type_name}") from None
    return ParameterValue(type=ptype, **{field: v})


SETTLE_S = 1.0


def run(args) -> int:
    import rclpy

    rclpy.init()
    node = rclpy.create_node(f"params_cli_{os.getpid()}")
    try:
        if not args.node:
            # discovery: until the graph has been still for SETTLE_S (a first node seen is not
            # every node), or the timeout
            deadline = time.monotonic() + args.timeout
            names: list = []
            still_since = time.monotonic()
            while time.monotonic() < deadline:
                time.sleep(0.25)
                seen = sorted(n for n in node.get_node_names() if n != node.get_name())
                if seen != names:
                    names, still_since = seen, time.monotonic()
                elif names and time.monotonic() - still_since >= SETTLE_S:
                    break
            print("\n".join(names) if names else "no nodes seen in this domain", flush=True)
            return 0
        client = ParamClient(node, args.node, args.timeout)
        client.wait()
        known = client.names()
        wanted = [args.get] if args.get else known
        for name in wanted + [s.partition("=")[0] for s in args.set]:
            if name not in known:
                raise ValueError(f"{client.target} has no parameter {name!r} (params {client.target} lists them)")
        descs = dict(zip(wanted, client.describe(wanted)))
        code = 0
        for item in args.set:
            name, eq, text = item.partition("=")
            if not eq:
                raise ValueError(f"--set {item}: expected KEY=VALUE")
            result = client.set(name, typed_value(client.describe([name])[0].type, text, name))
            if result.successful:
                print(f"{client.target}: {name} = {text}")
            else:
                print(f"params: error: {client.target} refused {name}={text}: {result.reason}",
                      file=sys.stderr)
                code = 2
        if args.set:
            return code
        rows = [(n, _FIELDS.get(descs[n].type, ("?",))[0], show(v),
                 "read-only" if descs[n].read_only else "", descs[n].description)
                for n, v in zip(wanted, client.values(wanted))]
        if args.get:
            print(rows[0][2])
            return 0
        widths = [max(len(r[i]) for r in rows) for i in range(4)]
        for r in rows:
            print("  ".join(c.ljust(w) for c, w in zip(r, widths)) + "  " + r[4])
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="params", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("node", nargs="?", help="node name (no name: list the running nodes)")
    p.add_argument("--get", metavar="KEY", help="print one parameter's value")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="set a parameter (repeatable); the node may refuse it, with its reason")
    p.add_argument("--timeout", type=float, default=5.0, help="seconds to wait for the node (default 5)")
    add_debug(p)
    args = p.parse_args(argv)
    return guarded("params", lambda: run(args), args.debug, (LookupError, ValueError, OSError))


if __name__ == "__main__":
    sys.exit(main())
