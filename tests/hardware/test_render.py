"""Pictures: drawing a snapshot, saving GIFs and contact sheets, without a display."""

import pytest
from PIL import Image

from ipu.hardware import Placement, SimArm, draw, save
from ipu.hardware.pictures import FIXED_FILL, fit_view


@pytest.fixture
def frames(kit):
    arm = SimArm(kit.world(kit.box("A", 1), kit.box("B", 0)))
    shots = [("start", arm.world.snapshot())]
    for x, name in ((-0.05, "A"), (0.0, "B")):
        arm.put(name, x)
        shots.append((f"put {name} {x}", arm.world.snapshot()))
    view = fit_view([b for _, s in shots for b in s], arm.world.settings.storage_x)
    return [draw(s, caption, view=view) for caption, s in shots]


def test_draw_makes_an_image_of_the_asked_size(kit):
    w = kit.world(kit.box("A", 1), placements=[Placement("A", 1, -0.05)])
    image = draw(w.snapshot(), "hello", size=(320, 200))
    assert image.size == (320, 200) and image.mode == "RGB"
    assert len(image.getcolors(maxcolors=1 << 16)) > 3   # more than a blank page


def test_the_fixed_body_is_drawn_dark(kit):
    w = kit.world(kit.box("A", 1), placements=[Placement("A", 1, -0.05)])
    view = (-0.2, -0.02, 0.2, 0.2)
    image = draw(w.snapshot(), size=(400, 240), view=view)
    # Foundation centre (0.025, 0.02) in pixels: scale = min(400/0.4, 222/0.22) = 1000.
    x, y = 200 + 0.025 * 1000, 240 - (0.02 + 0.02) * 1000
    assert image.getpixel((int(x), int(y))) == FIXED_FILL


def test_a_bad_view_is_refused(kit):
    with pytest.raises(ValueError, match="view"):
        draw(kit.world().snapshot(), view=(1.0, 0.0, 0.0, 1.0))


def test_gif_has_one_frame_per_step(frames, tmp_path):
    path = tmp_path / "run.gif"
    save(frames + [frames[-1]], path)                 # identical frames are kept apart
    with Image.open(path) as gif:
        assert gif.format == "GIF" and gif.n_frames == 4
        assert gif.info.get("loop") == 0 and gif.info.get("duration") == 800
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.gif"]   # no temp files


def test_png_is_a_contact_sheet(frames, tmp_path):
    path = save(frames, tmp_path / "run.png")
    with Image.open(path) as sheet:
        sheet.load()
        assert sheet.format == "PNG"
        assert sheet.width > 2 * frames[0].width and sheet.height > 1 * frames[0].height
    single = save(frames[:1], tmp_path / "one.png")
    with Image.open(single) as one:
        assert one.size == frames[0].size


def test_other_suffixes_and_no_frames_are_refused(frames, tmp_path):
    with pytest.raises(ValueError, match="suffix|.jpg"):
        save(frames, tmp_path / "run.jpg")
    with pytest.raises(ValueError, match="frames"):
        save([], tmp_path / "run.gif")
    assert list(tmp_path.iterdir()) == []
