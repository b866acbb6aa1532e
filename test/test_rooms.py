"""Rooms small enough to hold in the head: short functions, thin node modules."""

import ast
from pathlib import Path
import re

PACKAGE = Path(__file__).resolve().parents[1] / 'diff_drive_tracking'
MAX_FUNCTION_LINES = 60   # def to last line, docstring included
MAX_NODE_MODULE_LINES = 400


def function_lengths(path: Path):
    """Yield (lines, name, first line) of every function and method in ``path``."""
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield node.end_lineno - node.lineno + 1, node.name, node.lineno


def test_no_function_of_the_package_is_longer_than_60_lines():
    long = [f'{path.relative_to(PACKAGE)}:{line} {name} ({lines} lines)'
            for path in sorted(PACKAGE.rglob('*.py'))
            for lines, name, line in function_lengths(path) if lines > MAX_FUNCTION_LINES]
    assert long == []


def test_no_node_module_is_longer_than_400_lines():
    long = {path.name: len(path.read_text().splitlines())
            for path in sorted((PACKAGE / 'nodes').glob('*.py'))}
    assert {name: n for name, n in long.items() if n > MAX_NODE_MODULE_LINES} == {}


def test_the_count_sees_a_long_function(tmp_path):
    module = tmp_path / 'long.py'
    module.write_text('def f():\n' + '    x = 1\n' * 61 + '\n\ndef g():\n    pass\n')
    assert [(lines, name) for lines, name, _ in function_lengths(module)] == \
        [(62, 'f'), (2, 'g')]


def test_the_layout_page_names_every_module():
    text = (PACKAGE.parent / 'docs' / 'layout.md').read_text()
    unnamed = [str(path.relative_to(PACKAGE)) for path in sorted(PACKAGE.rglob('*.py'))
               if path.stem != '__init__' and
               not re.search(rf'\b{re.escape(path.stem)}\b', text)]
    assert unnamed == []
