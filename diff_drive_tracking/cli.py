"""
ddt: run diff_drive_tracking experiments from the command line.

  ddt simulate SCENARIO [--law ff|fb|ff_fb] [--json]   one offline run and its metrics
  ddt table [--json]                                   the paper's Table 1, offline
  ddt calibrate SCENARIO [--top N]                     FF-only disturbance calibration
  ddt nodes SCENARIO [--law L] [--real-time] [--json]  the same run through the ROS nodes

A SCENARIO is a YAML file or the name of one in config/scenarios (e.g. paper_circle).
All distances are in metres, angles in radians, times in seconds.
"""

import argparse
import json
import sys
from typing import List, Optional

from .calibration import calibrate, GRID
from .core.control import Law
from .core.scenario import ScenarioError
from .core.simulation import simulate
from .scenario_file import load_scenario
from .table import format_table, PAPER_SCENARIOS, PAPER_TABLE_1

LAWS = [law.value for law in Law]


def run_simulate(scenario_name: str, *, law: Optional[str], as_json: bool) -> str:
    """Run one scenario offline; return the report text."""
    scenario = load_scenario(scenario_name)
    if law is not None:
        scenario = scenario.with_law(Law(law))
    result = simulate(scenario)
    if as_json:
        return json.dumps({'scenario': scenario.name, 'law': result.law.value,
                           **result.metrics.as_dict()})
    m = result.metrics
    return '\n'.join([
        f'scenario {scenario.name}, law {result.law.value}, '
        f'{m.samples} samples over {m.t_start:.2f}..{m.t_end:.2f} s',
        f'  rmse x / y        {m.rmse_x:.4f} / {m.rmse_y:.4f} m   (eq. 17)',
        f'  rmse position     {m.rmse_position:.4f} m,  max {m.max_position_error:.4f} m',
        f'  rmse along/cross  {m.rmse_along_track:.4f} / {m.rmse_cross_track:.4f} m',
        f'  rmse heading      {m.rmse_heading:.4f} rad',
    ])


def run_table(*, as_json: bool) -> str:
    """Run FF, FB and FF+FB on both paper scenarios offline; return Table 1."""
    results = {}
    for name in PAPER_SCENARIOS:
        scenario = load_scenario(name)
        for law in Law:
            results[(name, law)] = simulate(scenario.with_law(law)).metrics
    if as_json:
        rows = [{'scenario': name, 'law': law.value, **metrics.as_dict()}
                for (name, law), metrics in results.items()]
        return json.dumps(rows, indent=2)
    return format_table(results)


def run_calibrate(scenario_name: str, *, top: int) -> str:
    """Search disturbance magnitudes so FF matches the paper's FF row; return the best."""
    scenario = load_scenario(scenario_name)
    target = PAPER_TABLE_1.get((scenario.name, Law.FF))
    if target is None:
        msg = (f'scenario {scenario.name!r}: calibration needs a paper scenario '
               f'({", ".join(PAPER_SCENARIOS)})')
        raise ScenarioError(msg)
    lines = [f'{scenario.name}: FF target x {target[0]:.4f} m, y {target[1]:.4f} m',
             f'{"deviation":>10}  ' + '  '.join(GRID) + '  rmse_x  rmse_y']
    for candidate in calibrate(scenario, target)[:top]:
        values = '  '.join(f'{v:>{len(k)}g}' for k, v in zip(GRID, candidate.magnitudes))
        lines.append(f'{candidate.deviation:>10.3f}  {values}  '
                     f'{candidate.rmse[0]:.4f}  {candidate.rmse[1]:.4f}')
    return '\n'.join(lines)


