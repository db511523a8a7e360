"""Re-print README.md's generated blocks from the committed JSONs (a maintainer's tool; the README types no
result by hand).

A generated block is

    <!-- generated: .ci/readme/chapter3.py [ARGS] -->
    ...what the printer prints...
    <!-- end generated -->

and the printer runs as ``python .ci/readme/chapter3.py <repo> [ARGS]`` (ARGS: what it cannot read from a JSON,
e.g. a command's measured wall time). `tests/test_readme.py` checks every block against its printer.

usage: python .ci/readme/update.py [--check]
--check: change nothing; exit 1 and name the blocks that differ from what their printers print now.
"""
from __future__ import annotations

import re
import shlex
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
README = REPO / "README.md"
BLOCK = re.compile(r"(<!-- generated: (?P<cmd>[^>]+?) -->\n)(?P<body>.*?)(<!-- end generated -->)", re.S)


def printed(command: str, repo: Path = REPO) -> str:
    """What a block's printer prints (its command: the script path and its arguments)."""
    script, *args = shlex.split(command)
    run = subprocess.run([sys.executable, str(repo / script), str(repo), *args], capture_output=True, text=True,
                         cwd=repo, timeout=300)
    if run.returncode:
        raise RuntimeError(f"{command}: exit {run.returncode}\n{run.stderr[-2000:]}")
    return run.stdout if run.stdout.endswith("\n") else run.stdout + "\n"


def blocks(text: str) -> list[re.Match]:
    return list(BLOCK.finditer(text))


def main(argv: list[str]) -> int:
    check = "--check" in argv
    text = README.read_text(encoding="utf-8")
    found = blocks(text)
    if not found:
        print("README.md has no generated block", file=sys.stderr)
        return 1
    stale, out, at = [], [], 0
    for m in found:
        body = printed(m["cmd"])
        if body != m["body"]:
            stale.append(m["cmd"])
        out += [text[at:m.start("body")], body]
        at = m.end("body")
    out.append(text[at:])
    if check:
        for cmd in stale:
            print(f"stale: {cmd}")
        return 1 if stale else 0
    README.write_text("".join(out), encoding="utf-8")
    print(f"{len(found)} blocks, {len(stale)} re-printed")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
