"""
The nodes' parameter schemas are the one source: what is derived from them agrees with them.

Derived: the parameter files in ``config/`` and the tables of the README and of
``docs/parameters.md`` (generated: :func:`stale` finds any that differ), the mapping of the
controller's parameters to the core's configuration both ways (:func:`settings_from`,
:func:`values_from`), and the scenario file's controller keys with their ranges. The
nodes' declarations are held to the schema in ``test_parameter_files.py`` (with ROS).
"""

from dataclasses import fields
from pathlib import Path
import shutil

from diff_drive_tracking.boundary.parameter_files import stale, write
from diff_drive_tracking.boundary.scenario_file import find_scenario, load_scenario
from diff_drive_tracking.core.estimation import EstimatorConfig
from diff_drive_tracking.core.laws import ControllerConfig, Gains, Law
from diff_drive_tracking.core.laws.kanayama import KanayamaParameters
from diff_drive_tracking.core.laws.pure_pursuit import PurePursuitParameters
from diff_drive_tracking.core.model import DiffDriveGeometry
from diff_drive_tracking.core.parameters import ParameterError, SCHEMAS, validated
from diff_drive_tracking.core.parameters.controller import (plan_limits, scenario_keys,
                                                            settings_from, specs,
                                                            values_from)
from diff_drive_tracking.core.scenario import scenario_from_dict, ScenarioError
from diff_drive_tracking.core.schema import specs_of
import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent
DEFAULTS = {spec.name: spec.default for spec in specs()}
# read by the node itself, not part of the core's configuration
NODE_ONLY = ('odometry_reliability', 'reference_source', 'goal_tolerance', 'path.blend_time',
             'visualization_rate', 'driven_path_length', 'diagnostics_period')


def test_the_parameter_files_and_tables_are_what_the_schemas_give():
    assert stale(ROOT) == [], 'run `ddt parameters --write` (and commit what it wrote)'


def test_a_hand_edit_of_a_parameter_file_is_found_and_undone(tmp_path):
    shutil.copytree(ROOT / 'config', tmp_path / 'config')
    (tmp_path / 'docs').mkdir()
    for document in ('README.md', 'docs/parameters.md'):
        shutil.copy(ROOT / document, tmp_path / document)
    path = tmp_path / 'config' / 'controller.yaml'
    path.write_text(path.read_text().replace('min_speed: 0.05', 'min_speed: 0.1'))
    assert stale(tmp_path) == [path]
    readme = tmp_path / 'README.md'
    readme.write_text(readme.read_text().replace('| `min_speed` | float | `0.05`',
                                                 '| `min_speed` | float | `0.1`'))
    assert stale(tmp_path) == [path, readme]
    assert write(tmp_path) == [path, readme] and stale(tmp_path) == []


def test_every_schema_row_is_a_parameter_of_its_file():
    for node, rows in SCHEMAS.items():
        text = (ROOT / 'config' / f'{node}.yaml').read_text()
        written = yaml.safe_load(text)[f'/**/{node}']['ros__parameters']
        given = set(written) | {spec.name for spec in rows if spec.default == ()}
        assert given == {spec.name for spec in rows}, node
        for spec in rows:
            if spec.name in written:
                validated(spec, written[spec.name])     # every shipped value is valid


CONFIGS = [
    ControllerConfig(),
    ControllerConfig(law=Law.FB, gains=Gains(9.0, 6.0, 2.0, 3.0), min_speed=0.2,
                     saturation='independent', direction='free', turn_gain=0.0,
                     integral_time=0.0, geometry=DiffDriveGeometry(0.05, 0.3, 20.0)),
    ControllerConfig(law=Law.KANAYAMA,
                     estimator=EstimatorConfig(pose_source='localization',
                                               speed_source='estimate', gate=5.0,
                                               max_dead_reckoning=0.4, slip_std=0.01),
                     parameters=KanayamaParameters(3.0, 20.0, 9.0)),
    ControllerConfig(law=Law.PURE_PURSUIT,
                     estimator=EstimatorConfig(latency_compensation=True,
                                               actuator_dead_time=0.05,
                                               actuator_time_constant=0.1,
                                               speed_source='commanded'),
                     parameters=PurePursuitParameters(0.8, 0.1)),
]


@pytest.mark.parametrize('config', CONFIGS)
def test_a_configuration_through_the_parameters_and_back_is_itself(config):
    assert settings_from({**DEFAULTS, **values_from(config)}).law == config


def test_every_shipped_scenario_runs_in_the_node_as_offline():
    for path in sorted((ROOT / 'config' / 'scenarios').glob('*.yaml')):
        config = load_scenario(str(path)).controller
        assert settings_from({**DEFAULTS, **values_from(config)}).law == config, path.name


