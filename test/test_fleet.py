"""Several robots in one graph: namespaced, in lockstep under one /clock, no cross-talk."""

import json
from pathlib import Path

from diff_drive_tracking import cli
from diff_drive_tracking.bags import bag
from diff_drive_tracking.core.scenario import ScenarioError
from diff_drive_tracking.nodes.parameters import ParameterError
from diff_drive_tracking.nodes.simulator import Simulator
from diff_drive_tracking.studies.experiment import STEP_TOPICS
from diff_drive_tracking.studies.fleet import run_fleet
from diff_drive_tracking.studies.harness import run_in_process
import pytest
from rclpy.parameter import Parameter
from shortened import short_scenario

pytestmark = pytest.mark.ros
FLEET = ('paper_circle', 'paper_infinity', 'circle_undisturbed')
SECONDS = 6.0   # [s] each robot's run: lockstep agrees (or not) from the first step


@pytest.fixture(scope='module')
def short_fleet(tmp_path_factory):
    """Return the fleet's scenarios cut to SECONDS, as files."""
    directory = tmp_path_factory.mktemp('scenarios')
    return [short_scenario(directory, name, SECONDS) for name in FLEET]


@pytest.fixture(scope='module')
def alone(short_fleet):
    """Each scenario's run through the nodes, alone in its graph."""
    return {name: run_in_process(path, log_level='warn')
            for name, path in zip(FLEET, short_fleet)}


@pytest.fixture(scope='module')
def fleet_bags(tmp_path_factory, short_fleet):
    directory = tmp_path_factory.mktemp('fleet')
    return directory, run_fleet(short_fleet, bag_directory=directory)


def test_three_robots_at_once_each_run_as_it_runs_alone_and_record_only_their_own(
        fleet_bags, alone):
    directory, fleet = fleet_bags
    assert fleet.namespaces == ['robot1', 'robot2', 'robot3']
    for namespace, name, run in zip(fleet.namespaces, FLEET, fleet.runs):
        assert run.scenario.name == name
        # lockstep is deterministic: a robot among others gives its solo numbers to the bit
        assert run.metrics == alone[name].metrics, name
        assert run.steps == alone[name].steps == int(SECONDS * run.scenario.control_rate) + 1
        assert run.bag == directory / namespace
        info = bag.bag_info(run.bag)
        topics = set(info.topics)
        assert all(t == '/clock' or t.startswith(f'/{namespace}/') for t in topics), topics
        for topic in STEP_TOPICS:
            full = topic if topic == '/clock' else f'/{namespace}{topic}'
            assert info.topics[full].count == run.steps, (namespace, full)
        assert info.custom_data['scenario'] == name
    rmse = [run.metrics.rmse_x for run in fleet.runs]
    assert len(set(rmse)) == 3, 'three different runs, not one heard three times'


def test_ddt_fleet_prints_each_robot(alone, short_fleet, capsys):
    assert cli.main(['fleet', *map(str, short_fleet[:2]), '--json']) == 0
    rows = json.loads(capsys.readouterr().out)['robots']
    expected = [('robot1', FLEET[0]), ('robot2', FLEET[1])]
    assert [(r['robot'], r['scenario']) for r in rows] == expected
    assert [r['rmse_x'] for r in rows] == [alone[name].metrics.rmse_x for name in FLEET[:2]]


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
