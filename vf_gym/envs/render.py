"""Frames for ``render_mode="rgb_array"`` / ``"human"``: the fold in the channel (as Fig. 8) and S(t).

Pure numpy rasterisation (no matplotlib in the ``rgb_array`` path).  The left
panel shows the channel of half-height H0 with both folds, whose surfaces are
y(x) = a(x) + (x − L1) V1 + V2 from each wall (Eq. 18), flow from left to
right; the right panel the glottal area S(t) over the last few control steps;
a bar at the right edge shows the pitch error (green within a quarter tone).
"""

from __future__ import annotations

import numpy as np

from vf_gym.model.params import FoldParams

HEIGHT, WIDTH = 240, 480
TISSUE = np.array([205, 92, 92], dtype=np.uint8)
AIR = np.array([235, 242, 250], dtype=np.uint8)
LINE = np.array([20, 60, 160], dtype=np.uint8)
AXIS = np.array([90, 90, 90], dtype=np.uint8)


def draw_frame(
    fold: FoldParams, y: np.ndarray, gap: float, s_hist: np.ndarray, f0: float, target: float
) -> np.ndarray:
    """An RGB uint8 frame [HEIGHT, WIDTH, 3]."""
    img = np.empty((HEIGHT, WIDTH, 3), dtype=np.uint8)
    img[:] = 255
    geo = fold.geometry
    V1, V2 = float(y[0]), float(y[1])
    H0 = geo.a_max + gap
    W = WIDTH // 2
    # --- channel panel: x across [0, L], channel height 2 H0 -> HEIGHT - 20 px
    xs = np.linspace(0.0, geo.L, W)
    surf = geo.a1 * xs + 0.5 * geo.a2 * xs * xs + (xs - fold.L1) * V1 + V2
    surf = np.clip(surf, 0.0, H0)  # contact flattens at the midline
    top, bottom = 10, HEIGHT - 10
    scale = (bottom - top) / (2.0 * H0)
    rows = np.arange(HEIGHT)[:, None]
    upper = top + surf[None, :] * scale
    lower = bottom - surf[None, :] * scale
    panel = np.where((rows < upper) | (rows > lower), 1, 0)
    panel[:top] = 2
    panel[bottom:] = 2
    colours = np.stack([AIR, TISSUE, AXIS])
    img[:, :W] = colours[panel]
    mid = (top + bottom) // 2
    img[mid, :W:4] = AXIS
    img[:, W - 1 : W + 1] = AXIS
    # --- S(t) panel
    if len(s_hist) > 1:
        t, s = s_hist[:, 0], s_hist[:, 1] * 1e6
        smax = max(15.0, float(np.nanmax(s)) * 1.1)
        px = (W + 5 + (t - t[0]) / max(t[-1] - t[0], 1e-12) * (W - 10)).astype(int)
        py = (bottom - np.clip(s / smax, 0, 1) * (bottom - top)).astype(int)
        px = np.clip(px, W, WIDTH - 1)
        py = np.clip(py, 0, HEIGHT - 1)
        # connect consecutive samples with vertical spans
        for k in range(len(px) - 1):
            y0, y1 = sorted((py[k], py[k + 1]))
            img[y0 : y1 + 1, px[k] : px[k + 1] + 1] = LINE
    img[bottom, W:] = AXIS
    # --- pitch bar on the right edge: F0 relative to target (±1 semitone full scale)
    if f0 > 0 and target > 0:
        err = 12.0 * np.log2(f0 / target)
        yb = int(np.clip(mid - err * (bottom - top) / 2.0, top, bottom))
        img[min(yb, mid) : max(yb, mid) + 1, WIDTH - 6 : WIDTH - 1] = (
            (40, 160, 40) if abs(err) < 0.25 else (200, 120, 0)
        )
    img[mid, WIDTH - 10 :] = 0
    return img


def check_display() -> None:
    """Refuse ``render_mode="human"`` where no window can open (no display, or matplotlib missing)."""
    from vf_gym.envs.voice import display_available

    try:
        import matplotlib
    except ImportError:
        raise ValueError(
            "render_mode = 'human' needs matplotlib: pip install 'vf-gym[plots]'; or use 'rgb_array'"
        ) from None
    if not display_available():
        raise ValueError("render_mode = 'human' needs a display and none is set (DISPLAY); use 'rgb_array'")
    import matplotlib.pyplot as plt

    backend = plt.get_backend().lower()
    if backend in ("agg", "pdf", "ps", "svg", "cairo", "template") or "inline" in backend:
        raise ValueError(
            "render_mode = 'human' needs an interactive matplotlib backend; "
            f"it is {matplotlib.get_backend()!r} (use 'rgb_array')"
        )


class HumanViewer:
    """A matplotlib window for ``render_mode="human"``."""

    def __init__(self):
        import matplotlib.pyplot as plt

        self.plt = plt
        plt.ion()
        self.fig, self.ax = plt.subplots(figsize=(WIDTH / 80, HEIGHT / 80))
        self.ax.axis("off")
        self.im = None

    def show(self, frame: np.ndarray, fps: float) -> None:
        if self.im is None:
            self.im = self.ax.imshow(frame)
        else:
            self.im.set_data(frame)
        self.fig.canvas.draw_idle()
        self.plt.pause(1.0 / fps)

    def close(self) -> None:
        self.plt.close(self.fig)
