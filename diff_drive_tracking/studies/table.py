"""
The paper's Table 1 and its side-by-side rendering with our figures.

Table 1 of the paper lists the RMSE of eq. (17) on x and y for the controllers FF, FB and
FF+FB on the circular and the infinity trajectory. ``PAPER_TABLE_1`` holds those values;
:func:`format_table` prints ours beside them.
"""

from typing import Dict, Mapping, Tuple

from ..core.laws import Law, LAW_LABELS
from ..core.metrics import TrackingMetrics

# (scenario name, law) -> (x-axis RMSE [m], y-axis RMSE [m]), from the paper's Table 1
PAPER_TABLE_1: Dict[Tuple[str, Law], Tuple[float, float]] = {
    ('paper_circle', Law.FF): (0.0350, 0.0691),
    ('paper_circle', Law.FB): (0.0138, 0.0132),
    ('paper_circle', Law.FF_FB): (0.0088, 0.0096),
    ('paper_infinity', Law.FF): (0.0281, 0.0789),
    ('paper_infinity', Law.FB): (0.0117, 0.0215),
    ('paper_infinity', Law.FF_FB): (0.0097, 0.0090),
}

PAPER_SCENARIOS = ('paper_circle', 'paper_infinity')


def format_table(results: Mapping[Tuple[str, Law], TrackingMetrics]) -> str:
    """
    Render Table 1 with our RMSE beside the paper's, one row per (scenario, law).

    :param results: metrics per (scenario name, law)
    :return: the table as text, ending in a newline
    """
    lines = [
        'Table 1: position RMSE of eq. (17) [m]',
        f'{"scenario":<16}{"controller":<12}{"ours x":>9}{"ours y":>9}'
        f'{"paper x":>10}{"paper y":>9}',
    ]
    for (scenario, law), metrics in results.items():
        paper = PAPER_TABLE_1.get((scenario, law))
        paper_text = f'{paper[0]:>10.4f}{paper[1]:>9.4f}' if paper else f'{"-":>10}{"-":>9}'
        lines.append(f'{scenario:<16}{LAW_LABELS[law]:<12}'
                     f'{metrics.rmse_x:>9.4f}{metrics.rmse_y:>9.4f}{paper_text}')
    return '\n'.join(lines) + '\n'
