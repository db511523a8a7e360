"""`python -m vgpl_edu.demos [--out DIR] [--mp4]`: regenerate the shipped demonstration videos."""
from __future__ import annotations

import argparse

from .dataset import DEMOS_DIR, load_video, regenerate
from .demonstrator import write_mp4

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default=str(DEMOS_DIR), help="folder to write to (default data/demos)")
    parser.add_argument("--mp4", action="store_true", help="also write an .mp4 of each video for viewing")
    args = parser.parse_args()
    for path in regenerate(args.out):
        line = f"wrote {path} ({path.stat().st_size // 1024} KiB)"
        if args.mp4:
            line += f", {write_mp4(load_video(path).frames, path.with_suffix('.mp4'))}"
        print(line)
