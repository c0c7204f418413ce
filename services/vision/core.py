"""The vision core: one robot's camera frames in, VisionCues out; no I/O (contract 9).

Per frame: colour blobs, the block-matching flow of the window grid against the previous frame,
that flow minus the static-environment flow of the primitive running at capture (self-motion
compensation, pass paper §5; the learner supplies the static flows later, until then the raw
flow passes through), each blob's own motion, and the five-window tracker's targets.
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable

import cv2
import numpy as np
from pydantic import BaseModel, Field

from schemas.commands import PrimitiveStatus, RobotDescription
from schemas.cues import Blob, TrackedTarget, VisionCues
from schemas.sensors import CameraImage
from services.vision.colour import DEFAULT_COLOURS, ColourClass, detect_blobs
from services.vision.flow import (
    MIN_CONTRAST_PER_PX,
    block_matching_flow,
    grid_centers,
    window_texture,
)
from services.vision.tracker import FiveWindowTracker

#: Image width at which the paper's sizes (8×8 windows, 16×16 candidates) apply as they are.
REFERENCE_WIDTH_PX = 160

#: Primitive names remembered per command seq (only the recent ones matter).
_PRIMITIVES_KEPT = 64


class VisionConfig(BaseModel):
    """What the vision service can be tuned by (the service's settings extend this)."""

    humanoid_grid: tuple[int, int] = Field(
        default=(6, 4),
        description="Flow windows (columns, rows) of a humanoid: 24 (pass paper Fig. 5).",
    )
    mobile_grid: tuple[int, int] = Field(
        default=(7, 7),
        description="Flow windows (columns, rows) of the mobile robot (motion-sketch paper §3.1).",
    )
    window_px: int = Field(
        default=8, ge=2, description="Reference block side at 160 px width; scales with width."
    )
    search_px: int = Field(
        default=16, ge=3, description="Candidate positions per axis at 160 px width; scales."
    )
    subpixel: bool = Field(default=True, description="Refine flow minima to sub-pixel.")
    min_contrast_per_px: float = Field(
        default=MIN_CONTRAST_PER_PX,
        ge=0.0,
        description="Match distinctness (grey levels per pixel) below which a window is NaN.",
    )
    colours: list[ColourClass] = Field(
        default=list(DEFAULT_COLOURS), description="HSV ranges per object label."
    )
    tracked_labels: list[str] = Field(
        default=["target"],
        description="Labels followed by a five-window tracker, started from their colour blob.",
    )


class FrameError(ValueError):
    """A frame the core refuses; ``reason`` is a short class for counting."""

    def __init__(self, reason: str, detail: str) -> None:
        super().__init__(f"{reason}: {detail}")
        self.reason = reason


class VisionCore:
    """Turns one robot's frames into cues; remembers the previous frame for flow."""

    def __init__(
        self,
        description: RobotDescription,
        config: VisionConfig | None = None,
        clock: Callable[[], float] = time.perf_counter,
    ) -> None:
        self.config = config or VisionConfig()
        self.robot = description.robot
        camera = description.camera
        self.width_px, self.height_px = camera.width_px, camera.height_px
        scale = camera.width_px / REFERENCE_WIDTH_PX
        self.window_px = max(2, round(self.config.window_px * scale))
        self.search_px = max(3, round(self.config.search_px * scale))
        columns, rows = (
            self.config.humanoid_grid
            if description.body_kind == "humanoid"
            else self.config.mobile_grid
        )
        margin = self.window_px // 2 + self.search_px // 2
        self.centers_px = grid_centers(self.width_px, self.height_px, columns, rows, margin)
        self.clock = clock
        self.refused: Counter[str] = Counter()
        self._static_flow: dict[str, np.ndarray] = {}
        self._primitive_by_seq: dict[int, str] = {}
        self._frames_of_command: dict[int, int] = {}
        self._forget()
        self._produced = 0

    def _forget(self) -> None:
        """Nothing seen before: no previous frame to match, no blobs, trackers not started.

        Why at a placement too: the first frame after it was matched against the last one of
        the previous episode, and the trackers went on from there, so an episode's cues (and
        the evaluation's figures) depended on the episode run before it."""
        self._trackers = {label: FiveWindowTracker(label) for label in self.config.tracked_labels}
        self._prev_gray: np.ndarray | None = None
        self._prev_blobs: list[Blob] = []

    def on_status(self, status: PrimitiveStatus) -> None:
        """Remember which primitive each command seq runs, to compensate its frames."""
        if status.robot != self.robot:
            return
        self._primitive_by_seq[status.command_seq] = status.primitive
        while len(self._primitive_by_seq) > _PRIMITIVES_KEPT:
            del self._primitive_by_seq[min(self._primitive_by_seq)]

    def set_static_flow(self, primitive: str, flow_px: np.ndarray) -> None:
        """The static environment's flow under ``primitive`` at the window centres: N×2 for
        every frame alike, or F×N×2 for each frame of the command (the last for later ones)."""
        flow = np.asarray(flow_px, dtype=np.float64)
        if flow.shape[-2:] != self.centers_px.shape or flow.ndim not in (2, 3):
            raise ValueError(
                f"static flow of {primitive} is {flow.shape}, needs {self.centers_px.shape} "
                f"or F×{self.centers_px.shape}"
            )
        self._static_flow[primitive] = flow.reshape(-1, *self.centers_px.shape).copy()

    def _static_of(self, image: CameraImage, frame: int) -> np.ndarray | None:
        """The static flow for ``frame`` of the image's command (0: the command's first)."""
        frames = self._static_flow.get(self._primitive_by_seq.get(image.command_seq, ""))
        return None if frames is None else frames[min(frame, len(frames) - 1)]

    def _count_frame(self, image: CameraImage) -> int:
        """Which frame of its command this image is, counted as frames arrive."""
        frame = self._frames_of_command.get(image.command_seq, 0)
        self._frames_of_command = {image.command_seq: frame + 1}
        return frame

    def _refuse(self, reason: str, detail: str) -> FrameError:
        self.refused[reason] += 1
        return FrameError(reason, detail)

    def _checked(self, image: CameraImage) -> np.ndarray:
        if image.robot != self.robot:
            raise self._refuse("wrong_robot", f"frame of {image.robot}, this core is {self.robot}")
        pixels = image.image
        if not isinstance(pixels, np.ndarray) or pixels.size == 0:
            raise self._refuse("empty", "frame has no pixels")
        if pixels.dtype != np.uint8:
            raise self._refuse("wrong_dtype", f"frame is {pixels.dtype}, needs uint8")
        expected = (self.height_px, self.width_px, 3)
        if pixels.shape != expected:
            raise self._refuse("wrong_size", f"frame is {pixels.shape}, camera gives {expected}")
        return pixels

    def on_image(self, image: CameraImage) -> list[VisionCues]:
        """What one frame makes the vision send: its cues."""
        return [self.cues(image)]

    def cues(self, image: CameraImage) -> VisionCues:
        """Cues of one frame, stamped with its own time; raises FrameError for a bad frame."""
        started_s = self.clock()
        rgb = self._checked(image)
        if image.placed:
            self._forget()
        gray = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
        hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)
        matched = gray if self._prev_gray is None else self._prev_gray
        texture = window_texture(matched, self.centers_px, self.window_px)
        if self._prev_gray is None:
            flow = np.full(self.centers_px.shape, np.nan)
        else:
            flow = block_matching_flow(
                self._prev_gray,
                gray,
                self.centers_px,
                self.window_px,
                self.search_px,
                subpixel=self.config.subpixel,
                min_contrast_per_px=self.config.min_contrast_per_px,
            )
        static = self._static_of(image, self._count_frame(image))
        compensated = flow if static is None else flow - static
        blobs = [self._with_motion(b, static) for b in detect_blobs(hsv, self.config.colours)]
        targets = [self._track(label, gray, blobs) for label in self._trackers]
        self._prev_gray, self._prev_blobs = gray, blobs
        self._produced += 1
        return VisionCues(
            seq=self._produced,
            stamp_s=image.stamp_s,
            robot=self.robot,
            frame_index=image.frame_index,
            command_seq=image.command_seq,
            last_of_command=image.last_of_command,
            blobs=blobs,
            flow_centers_px=self.centers_px,
            flow_px=flow,
            compensated_flow_px=compensated,
            flow_texture_px=texture,
            targets=[t for t in targets if t is not None],
            latency_s=max(0.0, self.clock() - started_s),
        )

    def _static_at(self, static: np.ndarray, point_px: np.ndarray) -> np.ndarray | None:
        """Static flow at ``point_px``: inverse-square-distance mean of the finite windows."""
        finite = np.isfinite(static).all(axis=1)
        if not finite.any():
            return None
        d2 = ((self.centers_px[finite] - point_px) ** 2).sum(axis=1)
        weights = 1.0 / np.maximum(d2, 1.0)
        return (static[finite] * weights[:, None]).sum(axis=0) / weights.sum()

    def _with_motion(self, blob: Blob, static: np.ndarray | None) -> Blob:
        """The blob with its motion since the previous frame (nearest blob of its label)."""
        before = [b for b in self._prev_blobs if b.label == blob.label]
        if not before:
            return blob
        here = np.array(blob.center_px)
        nearest = min(before, key=lambda b: float(((np.array(b.center_px) - here) ** 2).sum()))
        moved = here - np.array(nearest.center_px)
        background = None if static is None else self._static_at(static, here)
        compensated = moved if background is None else moved - background
        return blob.model_copy(
            update={
                "flow_px": (float(moved[0]), float(moved[1])),
                "compensated_flow_px": (float(compensated[0]), float(compensated[1])),
            }
        )

    def _track(self, label: str, gray: np.ndarray, blobs: list[Blob]) -> TrackedTarget | None:
        """Follow ``label``; (re)start from its colour blob when not yet started, lost, or
        following something else.

        Why the last: the target is known by its colour, and a tracker that matched its grey
        template on floor texture (after the robot turned away, or was placed elsewhere) goes
        on "tracking" the floor and never fails. After stage 1's 400 random actions it was
        off the target's blob in every one of 304 frames where both were in view, and pursuit
        learned from those positions reached the target from 3 of 20 starts instead of 18.
        """
        tracker = self._trackers[label]
        seen = [b for b in blobs if b.label == label]
        if tracker.started and not tracker.lost:
            found = tracker.update(gray)
            if not found.lost and (not seen or any(_covers(b, found.center_px) for b in seen)):
                return found
        if seen:
            blob = max(seen, key=lambda b: b.area_px)
            try:
                tracker.start(gray, blob.center_px, float(max(blob.bbox_px[2:])))
                return tracker.report()
            except ValueError:
                # A target cut by the frame's edge: no report until it is inside, for the
                # tracker is not on it. Reporting where the tracker was put the target at the
                # other side of the view in 4–8 % of the sightings of coordination episodes.
                return None
        if tracker.started and tracker.lost:
            return tracker.update(gray)  # whole-image search for the template
        return tracker.report() if tracker.started else None


def _covers(blob: Blob, point_px: tuple[float, float], margin_px: float = 2.0) -> bool:
    """Whether ``point_px`` lies on the blob's bounding box (give or take ``margin_px``)."""
    x, y, w, h = blob.bbox_px
    return (
        x - margin_px <= point_px[0] <= x + w + margin_px
        and y - margin_px <= point_px[1] <= y + h + margin_px
    )
