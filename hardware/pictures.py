"""Pictures of the world for people: one frame per snapshot, saved as an animated GIF or a
PNG contact sheet. Pillow only; no display is needed."""

from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path
from typing import Sequence

from PIL import Image, ImageDraw, ImageFont

from .bodies import BodyDrawing, WorldSettings

View = tuple[float, float, float, float]        # x_min, y_min, x_max, y_max in metres

BACKGROUND = (255, 255, 255)
INK = (0, 0, 0)
STORAGE_SHADE = (228, 228, 228)
BODY_FILL = (214, 168, 100)
FIXED_FILL = (90, 90, 90)
HELD_FILL = (240, 214, 170)
COIN = (170, 20, 20)
CAPTION_BAND = 18          # px reserved at the top for the caption
MARGIN = 0.06              # fraction of the view added on every side when auto-fitting
FRAME_MS = 800             # per GIF frame


def fit_view(snapshot: Sequence[BodyDrawing], storage_x: float) -> View:
    """A view box holding every body, the floor and the edge of the storage area. Give the
    drawings of several snapshots together for one steady view over an animation."""
    xs = [x for b in snapshot for x, _ in b.corners] + [storage_x]
    ys = [y for b in snapshot for _, y in b.corners] + [0.0]
    x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
    pad = MARGIN * max(x1 - x0, y1 - y0, 0.1)
    return x0 - pad, y0 - pad, x1 + pad, y1 + pad


class _Canvas:
    """Metres to pixels with one scale for x and y (y up), centred left to right."""

    def __init__(self, view: View, size: tuple[int, int]):
        x0, y0, x1, y1 = view
        if not (x1 > x0 and y1 > y0):
            raise ValueError(f"view must be (x_min, y_min, x_max, y_max) with max > min, "
                             f"got {view!r}")
        width, height = size[0], size[1] - CAPTION_BAND
        self.scale = min(width / (x1 - x0), height / (y1 - y0))
        self.ox = (width - self.scale * (x1 - x0)) / 2 - self.scale * x0
        # Spare height goes above the view, so the floor stays near the bottom edge.
        self.oy = size[1] + self.scale * y0

    def px(self, x: float, y: float) -> tuple[float, float]:
        return self.ox + self.scale * x, self.oy - self.scale * y


def _storage_edge(snapshot: Sequence[BodyDrawing], storage_x: float | None) -> float:
    if storage_x is not None:
        return storage_x
    edge = WorldSettings().storage_x
    stored_rights = [max(x for x, _ in b.corners) for b in snapshot if b.stored]
    return max([edge, *stored_rights])


def _draw_storage(d: ImageDraw.ImageDraw, canvas: _Canvas, edge: float,
                  size: tuple[int, int], font) -> None:
    right, floor_y = canvas.px(edge, 0.0)
    if right <= 0:
        return
    d.rectangle([0, CAPTION_BAND, right, floor_y], fill=STORAGE_SHADE)
    d.text((4, CAPTION_BAND + 2), "storage", fill=INK, font=font)


def _draw_body(d: ImageDraw.ImageDraw, canvas: _Canvas, b: BodyDrawing, font) -> None:
    corners = [canvas.px(x, y) for x, y in b.corners]
    fill = FIXED_FILL if b.fixed else HELD_FILL if b.held else BODY_FILL
    d.polygon(corners, fill=fill, outline=INK)
    if b.point is not None:
        r = max(2.0, 0.006 * canvas.scale)
        cx, cy = canvas.px(*b.point)
        d.ellipse([cx - r, cy - r, cx + r, cy + r], fill=COIN)
    # Names only where they fit inside the body, so small views stay legible.
    left, top, right, bottom = d.textbbox((0, 0), b.name, font=font)
    xs, ys = [p[0] for p in corners], [p[1] for p in corners]
    if right - left < max(xs) - min(xs) - 4 and bottom - top < max(ys) - min(ys) - 2:
        mx, my = sum(xs) / 4, sum(ys) / 4
        colour = BACKGROUND if b.fixed else INK
        d.text((mx - (right - left) / 2, my - (bottom - top) / 2 - top), b.name,
               fill=colour, font=font)


