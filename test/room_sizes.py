"""
Print the sizes test_rooms.py bounds: the longest functions and the largest modules.

    .venv/bin/python test/room_sizes.py [SOURCE_TREE]    # default: this checkout

Run it on a checkout of an earlier commit (``git worktree add``) to compare.
"""

import ast
from pathlib import Path
import sys

LIMIT = 60     # lines of a function, as test_rooms.py holds
SHOWN = 6


def main() -> None:
    """Print the functions over the limit, the longest ones and the largest modules."""
    root = Path(sys.argv[1] if len(sys.argv) > 1 else Path(__file__).parent.parent)
    package = root / 'diff_drive_tracking'
    functions, modules = [], []
    for path in sorted(package.rglob('*.py')):
        text = path.read_text()
        name = str(path.relative_to(package))
        modules.append((len(text.splitlines()), name))
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                functions.append((node.end_lineno - node.lineno + 1, f'{name}:{node.name}'))
    functions.sort(reverse=True)
    modules.sort(reverse=True)
    nodes = [(lines, name) for lines, name in modules if name.startswith('nodes/')]
    print(f'functions over {LIMIT} lines: {sum(lines > LIMIT for lines, _ in functions)}')
    for title, rows in (('longest functions', functions), ('largest modules', modules),
                        ('largest node modules', nodes)):
        print(f'{title}: ' + ', '.join(f'{name} {lines}' for lines, name in rows[:SHOWN]))


if __name__ == '__main__':
    main()
