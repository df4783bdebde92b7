"""Node parameters: declared with descriptors and ranges, read-only unless dynamic."""

from __future__ import annotations

from collections.abc import Callable

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult

# Set to a list by lifecycle.print_parameters (a node's --help): every declaration is kept in
# it as (name, default, descriptor).
DECLARED: list | None = None


def declare(
    node, name: str, default, description: str, low=None, high=None, choices=None, dynamic: bool = False
):
    """Declare a parameter with its description and range; return its value.

    A value out of range or of the wrong type raises here, at start-up, naming the
    parameter; choices are checked the same way for string parameters.  Parameters are
    read_only (a set while running is refused, naming it) unless dynamic: then the node
    applies a new value in its on-set callback (see on_set_parameters).
    """
    descriptor = ParameterDescriptor(description=description, read_only=not dynamic)
    if low is not None:
        if isinstance(default, float):
            descriptor.floating_point_range = [FloatingPointRange(from_value=low, to_value=high)]
        else:
            descriptor.integer_range = [IntegerRange(from_value=low, to_value=high)]
    if choices:
        descriptor.additional_constraints = f"one of {', '.join(choices)}"
    if DECLARED is not None:
        DECLARED.append((name, default, descriptor))
    value = node.declare_parameter(name, default, descriptor).value
    if value is None and isinstance(default, list):
        value = []  # a YAML `[]` has no element type, so rcl leaves the parameter unset
    if choices and value not in choices:
        raise ValueError(f"parameter '{name}': '{value}' is not one of {', '.join(choices)}")
    return value


def on_set_parameters(node, apply: Callable[[dict[str, object]], str | None]) -> None:
    """Call apply({name: value}) for every accepted set of the node's dynamic parameters.

    rclpy has checked type, range and read_only before; apply returns None when the new
    values took effect, or the reason they cannot (the set is then refused, nothing
    applied).
    """

    def callback(parameters):
        reason = apply({p.name: p.value for p in parameters})
        if reason is None:
            node.get_logger().info(
                "parameters set: " + ", ".join(f"{p.name} = {p.value}" for p in parameters)
            )
        return SetParametersResult(successful=reason is None, reason=reason or "")

    node.add_on_set_parameters_callback(callback)