def another_value(spec):
    """Return a valid value of ``spec`` other than its default."""
    if spec.choices:
        return next(choice for choice in spec.choices if choice != spec.default)
    if isinstance(spec.default, bool):
        return not spec.default
    if isinstance(spec.default, str):
        return spec.default + '_other'
    if isinstance(spec.default, int):
        return spec.default + 1
    value = spec.default * 1.5 if spec.default else 0.5
    return value if spec.maximum is None else min(value, spec.maximum)


def settings_for(values):
    """Return what the node makes of ``values``: its settings and its plan limits."""
    return settings_from(values), plan_limits(values)


GAIN_SOURCE = {'natural_frequency': 'poles', 'damping': 'poles', 'k': 'gains', 'lqr': 'lqr'}


@pytest.mark.parametrize('spec', [spec for spec in specs() if spec.name not in NODE_ONLY],
                         ids=lambda spec: spec.name)
def test_every_controller_parameter_reaches_the_configuration(spec):
    base = dict(DEFAULTS)
    for prefix, source in GAIN_SOURCE.items():
        if spec.name.startswith(prefix) and spec.name[len(prefix):][:1] in '_1234':
            base['gain_source'] = source     # the gains this parameter gives
    if spec.name == 'estimator.max_dead_reckoning' or spec.name == 'estimator.gate':
        base['pose_source'] = 'localization'
    if spec.name == 'rpp.allow_reversing':
        base['rpp.use_rotate_to_heading'] = False   # both cannot be on (Nav2's rule)
    if spec.name.split('.')[0] in Law:
        base['law'] = spec.name.split('.')[0]     # a law's own parameter acts on that law
    changed = {**base, spec.name: another_value(spec)}
    assert settings_for(changed) != settings_for(base)


def controller_keys():
    """Return the keys a scenario's controller section takes besides the gains' maps."""
    given = {'law', 'gains', 'estimator', 'geometry', 'parameters'}
    return ({f.name for f in fields(ControllerConfig)} - given) | \
        {spec.name for spec in specs_of(EstimatorConfig)}


def test_every_scenario_controller_key_is_the_node_parameter_of_its_name():
    keys = scenario_keys()
    assert set(keys) == controller_keys()
    assert all(spec.name == key for key, spec in keys.items())
    assert 'estimator.scale_drift' in keys and 'scale_drift' not in keys


def with_controller(**keys):
    """Return the paper's circle as a document with these controller keys added."""
    document = yaml.safe_load(find_scenario('paper_circle').read_text())
    document['controller'] = {**document.get('controller', {}), **keys}
    return document


@pytest.mark.parametrize('keys', [
    {'estimator.scale_drift': 0.05, 'estimator.gate': 4.0},
    {'estimator': {'scale_drift': 0.05, 'gate': 4.0}},
])
def test_a_scenario_gives_the_filter_by_its_node_names(keys):
    estimator = scenario_from_dict(with_controller(**keys), source='test').controller.estimator
    assert (estimator.scale_drift, estimator.gate) == (0.05, 4.0)


def test_a_filter_key_by_its_old_flat_name_is_refused_with_the_node_name():
    with pytest.raises(ScenarioError, match='controller.scale_drift is a name of before; '
                                            "did you mean 'estimator.scale_drift'"):
        scenario_from_dict(with_controller(scale_drift=0.05), source='test')
    with pytest.raises(ScenarioError, match=r'controller.estimator.gate must be >= 1, got 0.5'):
        scenario_from_dict(with_controller(**{'estimator.gate': 0.5}), source='test')
    with pytest.raises(ScenarioError, match='controller.estimator.bogus is not a known key'):
        scenario_from_dict(with_controller(estimator={'bogus': 1.0}), source='test')


@pytest.mark.parametrize('key, value, said', [
    ('max_linear_speed', 25.0, 'controller.max_linear_speed must be <= 20'),
    ('pure_pursuit.lookahead_time', 0.0,
     'controller.pure_pursuit.lookahead_time must be > 0'),
    ('actuator_dead_time', 1.5, 'controller.actuator_dead_time must be <= 1'),
])
def test_a_scenario_value_the_node_would_refuse_is_refused_where_it_stands(key, value, said):
    document = yaml.safe_load(find_scenario('paper_circle').read_text())
    law = key.split('.')[0] if '.' in key else 'ff_fb'
    document['controller'] = {**document.get('controller', {}), 'law': law, key: value}
    with pytest.raises(ScenarioError, match=f'{said}, got {value}'):
        scenario_from_dict(document, source='test')


def test_validation_is_the_schema_s_and_refuses_by_name():
    spec = next(spec for spec in specs() if spec.name == 'max_linear_speed')
    assert validated(spec, 3) == 3.0 and type(validated(spec, 3)) is float
    with pytest.raises(ParameterError, match="'max_linear_speed' must be > 0, got 0.0"):
        validated(spec, 0.0)
    assert spec.constraints == 'range (0, 20]' and spec.unit == 'm/s'
