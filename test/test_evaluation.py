"""
A run measured by the tool roboticists use: evo's APE against eq. (17).

A lockstep run of each engine (the paper's circle, pushed at 5 s; the Burger on MuJoCo) is
recorded; evo (pinned, a test dependency) reads the bag with its own reader (``evo_ape bag2``, on
rosbags) and the TUM files ``ddt analyze --tum`` writes (``evo_ape tum``), without
alignment. Its translation RMSE is the position RMSE of ``ddt analyze``,
sqrt(rmse_x^2 + rmse_y^2), to 1 %.

Where the two could differ: evo pairs the reference and the driven poses by stamp (the
nearest within 10 ms), while the analysis takes the reference at each driven stamp,
shifted along its derivatives when no sample has that stamp. In lockstep every ground
truth stamp has a reference sample, so they pair alike; evo also counts every paired pose,
while eq. (17) counts those inside the reference's span, the same poses here. Measured
over these 8 s: through the bag the same to 2e-16 (relative), through the TUM files to
1.2e-8 (their nine decimals). evo runs in a subprocess with its own HOME (it writes its
settings file there).
"""

import json
import math
import os
from pathlib import Path
import re
import subprocess
import sys
import zipfile

from diff_drive_tracking.bags.analysis import analyze_bag
from diff_drive_tracking.cli import main
from diff_drive_tracking.studies.harness import run_in_process
import numpy as np
import pytest
from shortened import short_scenario

pytestmark = pytest.mark.ros
AGREE = 0.01          # evo's APE RMSE against eq. (17)'s position RMSE, relative


def evo_ape(home: Path, *arguments: str) -> float:
    """Return evo_ape's translation RMSE [m] (no alignment), as it saved it."""
    tool = Path(sys.executable).parent / 'evo_ape'
    results = home / f'ape_{len(list(home.glob("ape_*.zip")))}.zip'
    done = subprocess.run([str(tool), *arguments, '--save_results', str(results)],
                          capture_output=True, text=True, timeout=120,
                          env={**os.environ, 'HOME': str(home)})
    assert done.returncode == 0, done.stderr
    assert re.search(r'^\s*rmse\s', done.stdout, re.MULTILINE), done.stdout
    with zipfile.ZipFile(results) as saved:
        return float(json.loads(saved.read('stats.json'))['rmse'])


@pytest.mark.parametrize('name', ['paper_circle', 'burger_circle'])
def test_evo_ape_is_the_position_rmse_of_eq_17(name, tmp_path, capsys):
    bag = tmp_path / 'run'
    run_in_process(short_scenario(tmp_path, name, 8.0), bag_path=bag, timeout=240.0)
    metrics = analyze_bag(bag).metrics
    ours = math.hypot(metrics.rmse_x, metrics.rmse_y)
    assert ours > 1e-4          # a run that tracked, not an empty one
    through_bag = evo_ape(tmp_path, 'bag2', str(bag), '/reference/odom', '/ground_truth')
    assert main(['analyze', str(bag), '--tum', str(tmp_path / 'tum')]) == 0
    said = capsys.readouterr().out
    assert 'TUM (ground_truth)' in said
    through_tum = evo_ape(tmp_path, 'tum', str(tmp_path / 'tum' / 'run_reference.tum'),
                          str(tmp_path / 'tum' / 'run_actual.tum'))
    for theirs in (through_bag, through_tum):
        assert theirs == pytest.approx(ours, rel=AGREE)


def test_a_physics_run_draws_its_wheels_torques_and_slip_and_a_kinematic_one_does_not(
        tmp_path, capsys):
    for name in ('paper_circle', 'burger_circle'):
        run_in_process(short_scenario(tmp_path, name, 4.0), bag_path=tmp_path / name,
                       timeout=240.0)
    assert main(['analyze', str(tmp_path / 'paper_circle'), str(tmp_path / 'burger_circle'),
                 '--plots', str(tmp_path / 'figures')]) == 0
    capsys.readouterr()
    drawn = {path.name for path in (tmp_path / 'figures').iterdir()}
    assert 'burger_circle_wheels.png' in drawn and 'paper_circle_wheels.png' not in drawn
    run = analyze_bag(tmp_path / 'burger_circle')
    t, torques, rolled, ground = run.record.wheels_over_time(run.geometry)
    assert len(t) == run.metrics.samples and run.torque_limit == 1.5
    # the servos worked within their limit, and pushed forward as the base sped up
    assert np.all(np.abs(torques) <= run.torque_limit + 1e-9)
    assert np.all(torques[t < 0.5].max(axis=0) > 0.0)
    # once under way, the tyres roll as the ground moves: a wheel's rate times its radius
    # is the ground speed at it to within a millimetre per second (measured: 0.02)
    moving = t > 1.0
    assert np.all(np.abs(rolled[moving] - ground[moving]) < 1e-3)
    assert np.all(rolled[moving] > 0.05)
