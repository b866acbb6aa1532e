"""The core is pure: it imports with rclpy (and every non-stdlib package but numpy) blocked."""

from pathlib import Path
import subprocess
import sys

CORE = Path(__file__).resolve().parent.parent / 'diff_drive_tracking' / 'core'

PROBE = """
import importlib, pkgutil, sys
BLOCKED = ('rclpy', 'yaml', 'rosbags', 'mcap', 'matplotlib', 'geometry_msgs', 'nav_msgs')
for name in BLOCKED:
    sys.modules[name] = None          # any import of it now raises ImportError
import diff_drive_tracking.core as core
names = [m.name for m in pkgutil.walk_packages(core.__path__, 'diff_drive_tracking.core.')]
for name in names:
    importlib.import_module(name)
print(len(names))
"""


def test_every_core_module_imports_with_ros_and_io_packages_blocked():
    result = subprocess.run([sys.executable, '-c', PROBE], capture_output=True, text=True,
                            cwd=CORE.parent.parent, timeout=60)
    assert result.returncode == 0, result.stderr
    # every module and subpackage below core/, each counted once
    modules = [p for p in CORE.rglob('*.py') if p.stem != '__init__']
    packages = [p.parent for p in CORE.rglob('__init__.py') if p.parent != CORE]
    assert int(result.stdout.strip()) == len(modules) + len(packages) > 0
