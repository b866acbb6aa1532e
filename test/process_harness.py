"""Start the package's executables as processes, and stop them the way a user would."""

import os
from pathlib import Path
import signal
import subprocess
import sys

BIN = Path(sys.executable).parent
STOP_WAIT = 10.0   # [s] bound on a clean exit after SIGINT/SIGTERM, then SIGKILL


class Processes:
    """The processes one test started; all are stopped at the end."""

    def __init__(self, log_dir: Path):
        self.log_dir = log_dir
        self.started = []

    def start(self, executable, *ros_args, bin_dir=BIN, env=None):
        command = [str(Path(bin_dir) / executable), '--ros-args', *ros_args]
        return self.start_command(Path(executable).name, command, env=env)

    def start_command(self, name, command, env=None):
        """Start any command line; its output goes to a log named after ``name``."""
        out = (self.log_dir / f'{name}.{len(self.started)}.log').open('w')
        process = subprocess.Popen(command, stdout=out, stderr=subprocess.STDOUT,
                                   env={**os.environ, **(env or {})})
        process.log_path = out.name
        self.started.append(process)
        return process

    def stop(self, process, sig=signal.SIGINT):
        if process.poll() is None:
            process.send_signal(sig)
            try:
                process.wait(timeout=STOP_WAIT)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        return process.returncode

    def stop_all(self):
        for process in self.started:
            self.stop(process)

    @staticmethod
    def log(process):
        return Path(process.log_path).read_text()
