"""A humanoid's babbling (pass paper §3.1): random walking primitives, the robot only watches.

Pure core: task requests, primitive statuses and cues in; commands, reports and trained maps
out. The experimenter places the ball and the receiver between episodes; each episode starts
with a ``stand`` so the first sample's r(t) is seen after the placement. For every walking
primitive that ends ``done`` with nothing interrupting it, the ball's and the receiver's
(r, a^i, Δr) — centres on the last frames before and after — are appended durably to the
dataset, with the mean block-matching flow of the primitive's frames (the static environment's
flow, for self-motion compensation). Receiver-coloured blobs that a primitive leaves in place
are the robot's own knees: every sighting is logged, so training learns where they are.
A ``calibrate`` task is the experimenter holding the ball
where a kick would take it: the ball's image position is a kicking position of this robot.
A ``save`` task trains the maps on everything recorded so far.
"""

from __future__ import annotations

import json
import os
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from schemas.commands import PrimitiveCommand, PrimitiveSpec, PrimitiveStatus, RobotDescription
from schemas.cues import VisionCues
from schemas.tasks import TaskReport, TaskRequest
from services.models.approach_maps import ApproachMaps, Samples, scaled, train_maps
from services.models.names import MAPS_MODEL, STATIC_FLOW_MODEL
from services.models.static_flow import static_flow_bytes
from services.perception.cues import (
    OwnBody,
    ball_px,
    own_body_px,
    receiver_blobs_px,
    receiver_px,
    static_blobs_px,
)
from services.runtime.action_driver import ActionDriver, Finished
from services.runtime.outputs import Stored

#: The receiver as the vision labels it: the partner's knees, else a pole standing in for it.
RECEIVER_LABELS = ("knee", "pole")
LOOK_PRIMITIVE = "stand"


@dataclass(frozen=True)
class Trained:
    """What a ``save`` task produced: the maps and the static flow per primitive (N×2)."""

    maps: ApproachMaps
    static_flow_px: dict[str, np.ndarray]

    def stored(self) -> list[Stored]:
        """The static flows first, so the vision compensates before the selector acts on the
        new maps."""
        flows = Stored(
            STATIC_FLOW_MODEL,
            static_flow_bytes(self.static_flow_px),
            metrics={"primitives": float(len(self.static_flow_px))},
        )
        return [flows, Stored(MAPS_MODEL, self.maps.to_bytes(), "pt", self.maps.metrics)]


Out = PrimitiveCommand | TaskReport | Stored


