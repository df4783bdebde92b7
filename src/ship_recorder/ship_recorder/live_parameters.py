"""The graph's live parameters in Foxglove's Parameters panel: got and set over the nodes' own services.

Foxglove names a parameter `/ship/controller.compensation.k` (the node's full name, a dot,
the parameter), as foxglove_bridge does.  Only what a node can change while it runs is
offered: the parameters it declared without read_only (ship_graph.parameters.declare:
the controller's Q^u gains, the disturbance's wind, ...).  A get or set goes to the node's
rcl_interfaces services (list/describe/get/set_parameters), so the node's own checks
apply as for `ros2 param set`, and the change is on /parameter_events, hence in the bag.

The SDK calls the listener from its own thread; each call waits for the node's answer
(the recorder's executor delivers it) at most `timeout_s` (5 s: under a loaded CI machine
2 s was missed).  A refused set is logged with
the node's reason and Foxglove is sent the value that holds.
"""

from __future__ import annotations

import threading

from foxglove.websocket import Parameter as FoxgloveParameter
from foxglove.websocket import ParameterType, ServerListener
from rcl_interfaces.msg import Parameter, ParameterValue
from rcl_interfaces.msg import ParameterType as RosType
from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters, SetParameters

# the rcl_interfaces ParameterValue field of each type that Foxglove can show and set
_FIELDS = {
    RosType.PARAMETER_BOOL: "bool_value",
    RosType.PARAMETER_INTEGER: "integer_value",
    RosType.PARAMETER_DOUBLE: "double_value",
    RosType.PARAMETER_STRING: "string_value",
    RosType.PARAMETER_DOUBLE_ARRAY: "double_array_value",
    RosType.PARAMETER_INTEGER_ARRAY: "integer_array_value",
    RosType.PARAMETER_BOOL_ARRAY: "bool_array_value",
    RosType.PARAMETER_STRING_ARRAY: "string_array_value",
}
_SERVICES = {
    ListParameters: "list_parameters",
    DescribeParameters: "describe_parameters",
    GetParameters: "get_parameters",
    SetParameters: "set_parameters",
}
_CAST = {"bool_value": bool, "integer_value": int, "double_value": float, "string_value": str}


class LiveParameters(ServerListener):
    """Foxglove's get/set of parameters, for the nodes `/NAMESPACE/NODE` of `nodes`."""

    def __init__(self, node, nodes: list[str], timeout_s: float = 5.0) -> None:
        self.node = node
        self.timeout_s = timeout_s
        namespace = node.get_namespace().rstrip("/")
        self.nodes = [f"{namespace}/{name}" for name in nodes]
        # made here, before the executor spins: rclpy's EventsExecutor takes a node's entities
        # as they were when it was added
        self._clients = {
            (name, service_type): node.create_client(service_type, f"{name}/{service}")
            for name in self.nodes
            for service_type, service in _SERVICES.items()
        }
        self._types: dict[str, dict[str, int]] = {}  # node -> {parameter: its rcl type}, once listed

    # --- the SDK's callbacks ---------------------------------------------------------------

    def on_get_parameters(self, client, param_names: list[str], request_id=None) -> list[FoxgloveParameter]:
        wanted = set(param_names)
        found = []
        for node in self.nodes:
            names = [n for n in self._writable(node) if not wanted or f"{node}.{n}" in wanted]
            found += self._get(node, names)
        return found

    def on_set_parameters(self, client, parameters: list[FoxgloveParameter], request_id=None):
        try:
            return self._set(parameters)
        except (TypeError, ValueError) as exc:  # a value of the wrong kind: refused, the run goes on
            self.node.get_logger().warning(f"live view: parameters not set: {exc}")
            return []

    def _set(self, parameters: list[FoxgloveParameter]) -> list[FoxgloveParameter]:
        by_node: dict[str, list[FoxgloveParameter]] = {}
        for parameter in parameters:
            node, _, name = parameter.name.partition(".")
            if node in self.nodes and name in self._writable(node):
                by_node.setdefault(node, []).append(parameter)
            else:
                self.node.get_logger().warning(f"live view: no live parameter {parameter.name} to set")
        result = []
        for node, wanted in by_node.items():
            names = [p.name.partition(".")[2] for p in wanted]
            values = [self._to_ros(node, n, p.get_value()) for n, p in zip(names, wanted, strict=True)]
            request = SetParameters.Request(parameters=values)
            response = self._call(node, SetParameters, "set_parameters", request)
            for name, outcome in zip(names, response.results if response else [], strict=False):
                if not outcome.successful:
                    self.node.get_logger().warning(f"live view: {node} refused {name}: {outcome.reason}")
            result += self._get(node, names)  # what holds now, set or not
        return result

    # --- the nodes' services ---------------------------------------------------------------

    def _writable(self, node: str) -> dict[str, int]:
        """The node's parameters that are not read-only, with their types (asked once)."""
        if node not in self._types:
            listed = self._call(node, ListParameters, "list_parameters", ListParameters.Request())
            if listed is None:
                return {}
            names = list(listed.result.names)
            request = DescribeParameters.Request(names=names)
            described = self._call(node, DescribeParameters, "describe_parameters", request)
            if described is None:
                return {}
            self._types[node] = {
                d.name: d.type for d in described.descriptors if not d.read_only and d.type in _FIELDS
            }
        return self._types[node]

    def _get(self, node: str, names: list[str]) -> list[FoxgloveParameter]:
        if not names:
            return []
        response = self._call(node, GetParameters, "get_parameters", GetParameters.Request(names=names))
        if response is None:
            return []
        return [
            _to_foxglove(f"{node}.{name}", value) for name, value in zip(names, response.values, strict=True)
        ]

    def _to_ros(self, node: str, name: str, value) -> Parameter:
        """A Foxglove value as the node declared it (a whole float comes as an integer)."""
        kind = self._types[node][name]
        field = _FIELDS[kind]
        if field in _CAST:
            native = _CAST[field](value)
        else:
            native = [_CAST[field.replace("_array", "")](v) for v in value]
        return Parameter(name=name, value=ParameterValue(type=kind, **{field: native}))

    def _call(self, node: str, service_type, service: str, request):
        """The node's answer, or None (logged) when it does not come within timeout_s."""
        client = self._clients[(node, service_type)]
        if not client.wait_for_service(timeout_sec=self.timeout_s):
            self.node.get_logger().warning(f"live view: {node}/{service} not available")
            return None
        done = threading.Event()
        future = client.call_async(request)
        future.add_done_callback(lambda _: done.set())
        if not done.wait(self.timeout_s):
            future.cancel()
            self.node.get_logger().warning(f"live view: {node}/{service}: no answer in {self.timeout_s} s")
            return None
        return future.result()


def _to_foxglove(name: str, value: ParameterValue) -> FoxgloveParameter:
    field = _FIELDS[value.type]
    native = getattr(value, field)
    if field == "double_value":
        return FoxgloveParameter(name, value=float(native), type=ParameterType.Float64)
    if field == "double_array_value":
        return FoxgloveParameter(name, value=[float(v) for v in native], type=ParameterType.Float64Array)
    return FoxgloveParameter(name, value=list(native) if field.endswith("_array_value") else native)