def run_nodes(scenario_name: str, *, law: Optional[str], real_time: bool,
              as_json: bool) -> str:
    """Run a scenario through the three nodes in this process; compare with offline."""
    import tempfile
    from .experiment import run_in_process
    from .scenario_file import write_from_rest
    with tempfile.TemporaryDirectory() as directory:
        path = write_from_rest(scenario_name, directory) if real_time else scenario_name
        scenario = load_scenario(path)
        chosen = Law(law) if law is not None else scenario.controller.law
        node = run_in_process(path, law=chosen, lockstep=not real_time,
                              timeout=10.0 * scenario.duration + 60.0)
        offline = simulate(scenario.with_law(chosen)).metrics
    mode = 'real time' if real_time else 'lockstep'
    if as_json:
        return json.dumps({'scenario': scenario.name, 'law': chosen.value, 'mode': mode,
                           'wall_time': node.wall_time, 'nodes': node.metrics.as_dict(),
                           'offline': offline.as_dict()})
    lines = [f'scenario {scenario.name}, law {chosen.value}, {mode}'
             + (' (robot starting from rest)' if real_time else '') + ':',
             f'  {scenario.duration:g} s of robot time in {node.wall_time:.1f} s wall '
             f'({scenario.duration / node.wall_time:.1f}x real time), '
             f'{node.metrics.samples} samples',
             f'{"":>16}{"nodes":>10}{"offline":>10}{"difference":>12}']
    for axis in ('rmse_x', 'rmse_y'):
        ours, theirs = getattr(node.metrics, axis), getattr(offline, axis)
        lines.append(f'  {axis + " [m]":<14}{ours:>10.5f}{theirs:>10.5f}'
                     f'{100.0 * (ours / theirs - 1.0):>+11.1f}%')
    return '\n'.join(lines)


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``ddt``."""
    parser = argparse.ArgumentParser(prog='ddt', description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    commands = parser.add_subparsers(dest='command', required=True)
    sim = commands.add_parser('simulate', help='run one scenario offline and print metrics [m]')
    sim.add_argument('scenario', help='scenario YAML file, or a name in config/scenarios')
    sim.add_argument('--law', choices=LAWS,
                     help="override the scenario's law: ff, fb or ff_fb (eq. 12)")
    sim.add_argument('--json', action='store_true',
                     help='print one JSON object (rmse_x, rmse_y, ... in metres, radians)')
    table = commands.add_parser('table', help="print the paper's Table 1 beside ours [m]")
    table.add_argument('--json', action='store_true', help='print the rows as JSON')
    cal = commands.add_parser('calibrate', help='grid-search disturbance magnitudes so that '
                              'FF matches the paper (takes about 1.5 min)')
    cal.add_argument('scenario', help='paper_circle or paper_infinity (or a file of that name)')
    cal.add_argument('--top', type=int, default=5, help='how many candidates to print')
    nodes = commands.add_parser('nodes', help='run a scenario through the trajectory '
                                'publisher, controller and simulator nodes (one process) '
                                'and compare with the offline run [m]')
    nodes.add_argument('scenario', help='scenario YAML file, or a name in config/scenarios')
    nodes.add_argument('--law', choices=LAWS, help="override the scenario's law")
    nodes.add_argument('--real-time', action='store_true',
                       help='run on the wall clock at the scenario rates (robot from rest) '
                            'instead of lockstep')
    nodes.add_argument('--json', action='store_true', help='print one JSON object')
    return parser


def main(argv: Optional[List[str]] = None) -> int:
    """Run the ``ddt`` command line; return the exit status."""
    args = build_parser().parse_args(argv)
    try:
        if args.command == 'simulate':
            text = run_simulate(args.scenario, law=args.law, as_json=args.json)
        elif args.command == 'nodes':
            text = run_nodes(args.scenario, law=args.law, real_time=args.real_time,
                             as_json=args.json)
        elif args.command == 'calibrate':
            text = run_calibrate(args.scenario, top=args.top)
        else:
            text = run_table(as_json=args.json)
    except ScenarioError as error:
        print(f'ddt: error: {error}', file=sys.stderr)
        return 2
    print(text.rstrip('\n'))
    return 0


if __name__ == '__main__':
    sys.exit(main())
