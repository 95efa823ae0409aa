"""PNG view: a design's picture shows its bolt-on bodies (pixel test against the same render
without them); files are complete or absent."""
from __future__ import annotations

import numpy as np
import pytest

from linearity.design.folder import load_design_folder
from linearity.present.view import build_scene, write_png
from linearity.present.view.scene import MIN_DRAWN_MASS


def _read(path):
    from matplotlib.image import imread
    return imread(str(path))[..., :3]


def test_design_png_shows_bodies(design_dir, tmp_path):
    f = load_design_folder(design_dir)
    sc = build_scene(f.robot_after, f)
    # slider3 ends at 1e-10 kg (solver noise): not drawn, nor its rail
    real = [b for b in f.report["bodies"] if b["mass_each"] >= MIN_DRAWN_MASS]
    assert [b["name"] for b in real] == ["slider2"]
    assert len([m for m in sc.meshes if m.group == "body"]) == 2 * len(real)   # each body and its mirror twin
    assert len([ln for ln in sc.lines if ln.group == "rail"]) == 2 * len(real)  # each rail and its twin
    assert len([m for m in sc.markers if m.group == "com_before"]) == 3
    a = _read(write_png(sc, tmp_path / "with.png"))
    b = _read(write_png(sc.without("body"), tmp_path / "without.png"))
    assert a.shape == b.shape
    # body colour (orange: red high, blue low) appears only with the bodies
    def orange(img):
        r, g, b = img[..., 0], img[..., 1], img[..., 2]
        return int(np.sum((r > 0.5) & (g > 0.28) & (g < 0.85) & (b < 0.3) & (r - b > 0.3)))
    assert orange(a) > 2000 and orange(b) < 100   # (anti-aliased edges of red markers: a few)
    assert np.mean(np.any(np.abs(a - b) > 0.1, axis=-1)) > 0.002


def test_png_not_blank(tmp_path):
    from linearity.model.robot import load_robot
    img = _read(write_png(build_scene(load_robot("ur5"), meshes=False), tmp_path / "u.png"))
    assert img.std() > 0.05


def test_failed_write_leaves_no_file(tmp_path, monkeypatch):
    import os

    from linearity._util.errors import UserError
    from linearity.model.robot import load_robot

    sc = build_scene(load_robot("planar_3r"), meshes=False)

    def boom(src, dst):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(UserError, match="No space left"):
        write_png(sc, tmp_path / "x.png")
    assert list(tmp_path.iterdir()) == []
