"""The plant, controller and reference nodes' parameters, as the ROS tools see them: the
standard parameter services answer (what ``ros2 param list/get/dump/describe`` call), changes
are refused with a reason, and a bad parameter is a one-line error naming it (exit 2)."""
from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest

PY = sys.executable

BAD = [
    # (module, parameter override, what the one line must name)
    ('hydro_plants.plant_node', 'machine:=nonexistent', "'machine'"),
    ('hydro_plants.plant_node', 'duration:=abc', "'duration'"),
    ('hydro_plants.plant_node', 'mode:=fast', "'mode'"),
    ('hydro_plants.plant_node', 'control_rate:=0', "'control_rate'"),
    ('hydro_plants.plant_node', 'load:=bogus', "'load'"),
    ('hydro_plants.plant_node', 'sensor_noise:=maybe', "'sensor_noise'"),
    ('hydro_plants.plant_node', 'seed:=1.5', "'seed'"),
    ('hydro_plants.plant_node', 'preset:=bogus', 'preset'),
    ('hydro_plants.plant_node', 'duratoin:=3', "'duratoin'"),
    ('hydro_plants.plant_node', 'use_sim_time:=abc', "'use_sim_time'"),   # refused by rclpy
    ('hydro_controllers.controller_node', 'machine:=nonexistent', "'machine'"),
    ('hydro_controllers.controller_node', 'family:=bogus', "'family'"),
    ('hydro_controllers.controller_node', 'control_rate:=fast', "'control_rate'"),
    ('hydro_controllers.controller_node', 'params_file:=/nonexistent.yaml', "'params_file'"),
    ('hydro_controllers.reference_node', 'machine:=nonexistent', "'machine'"),
    ('hydro_controllers.reference_node', 'trajectory:=5', "'trajectory'"),
    ('hydro_controllers.reference_node', 'min_subscribers:=-1', "'min_subscribers'"),
]
# no namespace and no machine named: with several machines installed the node cannot guess
NO_MACHINE = ['hydro_plants.plant_node', 'hydro_controllers.controller_node',
              'hydro_controllers.reference_node']


@pytest.mark.parametrize('module,override,names', BAD,
                         ids=[f'{m.split(".")[-1]}-{o}' for m, o, _ in BAD])
def test_a_bad_parameter_is_one_line_and_exit_2(module, override, names, ros_env):
    # in the crane's namespace, as a user starts them: the machine is the namespace's
    proc = subprocess.run([PY, '-m', module, '--ros-args', '-r', '__ns:=/crane', '-p', override],
                          capture_output=True, text=True, timeout=60, env=ros_env)
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode == 2, proc.stderr
    assert 'Traceback' not in proc.stderr
    assert len(lines) == 1, proc.stderr
    assert names in lines[0] and lines[0].startswith(module.split('.')[-1] + ':')


@pytest.mark.parametrize('module', NO_MACHINE)
def test_no_machine_and_no_namespace_names_the_installed_machines(module, ros_env):
    from hydro_msgs_py.plugins import machine_names
    proc = subprocess.run([PY, '-m', module, '--ros-args', '-p', 'duration:=1.0'
                           if module.endswith('plant_node') else 'mode:=lockstep'],
                          capture_output=True, text=True, timeout=60, env=ros_env)
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1 and "'machine'" in lines[0], proc.stderr
    assert all(name in lines[0] for name in machine_names()), lines[0]


def _call(node, executor, srv_type, name, request):
    client = node.create_client(srv_type, name)
    assert client.wait_for_service(timeout_sec=30.0), f'{name} is not served'
    future = client.call_async(request)
    executor.spin_until_future_complete(future, timeout_sec=30.0)
    assert future.done(), f'{name} did not answer'
    node.destroy_client(client)
    return future.result()


