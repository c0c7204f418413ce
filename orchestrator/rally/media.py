"""The rally's pictures from cameras: the overview video (MP4, with imageio's ffmpeg plugin, a
well-kept wrapper of a bundled ffmpeg), a still strip of it for the README, and each robot's
own camera at its first kick and trap with that frame's flow."""

from __future__ import annotations

from pathlib import Path

import imageio.v3 as iio
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from orchestrator.rally.views import Shot, Views

OVERVIEW_FPS = 5
"""The sim's default overview rate in the pass graph: the video plays in sim time."""
FLOW_GAIN = 3.0
"""Flow arrows are drawn this many times their length in pixels, to be seen."""


def video(frames: list[np.ndarray], path: Path, fps: int = OVERVIEW_FPS) -> Path | None:
    """An H.264 MP4 of the frames; None when there are none."""
    if not frames:
        return None
    iio.imwrite(path, np.stack(frames), fps=fps, codec="libx264", macro_block_size=8)
    return path


def strip(frames: list[np.ndarray], path: Path, count: int = 6) -> Path | None:
    """``count`` frames evenly spread over the video, side by side in two rows (a still)."""
    if len(frames) < count:
        return None
    picked = [frames[i] for i in np.linspace(0, len(frames) - 1, count).astype(int)]
    half = count // 2
    rows = [np.concatenate(picked[:half], axis=1), np.concatenate(picked[half:], axis=1)]
    iio.imwrite(path, np.concatenate(rows, axis=0))
    return path


def _draw(ax: plt.Axes, shot: Shot, title: str) -> None:
    ax.imshow(shot.image)
    if shot.cues is not None:
        centres, flow = shot.cues.flow_centers_px, shot.cues.flow_px
        seen = np.isfinite(flow).all(axis=1)
        ax.quiver(
            centres[seen, 0],
            centres[seen, 1],
            FLOW_GAIN * flow[seen, 0],
            -FLOW_GAIN * flow[seen, 1],
            color="cyan",
            angles="xy",
            scale_units="xy",
            scale=1.0,
            width=0.006,
        )
        for blob in shot.cues.blobs:
            x, y, w, h = blob.bbox_px
            ax.add_patch(plt.Rectangle((x, y), w, h, fill=False, color="yellow", lw=0.8))
    ax.set_title(f"{title}, {shot.stamp_s:.1f} s", fontsize=8)
    ax.axis("off")


def camera_shots(views: Views, robots: tuple[str, ...], path: Path) -> Path | None:
    """Each robot's camera at its first kick and first trap, flow (×3) and blobs drawn."""
    events = ("kick", "trap")
    if not views.shots:
        return None
    fig, axes = plt.subplots(len(robots), len(events), figsize=(7, 5.2), squeeze=False)
    for row, robot in enumerate(robots):
        for col, event in enumerate(events):
            ax = axes[row][col]
            shot = views.shots.get((robot, event))
            if shot is None:
                ax.set_title(f"{robot}: no {event}", fontsize=8)
                ax.axis("off")
                continue
            _draw(ax, shot, f"{robot} at its first {event}")
    fig.suptitle("each robot's own camera: flow (cyan, ×3) and colour blobs (yellow)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
