"""How a screenshot is judged drawn: coloured pixels counted, the viewer's greys not."""

import matplotlib.image
import numpy as np

from flightfaux.telemetry import rerun_render


def _png(tmp_path, rgb):
    path = tmp_path / "view.png"
    matplotlib.image.imsave(path, rgb.astype(np.uint8))
    return path


def test_an_empty_canvas_with_grid_axes_and_text_has_no_drawn_pixels(tmp_path):
    canvas = np.full((120, 200, 3), 18)          # the viewer's near-black background
    canvas[::10, :, :] = 60                      # grid lines
    canvas[:, 5, :] = 200                        # an axis
    canvas[100:110, 20:80, :] = 230              # white text
    assert rerun_render.drawn_pixels(_png(tmp_path, canvas)) == 0


def test_a_series_line_counts_its_coloured_pixels(tmp_path):
    canvas = np.full((120, 200, 3), 18)
    canvas[50:52, 10:160] = (30, 110, 220)        # a series line in the flight's blue, 2 x 150 px
    canvas[70, 10:40] = (80, 100, 110)           # a greyish blue: chroma 30 < 60, not counted
    assert rerun_render.drawn_pixels(_png(tmp_path, canvas)) == 300
