"""
Each default and range is stated once: the nodes' rows and the core's dataclasses agree.

The controller's rows of its configuration (:class:`ControllerConfig`,
:class:`EstimatorConfig`) and every law's own parameters are made from the dataclasses'
fields (:func:`core.schema.parameter`), the node's defaults being the real-base ones of
``core.defaults``; the trajectory publisher's rows are made from the trajectory types. The
simulator's rows describe the core's robot dataclasses, which a scenario file fills too:
their defaults must be the same, and every value the node takes the core must take.
"""

from dataclasses import fields, MISSING, replace
import math

from diff_drive_tracking.core.defaults import REAL_BASE, REAL_BASE_POLES
from diff_drive_tracking.core.disturbance import OdometryNoise
from diff_drive_tracking.core.estimation import EstimatorConfig
from diff_drive_tracking.core.laws import ControllerConfig, Gains, registry
from diff_drive_tracking.core.model import DiffDriveGeometry
from diff_drive_tracking.core.parameters import SCHEMAS
from diff_drive_tracking.core.parameters.controller import specs
from diff_drive_tracking.core.plant import Actuators
from diff_drive_tracking.core.schema import ParameterError, specs_of
from diff_drive_tracking.core.sensors import Localization, OdometrySource
from diff_drive_tracking.core.trajectories import TRAJECTORY_TYPES
import pytest

CONTROLLER = {spec.name: spec for spec in specs()}
SIMULATOR = {spec.name: spec for spec in SCHEMAS['simulator']}
# the fields of ControllerConfig that are no one parameter (the gains come from poles,
# gains or LQR weights; the geometry and estimator are dataclasses of their own)
STRUCTURED = {'law', 'gains', 'geometry', 'estimator', 'parameters'}
CONFIGURATIONS = (ControllerConfig, EstimatorConfig)


def field_rows():
    """Return (dataclass, row) of every parameter field of the controller's configuration."""
    return [(cls, spec) for cls in CONFIGURATIONS for spec in specs_of(cls)]


def test_every_scalar_field_of_the_configuration_is_a_parameter_field():
    plain = {f.name for f in fields(ControllerConfig) if 'spec' not in f.metadata}
    assert plain == STRUCTURED
    assert all('spec' in f.metadata for f in fields(EstimatorConfig))


@pytest.mark.parametrize('cls, row', field_rows(), ids=lambda x: getattr(x, 'name', ''))
def test_the_node_row_of_a_field_is_the_field_with_the_real_base_default(cls, row):
    node = CONTROLLER[row.name]
    assert node == replace(row, default=REAL_BASE.get(row.name, row.default))


def test_the_real_base_defaults_are_fields_of_the_configuration():
    names = {row.name for _, row in field_rows()}
    assert set(REAL_BASE) <= names


def beyond(row):
    """Return values just outside the row's range (none for an unbounded side)."""
    values = []
    if row.maximum is not None:
        values.append(math.nextafter(row.maximum, math.inf))
    if row.minimum is not None:
        values.append(row.minimum if row.exclusive_minimum else
                      math.nextafter(row.minimum, -math.inf))
    return values


@pytest.mark.parametrize('cls, row', [(c, r) for c, r in field_rows()
                                      if isinstance(r.default, float)],
                         ids=lambda x: getattr(x, 'name', ''))
def test_the_dataclass_takes_the_node_range_and_refuses_beyond_it(cls, row):
    name = row.name.rsplit('.', 1)[-1]
    for value in (row.maximum, None if row.exclusive_minimum else row.minimum):
        if value is not None:
            assert getattr(cls(**{name: value}), name) == value
    for value in beyond(row) + [math.nan]:
        with pytest.raises(ParameterError, match=f"parameter '{row.name}'"):
            cls(**{name: value})


def test_the_node_default_gains_poles_and_geometry_are_the_core_ones():
    defaults = {name: spec.default for name, spec in CONTROLLER.items()}
    node_gains = Gains(*(defaults[k] for k in ('k1', 'k2', 'k3', 'k4')))
    assert node_gains == ControllerConfig().gains
    assert {name: defaults[name] for name in REAL_BASE_POLES} == REAL_BASE_POLES
    geometry = DiffDriveGeometry()
    assert (defaults['wheel_radius'], defaults['track_width']) == \
        (geometry.wheel_radius, geometry.track_width)
    assert defaults['max_wheel_speed'] == 0.0 and geometry.max_wheel_speed == math.inf


def test_every_row_is_stated_once_and_every_law_parameter_is_one_of_them():
    names = [spec.name for spec in specs()]
    assert len(names) == len(set(names))      # no row twice (a hand-written copy of a field)
    for plugin in (p for p in registry.plugins() if p.parameters):
        rows = specs_of(plugin.parameters, plugin.name)
        assert [r.name for r in rows] == [f'{plugin.name}.{f.name}'
                                          for f in fields(plugin.parameters)]
        assert all(CONTROLLER[row.name] == row for row in rows)


def test_the_trajectory_publisher_rows_are_the_trajectory_types_fields():
    # a field that several types have (period) is one parameter, with the first one's default
    rows = {spec.name: spec for spec in SCHEMAS['trajectory_publisher']}
    first = {}
    for kind, cls in TRAJECTORY_TYPES.items():
        for f in fields(cls):
            if kind != 'waypoints' and f.default is not MISSING:
                first.setdefault(f'trajectory.{f.name}', f.default)
    assert {name: rows[name].default for name in first} == first


# the simulator's rows and the core field each describes (0 for none where the core says
# inf); the physics rows are made from core.physics' settings already
SIMULATOR_TWINS = {
    'wheel_radius': (DiffDriveGeometry, 'wheel_radius'),
    'track_width': (DiffDriveGeometry, 'track_width'),
    'position_noise_std': (OdometryNoise, 'position_std'),
    'heading_noise_std': (OdometryNoise, 'heading_std'),
    'actuator_time_constant': (Actuators, 'time_constant'),
    'actuator_dead_time': (Actuators, 'dead_time'),
    'max_wheel_acceleration': (Actuators, 'max_wheel_acceleration'),
    'odometry_pose': (OdometrySource, 'pose'),
    'odometry_twist': (OdometrySource, 'twist'),
    'encoder_resolution': (OdometrySource, 'encoder_resolution'),
    'odometry_latency': (OdometrySource, 'latency'),
    'clock_offset': (OdometrySource, 'clock_offset'),
    'localization_rate': (Localization, 'rate'),
    'localization_latency': (Localization, 'latency'),
    'localization_position_std': (Localization, 'position_std'),
    'localization_heading_std': (Localization, 'heading_std'),
}


def core_default(cls, name):
    """Return the default of a core field as the node would state it (inf: 0, none)."""
    default = next(f.default for f in fields(cls) if f.name == name)
    return 0.0 if default == math.inf else default


@pytest.mark.parametrize('parameter', sorted(SIMULATOR_TWINS))
def test_a_simulator_row_has_the_default_of_its_core_field_and_the_core_takes_its_range(
        parameter):
    cls, name = SIMULATOR_TWINS[parameter]
    spec = SIMULATOR[parameter]
    assert spec.default == core_default(cls, name)
    for value in (spec.minimum, spec.maximum, *spec.choices):
        if value is None or (value == spec.minimum and spec.exclusive_minimum):
            continue
        if value == 0.0 and core_default(cls, name) != next(
                f.default for f in fields(cls) if f.name == name):
            continue    # 0 is the node's word for the core's inf
        assert getattr(cls(**{name: value}), name) == value
