"""Real rclpy nodes in this process, talking over DDS on the test's own domain."""
from __future__ import annotations

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

from drill_twin.core.params import ControllerParams, DrillstringParams, ParameterError
from drill_twin.nodes.device_node import DeviceNode
from drill_twin.nodes.runtime import NodeExit


def ControllerNode(**kwargs):  # noqa: N802 - the controller device's node
    return DeviceNode('controller', **kwargs)


def PlantNode(**kwargs):  # noqa: N802
    return DeviceNode('plant', **kwargs)


def set_remotely(context, target_name: str, params: list[Parameter], *nodes):
    """Set parameters through the node's parameter service, as `ros2 param set` does."""
    client_node = rclpy.create_node('param_setter', context=context)
    executor = SingleThreadedExecutor(context=context)
    for n in (client_node, *nodes):
        executor.add_node(n)
    client = AsyncParameterClient(client_node, target_name)
    assert client.wait_for_services(timeout_sec=10.0)
    future = client.set_parameters(params)
    executor.spin_until_future_complete(future, timeout_sec=10.0)
    assert future.done()
    executor.shutdown()
    client_node.destroy_node()
    return future.result().results


def test_runtime_change_is_validated_and_applied(rclpy_context):
    node = ControllerNode(context=rclpy_context)
    try:
        assert node.get_fully_qualified_name() == '/drill/controller'
        (bad,) = set_remotely(rclpy_context, '/drill/controller', [Parameter('kp', value=-1.0)], node)
        assert not bad.successful
        assert 'kp' in bad.reason
        assert node.state.records[ControllerParams].kp == 2.0                      # the running controller is unaffected
        (nan,) = set_remotely(rclpy_context, '/drill/controller', [Parameter('ki', value=float('nan'))], node)
        assert not nan.successful and 'ki' in nan.reason
        (good,) = set_remotely(rclpy_context, '/drill/controller', [Parameter('kp', value=30.0)], node)
        assert good.successful
        assert node.state.records[ControllerParams].kp == 30.0
        (sp,) = set_remotely(rclpy_context, '/drill/controller',
                             [Parameter('setpoint_values', value=[4.0])], node)
        assert sp.successful and node.state.step(5.0, [0.0, 0.0]) is not None
        assert node.state.value('omega_ref') == 4.0
        (mode,) = set_remotely(rclpy_context, '/drill/controller', [Parameter('mode', value='pid')], node)
        assert not mode.successful and "'open_loop'" in mode.reason
        (lqg,) = set_remotely(rclpy_context, '/drill/controller', [Parameter('mode', value='lqg')], node)
        assert not lqg.successful and 'set at start-up only' in lqg.reason
        assert node.state.records[ControllerParams].mode == 'pi'
    finally:
        node.destroy_node()


def test_start_up_only_parameters_are_refused_while_running(rclpy_context):
    node = PlantNode(context=rclpy_context)
    try:
        (r,) = set_remotely(rclpy_context, '/drill/plant', [Parameter('j1', value=400.0)], node)
        assert not r.successful and 'read-only' in r.reason
        assert node.state.records[DrillstringParams].j1 == 374.0
    finally:
        node.destroy_node()


def test_descriptors_carry_read_only_and_ranges_rqt_can_use(rclpy_context):
    import sys
    node = ControllerNode(context=rclpy_context)
    try:
        j1, kp, rate, dead, mode = node.describe_parameters(['j1', 'kp', 'rate_hz', 'dead_after_steps', 'mode'])
        assert j1.read_only and not kp.read_only and rate.read_only and not mode.read_only
        assert 'read at start-up only' in j1.additional_constraints
        (r,) = j1.floating_point_range            # (0, +inf): the open side as the largest double
        assert r.from_value == 0.0 and r.to_value == sys.float_info.max
        (r,) = dead.integer_range                 # [1, 100000]
        assert (r.from_value, r.to_value) == (1, 100000)
        assert not mode.floating_point_range and not mode.integer_range
    finally:
        node.destroy_node()


@pytest.mark.parametrize('override, words', [
    (Parameter('j1', value=-374.0), ['j1']),
    (Parameter('rate_hz', value=0.0), ['rate_hz']),
    (Parameter('clock_mode', value='fast'), ['clock_mode', "'lockstep'"]),
])
def test_bad_start_up_value_refuses_to_construct(rclpy_context, override, words):
    with pytest.raises((ParameterError, rclpy.exceptions.InvalidParameterValueException)) as exc:
        PlantNode(context=rclpy_context, parameter_overrides=[override])
    for w in words:
        assert w in str(exc.value)


def test_namespace_moves_the_node(rclpy_context):
    node = PlantNode(context=rclpy_context, namespace='/rig2')
    try:
        assert node.get_fully_qualified_name() == '/rig2/plant'
        assert node.resolve_topic_name('joint_states') == '/rig2/joint_states'
    finally:
        node.destroy_node()


def test_non_finite_plant_state_stops_with_an_error(rclpy_context):
    node = PlantNode(context=rclpy_context, parameter_overrides=[
        Parameter('j1', value=1e-300), Parameter('omega1_0', value=1.0), Parameter('clock_mode', value='lockstep')])
    try:
        with pytest.raises(NodeExit, match='not finite'):
            node.publish_step(1, [(1e308,)])
    finally:
        node.destroy_node()
