"""The README's code blocks that claim to run as they are."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _block(section: str, lang: str) -> str:
    text = (ROOT / "README.md").read_text()
    body = text[text.index(f"\n## {section}\n"):]
    body = body[:body.index("\n## ", 1)]
    found = re.search(rf"```{lang}\n(.*?)```", body, re.S)
    assert found, f"no {lang} block in the README's {section!r}"
    return found.group(1)


def test_the_python_api_block_runs_as_is_from_the_checkout_root():
    done = subprocess.run([sys.executable, "-c", _block("Python API", "python")], cwd=ROOT, capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    lines = dict(line.split(":", 1) for line in done.stdout.splitlines() if ":" in line)
    assert "fault" in done.stdout and float(lines["max |r_p - r| [m]"]) < 3e-6


def test_the_firmware_block_uses_only_what_the_firmware_header_and_the_runtime_declare():
    block = _block("Your firmware", "c")
    runtime = (ROOT / "firmware_sim" / "runtime" / "pcvcc_runtime.h").read_text()
    interface = (ROOT / "generated" / "sim" / "sim_interface.h").read_text()
    for name in set(re.findall(r"\b(pcvcc_\w+|PCVCC_\w+)\b", block)):
        assert name in runtime or name in interface, name
