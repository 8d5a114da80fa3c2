"""Running another program (a compiler, make, the harness, valgrind): its exit status checked,
its error output shown, never `os.system`."""

from __future__ import annotations

import subprocess
from typing import Callable

from pcvcc.errors import PcvccError


def run_tool(cmd: list[str], what: str, *, error: type[PcvccError] = PcvccError, env: dict | None = None,
             excerpt: Callable[[str], str] | None = None) -> subprocess.CompletedProcess:
    """Run `cmd`, capturing its output; raise `error` naming `what` if it cannot run or fails.

    Args:
        cmd: the program and its arguments.
        what: what running it means, for the message ("building model 'sim' failed").
        error: the PcvccError subclass to raise.
        env: the environment (default: this process's).
        excerpt: shortens the program's error output for the message (g++'s runs to megabytes).

    Returns:
        The finished process (exit status 0).
    """
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, check=False, env=env)
    except OSError as exc:
        raise error(f"{what}: cannot run {cmd[0]}: {exc}", value=" ".join(cmd)) from exc
    if done.returncode != 0:
        detail = done.stderr.strip() or done.stdout.strip()
        raise error(f"{what} (exit status {done.returncode}):\n{excerpt(detail) if excerpt else detail}",
                    value=" ".join(cmd))
    return done
