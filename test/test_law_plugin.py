"""
A law that exists only in this file runs in ddt benchmark and in the controller node.

It is the linearized unicycle law of C. Samson, "Time-varying feedback stabilization of
car-like wheeled mobile robots" (IJRR 12(1), 1993), in the robot frame: v = v_r cos e_th +
k_along e_x, omega = omega_r + k_lateral v_r e_y + k_heading e_th. Nothing of the package
names it: its module is this file, its parameters are ``samson.*`` because its plugin says
so, and the registry does the rest (the law parameter's choices, the declarations, the
scenario keys, the benchmark's entry, ddt tune's space).
"""

from dataclasses import dataclass
import json
import math
from typing import Tuple

from diff_drive_tracking.boundary.scenario_file import load_scenario
from diff_drive_tracking.cli import main
from diff_drive_tracking.core.laws import ControllerConfig, Law, make_law, MeasuredState
from diff_drive_tracking.core.laws import registry
from diff_drive_tracking.core.laws.kanayama import robot_frame_error, TwistLaw
from diff_drive_tracking.core.schema import check_fields, parameter
from diff_drive_tracking.core.simulation import simulate
from diff_drive_tracking.core.trajectories import ReferenceSample
from diff_drive_tracking.nodes.controller import Controller
from node_harness import Harness
import pytest
from rclpy.parameter import Parameter
from shortened import short_scenario
from test_nodes import feed, last_command, sim_time

pytestmark = pytest.mark.ros


@dataclass(frozen=True)
class SamsonParameters:
    """The law's three gains."""

    k_along: float = parameter(3.0, 'Gain on the along-track error [1/s].', 0.0, 100.0,
                               exclusive_minimum=True, unit='1/s')
    k_lateral: float = parameter(20.0, 'Gain on the cross-track error [1/m^2].', 0.0, 1e4,
                                 exclusive_minimum=True, unit='1/m^2')
    k_heading: float = parameter(6.0, 'Gain on the heading error [1/s].', 0.0, 100.0,
                                 exclusive_minimum=True, unit='1/s')

    def __post_init__(self):
        check_fields(self, 'samson')


@dataclass(frozen=True)
class Samson(TwistLaw):
    """The linearized law, through the shared limits (:class:`TwistLaw`)."""

    config: ControllerConfig

    def twist(self, measured: MeasuredState, reference: ReferenceSample) -> Tuple[float, float]:
        """Return (v, omega) of the law before the limits."""
        e_x, e_y, e_th = robot_frame_error(*measured.pose, reference)
        k, v_r = self.config.parameters, float(reference.speed)
        return (v_r * math.cos(e_th) + k.k_along * e_x,
                float(reference.angular_rate) + k.k_lateral * v_r * e_y + k.k_heading * e_th)


PLUGIN = registry.LawPlugin(
    'samson', 'Samson', 'the linearized unicycle law (a test law)', Samson, SamsonParameters,
    tuned=('k_along', 'k_lateral', 'k_heading'),
    space=registry.TuningSpace(
        'samson', registry.geometric(0.5, 10.0, 3), registry.geometric(5.0, 100.0, 3),
        lambda a, b: (a, b, 2.0 * math.sqrt(b)), ((0,), (1,), (2,)),
        (('k_along', 0.5, 10.0), ('k_lateral', 5.0, 100.0), ('k_heading', 1.0, 20.0)),
        lambda *point: point))


@pytest.fixture
def samson():
    with registry.registered(PLUGIN) as plugin:
        yield plugin
    assert 'samson' not in Law


def test_registered_it_is_a_law_with_its_own_parameters(samson):
    config = ControllerConfig(law='samson')
    assert config.law is Law('samson') and config.parameters == SamsonParameters()
    assert isinstance(make_law(config), Samson)
    with pytest.raises(ValueError, match="'samson.k_lateral' must be > 0"):
        config.with_parameters(k_lateral=0.0)
    run = simulate(load_scenario('circle_undisturbed').with_law('samson'))
    assert run.metrics.rmse_position < 0.01


def test_it_runs_in_ddt_benchmark_offline_and_through_the_nodes(samson, capsys, tmp_path):
    short = short_scenario(tmp_path, 'paper_circle', 6.0)
    suite = tmp_path / 'suite.yaml'
    suite.write_text('training: a test\n'
                     'laws:\n  samson: {samson.k_along: 2.0, samson.k_lateral: 30.0, '
                     'samson.k_heading: 8.0}\n'
                     f'suites:\n  one: [{short}]\n')
    rows = {}
    for how in ((), ('--nodes',)):
        assert main(['benchmark', '--file', str(suite), '--suite', 'one', '--json', *how]) == 0
        (rows[how],) = json.loads(capsys.readouterr().out)
    offline, nodes = rows[()], rows[('--nodes',)]
    assert offline['law'] == nodes['law'] == 'samson'
    assert 0.0 < offline['rmse_x'] < 0.05 and 0.0 < offline['rmse_y'] < 0.05
    # through the nodes in lockstep: the same run
    for key in ('rmse_x', 'rmse_y'):
        assert nodes[key] == pytest.approx(offline[key], abs=1e-6)


def test_the_node_declares_its_parameters_and_runs_it(samson, ros_context):
    harness = Harness(ros_context)
    controller = harness.add(Controller(context=ros_context, parameter_overrides=sim_time(
        law='samson', **{'samson.k_along': 4})))
    try:
        described = controller.describe_parameter('samson.k_lateral')
        assert [(r.from_value, r.to_value) for r in described.floating_point_range] == \
            [(0.0, 1e4)]
        assert controller.tracker.config.parameters == SamsonParameters(k_along=4.0)
        harness.wait_matched(harness.odom_pub)
        harness.wait_matched(harness.ref_accel_pub)
        harness.wait_publishers('cmd_vel', 'tracking_error')
        harness.announce(controller)
        feed(harness, controller, 1.0)
        harness.tick(1.0, controller.get_clock())
        assert last_command(harness).v > 0.1       # on the reference: its speed, 0.31 m/s
        changed = controller.set_parameters([Parameter('samson.k_lateral', value=50.0)])
        assert changed[0].successful
        assert controller.tracker.config.parameters.k_lateral == 50.0
    finally:
        controller.destroy_node()
        harness.destroy_node()


def test_the_old_names_of_a_law_parameter_are_refused_with_the_new_one(ros_context):
    from diff_drive_tracking.nodes.parameters import ParameterError
    with pytest.raises(ParameterError, match="'kanayama_kx' is not a parameter of node "
                                             "'controller'; did you mean 'kanayama.kx'"):
        Controller(context=ros_context, parameter_overrides=[Parameter('kanayama_kx',
                                                                       value=3.0)])


def test_an_installed_package_adds_its_law_through_the_entry_point_group(monkeypatch):
    class Entry:
        """An entry point of group diff_drive_tracking.laws, as importlib gives it."""

        def load(self):
            return PLUGIN

    offered = []
    monkeypatch.setattr(registry.metadata, 'entry_points',
                        lambda group: offered.append(group) or [Entry()])
    assert 'samson' not in Law
    try:
        registry.load_entry_points()
        assert offered == [registry.ENTRY_POINTS] and registry.plugin('samson') is PLUGIN
    finally:
        registry.unregister('samson')
    assert 'samson' not in Law