def test_parameter_services_answer_and_refuse_changes(ros_env, children, tmp_path):
    import rclpy
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import (DescribeParameters, GetParameters, ListParameters,
                                    SetParameters)
    from rclpy.executors import SingleThreadedExecutor

    def start(name, module, *params):
        log = open(tmp_path / f'{name}.log', 'w')
        args = [PY, '-m', module, '--ros-args', '-r', '__ns:=/crane']
        for p in params:
            args += ['-p', p]
        p = subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT, env=ros_env,
                             start_new_session=True)
        children.append(p)
        return p
    # the plant runs its lockstep loop (no controller: the watchdog trips, time goes on);
    # controller and reference wait for their subscribers
    procs = {
        'plant': start('plant', 'hydro_plants.plant_node', 'duration:=0.0',
                       'min_state_subscribers:=0', 'lockstep_timeout:=0.01'),
        'controller': start('controller', 'hydro_controllers.controller_node', 'family:=pid',
                            'min_command_subscribers:=5'),
        'reference': start('reference', 'hydro_controllers.reference_node',
                           'min_subscribers:=5'),
    }
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    try:
        node = rclpy.create_node('param_probe', context=ctx)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        names = _call(node, ex, ListParameters, '/crane/plant/list_parameters',
                      ListParameters.Request()).result.names
        assert {'duration', 'machine', 'mode', 'control_rate', 'watchdog_periods'} <= set(names)
        got = _call(node, ex, GetParameters, '/crane/plant/get_parameters',
                    GetParameters.Request(names=['duration', 'machine'])).values
        assert got[0].type == ParameterType.PARAMETER_DOUBLE and got[0].double_value == 0.0
        assert got[1].string_value == 'forestry_crane'
        desc = _call(node, ex, DescribeParameters, '/crane/plant/describe_parameters',
                     DescribeParameters.Request(names=['duration'])).descriptors[0]
        assert 'wall-clock seconds in realtime' in desc.description
        change = Parameter(name='duration', value=ParameterValue(
            type=ParameterType.PARAMETER_DOUBLE, double_value=5.0))
        res = _call(node, ex, SetParameters, '/crane/plant/set_parameters',
                    SetParameters.Request(parameters=[change])).results[0]
        assert not res.successful and 'read at start-up' in res.reason
        got = _call(node, ex, GetParameters, '/crane/plant/get_parameters',
                    GetParameters.Request(names=['duration'])).values
        assert got[0].double_value == 0.0
        got = _call(node, ex, GetParameters, '/crane/controller/get_parameters',
                    GetParameters.Request(names=['family'])).values
        assert got[0].string_value == 'pid'
        got = _call(node, ex, GetParameters, '/crane/reference/get_parameters',
                    GetParameters.Request(names=['min_subscribers'])).values
        assert got[0].integer_value == 5
        node.destroy_node()
    finally:
        rclpy.shutdown(context=ctx)
    for name, p in procs.items():
        assert p.poll() is None, f'{name} exited early:\n' + (tmp_path / f'{name}.log').read_text()
        os.killpg(p.pid, signal.SIGINT)
    for name, p in procs.items():
        assert p.wait(timeout=30) == 0, (tmp_path / f'{name}.log').read_text()
        log = (tmp_path / f'{name}.log').read_text()
        assert 'Failed to publish log message' not in log, log
        assert 'Traceback' not in log, log


def test_parameter_services_can_be_switched_off(ros_env):
    """``parameter_services:=false`` (for benchmarks): the node serves no parameter services."""
    import rclpy
    from hydro_plants.plant_node import PlantNode
    for on in (True, False):
        rclpy.init(args=['plant', '--ros-args', '-r', '__ns:=/crane',
                         '-p', f'parameter_services:={str(on).lower()}'])
        try:
            node = PlantNode()
            names = {s.service_name for s in node.services}
            node.destroy_node()
        finally:
            rclpy.shutdown()
        assert ('/crane/plant/get_parameters' in names) == on, names
        assert '/crane/plant/get_type_description' in names
