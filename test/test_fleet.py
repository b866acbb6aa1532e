"""Several robots in one graph: namespaced, in lockstep under one /clock, no cross-talk."""

import json
from pathlib import Path

from diff_drive_tracking import cli
from diff_drive_tracking.bags import bag
from diff_drive_tracking.core.scenario import ScenarioError
from diff_drive_tracking.nodes.parameters import ParameterError
from diff_drive_tracking.nodes.simulator import Simulator
from diff_drive_tracking.studies.experiment import run_in_process, STEP_TOPICS
from diff_drive_tracking.studies.fleet import run_fleet
import pytest
from rclpy.parameter import Parameter

pytestmark = pytest.mark.ros
FLEET = ('paper_circle', 'paper_infinity', 'circle_undisturbed')


@pytest.fixture(scope='module')
def alone():
    """Each scenario's run through the nodes, alone in its graph."""
    return {name: run_in_process(name, log_level='warn') for name in FLEET}


@pytest.fixture(scope='module')
def fleet_bags(tmp_path_factory):
    directory = tmp_path_factory.mktemp('fleet')
    return directory, run_fleet(FLEET, bag_directory=directory)


def test_three_robots_at_once_each_run_as_it_runs_alone(alone):
    fleet = run_fleet(FLEET)
    assert fleet.namespaces == ['robot1', 'robot2', 'robot3']
    for name, run in zip(FLEET, fleet.runs):
        assert run.scenario.name == name
        # lockstep is deterministic: a robot among others gives its solo numbers to the bit
        assert run.metrics == alone[name].metrics, name
        assert run.steps == alone[name].steps
    rmse = [run.metrics.rmse_x for run in fleet.runs]
    assert len(set(rmse)) == 3, 'three different runs, not one heard three times'


def test_each_robot_has_its_own_bag_with_only_its_own_topics(fleet_bags, alone):
    directory, fleet = fleet_bags
    for namespace, name, run in zip(fleet.namespaces, FLEET, fleet.runs):
        assert run.bag == directory / namespace
        info = bag.bag_info(run.bag)
        topics = set(info.topics)
        assert all(t == '/clock' or t.startswith(f'/{namespace}/') for t in topics), topics
        steps = alone[name].steps
        for topic in STEP_TOPICS:
            full = topic if topic == '/clock' else f'/{namespace}{topic}'
            assert info.topics[full].count == steps, (namespace, full)
        assert run.metrics == alone[name].metrics
        assert info.custom_data['scenario'] == name


def test_ddt_fleet_prints_each_robot(fleet_bags, capsys):
    _, fleet = fleet_bags
    assert cli.main(['fleet', *FLEET[:2], '--json']) == 0
    rows = json.loads(capsys.readouterr().out)['robots']
    expected = [('robot1', FLEET[0]), ('robot2', FLEET[1])]
    assert [(r['robot'], r['scenario']) for r in rows] == expected
    assert rows[0]['rmse_x'] == fleet.runs[0].metrics.rmse_x


def test_a_fleet_needs_one_control_rate(tmp_path):
    fast = tmp_path / 'fast.yaml'
    shipped = Path(__file__).resolve().parents[1] / 'config' / 'scenarios' / 'paper_circle.yaml'
    fast.write_text(shipped.read_text().replace('control_rate: 50.0', 'control_rate: 100.0'))
    with pytest.raises(ScenarioError, match='one control rate'):
        run_fleet(['paper_circle', str(fast)])
    assert cli.main(['fleet', 'paper_circle', str(fast)]) == 2


@pytest.mark.parametrize('values, message', [
    ({'robots': ['a', 'a']}, 'names a robot twice'),
    ({'robots': ['a', 'b'], 'robot_scenarios': ['paper_circle']}, 'one scenario per robot'),
    ({'robot_scenarios': ['paper_circle']}, "needs 'robots'"),
    ({'robots': ['bad name']}, 'is no namespace'),
])
def test_the_simulator_refuses_a_fleet_it_cannot_host(ros_context, values, message):
    with pytest.raises(ParameterError, match=message):
        Simulator(context=ros_context, parameter_overrides=[
            Parameter(name, value=value) for name, value in values.items()])
