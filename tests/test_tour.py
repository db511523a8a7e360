"""`python -m vgpl_edu tour`: its pictures, its table and its GIF."""
from __future__ import annotations

from PIL import Image

from vgpl_edu.__main__ import main


def test_tour_writes_its_files_and_the_random_vs_oracle_gif(tmp_path, capsys):
    assert main(["tour", "--out", str(tmp_path), "--budget", "smoke"]) == 0
    out = capsys.readouterr().out
    for name in ("house.json", "house_map.png", "camera_views.png", "target_image.png", "random_vs_oracle.txt",
                 "random_vs_oracle.gif"):
        assert (tmp_path / name).stat().st_size > 0, name
    assert "the animation: Random 30 steps, Oracle" in out and "Oracle  1.00" in out
    # smoke: Random capped at 30 steps, every 3rd step shown: frames for t = 0, 3, ..., 30
    with Image.open(tmp_path / "random_vs_oracle.gif") as gif:
        assert gif.n_frames == 11
    assert not list(tmp_path.glob("*.tmp.*"))