class Dataset:
    """The babbling records, one JSON line each, appended and fsynced as they are made."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.episode = 0
        path.parent.mkdir(parents=True, exist_ok=True)

    def begin(self, episode: int) -> None:
        """Records from now on belong to ``episode``; what an earlier try of it or a later
        episode recorded is dropped, so an episode run again (a service restarted) leaves the
        dataset as one uninterrupted try would."""
        self.episode = episode
        kept = [r for r in self.records() if r.get("episode", -1) < episode]
        if len(kept) != len(self.records()):
            temp = self.path.with_suffix(".tmp")
            temp.write_text("".join(json.dumps(r) + "\n" for r in kept))
            os.replace(temp, self.path)

    def append(self, record: dict[str, object]) -> None:
        with self.path.open("a") as handle:
            handle.write(json.dumps({**record, "episode": self.episode}) + "\n")
            handle.flush()
            os.fsync(handle.fileno())

    def records(self) -> list[dict]:  # type: ignore[type-arg]
        """Every complete record (a torn last line from a crash is skipped)."""
        if not self.path.exists():
            return []
        found = []
        for line in self.path.read_text().splitlines():
            try:
                found.append(json.loads(line))
            except json.JSONDecodeError:
                continue
        return found


def samples_of(records: Sequence[dict]) -> Samples:  # type: ignore[type-arg]
    """The (r, a, Δr) rows of the records."""
    rows = [r for r in records if r["kind"] == "sample"]
    return Samples(
        primitive=np.array([r["primitive"] for r in rows], dtype=str),
        params=np.array([r["a"] for r in rows], dtype=np.float64).reshape(-1, 2),
        r_px=np.array([r["r_px"] for r in rows], dtype=np.float64).reshape(-1, 2),
        dr_px=np.array([r["dr_px"] for r in rows], dtype=np.float64).reshape(-1, 2),
        is_ball=np.array([r["object"] == "ball" for r in rows], dtype=bool),
    )


def static_flow_of(records: Sequence[dict]) -> dict[str, np.ndarray]:  # type: ignore[type-arg]
    """Per primitive, the median over its runs of the mean flow of each window."""
    runs: dict[str, list[np.ndarray]] = {}
    for r in records:
        if r["kind"] == "static_flow":
            runs.setdefault(r["primitive"], []).append(np.array(r["flow_px"], dtype=np.float64))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a window never matched: 0
        return {p: np.nan_to_num(np.nanmedian(np.array(f), axis=0)) for p, f in runs.items()}


class ApproachBabbler:
    """The learner core of a humanoid."""

    def __init__(
        self,
        description: RobotDescription,
        dataset: Dataset,
        receiver_labels: Sequence[str] = RECEIVER_LABELS,
        train_steps: int = 500,
    ) -> None:
        self.specs: dict[str, PrimitiveSpec] = {
            p.name: p for p in description.primitives if p.module == "approach"
        }
        if not self.specs or description.primitive(LOOK_PRIMITIVE) is None:
            raise ValueError(f"{description.robot} has no approach primitives or no stand")
        self.robot = description.robot
        camera = description.camera
        self.image_size_px = (float(camera.width_px), float(camera.height_px))
        self.dataset = dataset
        self.receiver_labels = tuple(receiver_labels)
        self.train_steps = train_steps
        self.driver = ActionDriver(description.robot)
        self.request: TaskRequest | None = None
        self.rng = np.random.default_rng(0)
        self.done = 0
        self._before: VisionCues | None = None
        self._params: np.ndarray | None = None
        self._flows: list[np.ndarray] = []

    # --- inputs -------------------------------------------------------------------------
    def on_task(self, request: TaskRequest) -> list[Out]:
        """babble and calibrate start an episode; save trains; anything else stops."""
        self.driver.cancel()
        self.request, self.done, self._before = None, 0, None
        if request.task == "save":
            return [*self.train(seed=request.seed).stored(), self._report(request, "trained")]
        if request.task not in ("babble", "calibrate"):
            return []
        self.request = request
        self.dataset.begin(request.episode)
        self.rng = np.random.default_rng([request.seed, request.episode])
        return [self._command(LOOK_PRIMITIVE, {})]

    def on_status(self, status: PrimitiveStatus) -> list[Out]:
        return self._step(self.driver.on_status(status))

    def on_cues(self, cues: VisionCues) -> list[Out]:
        pending = self.driver.pending
        if pending is not None and cues.command_seq == pending.seq:
            self._flows.append(np.asarray(cues.flow_px, dtype=np.float64))
        return self._step(self.driver.on_cues(cues))

    # --- the episode --------------------------------------------------------------------
    def _command(self, primitive: str, params: dict[str, float]) -> PrimitiveCommand:
        self._flows = []
        return self.driver.command(primitive, params)

    def _random_primitive(self) -> PrimitiveCommand:
        name = sorted(self.specs)[int(self.rng.integers(len(self.specs)))]
        spec = self.specs[name]
        self._params = self.rng.uniform(0.0, 1.0, len(spec.params))
        return self._command(name, scaled(spec, self._params))

    def _step(self, finished: Finished | None) -> list[Out]:
        request = self.request
        if finished is None or request is None:
            return []
        clean = finished.status.state == "done" and not finished.status.reason
        if not clean or finished.cues is None:
            self.request, self._before = None, None
            return [self._report(request, f"stopped: {finished.status.state}", finished=False)]
        if request.task == "calibrate":
            self.request = None
            return [self._calibrate(request, finished.cues)]
        if finished.primitive in self.specs:
            self._record(finished.primitive, finished.cues)
            self.done += 1
        self._before = finished.cues
        if self.done >= request.max_actions:
            self.request = None
            return [self._report(request, "episode done")]
        return [self._random_primitive()]

    def _record(self, primitive: str, after: VisionCues) -> None:
        before, params = self._before, self._params
        if before is None or params is None:
            return
        a = [float(v) for v in params]
        labels, height = self.receiver_labels, self.image_size_px[1]
        blobs_after = receiver_blobs_px(after, labels, height)
        stayed = static_blobs_px(receiver_blobs_px(before, labels, height), blobs_after)
        for centre in blobs_after:
            self.dataset.append(
                {"kind": "receiver_blob", "r_px": list(centre), "static": centre in stayed}
            )
        seen = {
            "ball": (ball_px(before), ball_px(after)),
            # What this primitive left in place is the robot itself, not the receiver.
            "receiver": (
                receiver_px(before, labels, height, OwnBody(np.array(stayed))),
                receiver_px(after, labels, height, OwnBody(np.array(stayed))),
            ),
        }
        for name, (r0, r1) in seen.items():
            if r0 is not None and r1 is not None:
                self.dataset.append(
                    {
                        "kind": "sample",
                        "object": name,
                        "primitive": primitive,
                        "a": a,
                        "r_px": r0.tolist(),
                        "dr_px": (r1 - r0).tolist(),
                    }
                )
        if self._flows:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # a window never matched: NaN
                flow = np.nanmean(np.array(self._flows), axis=0)
            self.dataset.append(
                {
                    "kind": "static_flow",
                    "primitive": primitive,
                    "a": a,
                    "flow_px": flow.tolist(),
                }
            )

    def _calibrate(self, request: TaskRequest, cues: VisionCues) -> TaskReport:
        ball = ball_px(cues)
        if ball is None:
            return self._report(request, "calibrate: ball not seen", finished=False)
        self.dataset.append({"kind": "kick_target", "r_px": ball.tolist()})
        return self._report(request, f"kick target at {ball.round(1).tolist()} px")

    def _report(self, request: TaskRequest, reason: str, finished: bool = True) -> TaskReport:
        return request.report(reason, self.done, finished)

    # --- training -----------------------------------------------------------------------
    def train(self, seed: int = 0) -> Trained:
        """Maps and static flows from every record so far."""
        records = self.dataset.records()
        kicks = np.array([r["r_px"] for r in records if r["kind"] == "kick_target"])
        blobs = [r for r in records if r["kind"] == "receiver_blob"]
        centres = np.array([r["r_px"] for r in blobs]).reshape(-1, 2)
        walked = sum(r["kind"] == "static_flow" for r in records)
        own = own_body_px(centres, np.array([r["static"] for r in blobs]), walked)
        maps = train_maps(
            samples_of(records),
            sorted(self.specs),
            self.image_size_px,
            kicks.reshape(-1, 2),
            seed=seed,
            own_px=own,
            steps=self.train_steps,
        )
        return Trained(maps, static_flow_of(records))