def draw(snapshot: Sequence[BodyDrawing], caption: str = "", size: tuple[int, int] = (640, 360),
         view: View | None = None, storage_x: float | None = None) -> Image.Image:
    """One picture of a world snapshot (BoxWorld.snapshot()), y up.

    The floor is a line at y = 0, the storage area (left of storage_x; by default the
    default settings' edge, widened to any stored body) is shaded and labelled, bodies are
    filled rectangles (the fixed one darker, a held one lighter) with their coin as a dot,
    and the caption is written at the top. The view (metres) is fitted to every body
    unless given.
    """
    font = ImageFont.load_default()
    edge = _storage_edge(snapshot, storage_x)
    canvas = _Canvas(view if view is not None else fit_view(snapshot, edge), size)
    image = Image.new("RGB", size, BACKGROUND)
    d = ImageDraw.Draw(image)
    _draw_storage(d, canvas, edge, size, font)
    floor_y = canvas.px(0.0, 0.0)[1]
    d.line([(0, floor_y), (size[0], floor_y)], fill=INK, width=1)
    for b in snapshot:
        _draw_body(d, canvas, b, font)
    d.rectangle([0, 0, size[0], CAPTION_BAND - 1], fill=BACKGROUND)
    d.text((4, 3), caption, fill=INK, font=font)
    return image


def _numbered(frames: Sequence[Image.Image]) -> list[Image.Image]:
    # Pillow merges identical consecutive GIF frames into one; a "k/n" counter in the corner
    # keeps one frame per step (and tells the viewer where they are).
    font, n, out = ImageFont.load_default(), len(frames), []
    for k, frame in enumerate(frames, 1):
        frame = frame.convert("RGB")
        d = ImageDraw.Draw(frame)
        label = f"{k}/{n}"
        left, top, right, bottom = d.textbbox((0, 0), label, font=font)
        d.text((frame.width - (right - left) - 4, frame.height - (bottom - top) - 4 - top),
               label, fill=INK, font=font)
        out.append(frame)
    return out


def contact_sheet(frames: Sequence[Image.Image], gap: int = 4) -> Image.Image:
    """All frames in a grid, row by row (a single frame is returned as it is)."""
    if len(frames) == 1:
        return frames[0].convert("RGB")
    cols = math.ceil(math.sqrt(len(frames)))
    rows = math.ceil(len(frames) / cols)
    cell_w, cell_h = max(f.width for f in frames), max(f.height for f in frames)
    sheet = Image.new("RGB", (cols * cell_w + (cols + 1) * gap,
                              rows * cell_h + (rows + 1) * gap), (160, 160, 160))
    for i, frame in enumerate(frames):
        r, c = divmod(i, cols)
        sheet.paste(frame.convert("RGB"), (gap + c * (cell_w + gap), gap + r * (cell_h + gap)))
    return sheet


def save(frames: Sequence[Image.Image], path: str | os.PathLike) -> Path:
    """Write frames to `path`: .gif an animated GIF (one frame per step, 800 ms each,
    looping, each numbered k/n), .png a contact sheet; any other suffix is a ValueError.
    Written atomically (a temporary file beside it, then os.replace). Returns the path."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".png"):
        raise ValueError(f"cannot save pictures as {path.suffix or 'no suffix'!r}: "
                         f"use .gif or .png")
    if not frames:
        raise ValueError("no frames to save")
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=suffix)
    os.close(fd)
    try:
        if suffix == ".gif":
            first, *rest = _numbered(frames)
            first.save(tmp, format="GIF", save_all=True, append_images=rest,
                       duration=FRAME_MS, loop=0)
        else:
            contact_sheet(frames).save(tmp, format="PNG")
        umask = os.umask(0)              # mkstemp makes 0600; a picture is for anyone
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise
    return path
