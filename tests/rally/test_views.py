"""The rally's camera views: each robot's first kick and trap frame (with the cues of that very
frame) is kept, the overview frames only while recording; the video and the figures are
written from them."""

from __future__ import annotations

from pathlib import Path

import imageio.v3 as iio
import numpy as np

from orchestrator.rally import media
from orchestrator.rally.views import Views
from schemas.learning import SelectorDecision
from schemas.referee import OverviewImage
from schemas.sensors import CameraImage
from tests.learner.approach_fakes import blob, frame


def _camera(robot: str, index: int, t_s: float) -> CameraImage:
    image = np.full((120, 160, 3), index % 255, np.uint8)
    return CameraImage(
        stamp_s=t_s, robot=robot, frame_index=index, command_seq=1, lens_id="x", image=image
    )


def test_the_first_kick_frame_after_its_delay_is_kept_with_its_cues(tmp_path: Path) -> None:
    views = Views()
    kick = SelectorDecision(robot="hoap1", module="kick_partner", chosen="kick_left", reason="kick")
    views.on_decision(kick.model_copy(update={"stamp_s": 2.0}))
    for index, t in enumerate((2.1, 2.3, 2.5, 2.7)):
        views.on_camera(_camera("hoap1", index, t))
        views.on_cues(
            frame(index, [blob("ball", (80.0, 90.0))], t).model_copy(update={"frame_index": index})
        )
    views.on_decision(kick.model_copy(update={"stamp_s": 9.0}))  # a later kick: not kept
    views.on_camera(_camera("hoap1", 9, 9.5))
    shot = views.shots[("hoap1", "kick")]
    assert shot.stamp_s == 2.5 and shot.cues is not None and shot.cues.frame_index == 2
    assert ("hoap2", "kick") not in views.shots
    assert media.camera_shots(views, ("hoap1", "hoap2"), tmp_path / "cams.png") is not None


def test_overview_frames_are_kept_while_recording_and_make_a_video(tmp_path: Path) -> None:
    views = Views()
    for index in range(12):
        views.recording = index < 10
        image = np.full((240, 320, 3), 20 * index % 255, np.uint8)
        views.on_overview(OverviewImage(frame_index=index + 1, image=image))
    assert len(views.overview) == 10
    video = media.video(views.overview, tmp_path / "rally.mp4")
    assert video is not None and iio.improps(video, plugin="FFMPEG").shape[1:] == (240, 320, 3)
    assert len(list(iio.imiter(video, plugin="FFMPEG"))) == 10
    still = media.strip(views.overview, tmp_path / "strip.png")
    assert still is not None and iio.imread(still).shape == (480, 960, 3)
    assert media.video([], tmp_path / "none.mp4") is None
