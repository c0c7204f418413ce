"""The primitive selector (pass paper §3.1, eqs. 8–12): module request + cues + maps → primitive.

Pure core, no I/O. For ``approach``, on the cues of the last frame of the finished primitive:

* s_ball = kicking position − r_ball; s_re = (image centre column − r_re,x, 0)   (desired flows)
* n_step = ‖s_ball‖ / Δr_max (eq. 8), counted step by step along the image path from r_ball
  to the kicking position with the Δr_max experienced near each point (a far ball moves a pixel
  a stride, one at the feet several), s̃_ball = s_ball / n_step (eq. 9)
* the SOM node nearest to (r_ball, s̃_ball) and its map neighbours give the candidates m_ij
  (g_m, eq. 10)
* a^i = g_p^i(r_ball, s̃_ball), clamped to the parameter ranges (eq. 11)
* V(m_i) = ‖s̃_ball − f^i(r_ball, a^i)‖ + k/n_step ‖s_re − n_step f^i(r_re, a^i)‖,
  P = argmin V (eq. 12), V scored at g_p^i's a^i and, near the ball (n_step ≤ 2), at a 3×3 grid
  of parameters too, the lowest kept
* farther out (n_step > 2), eq. 12 counts steps instead of pixels, each term in units of
  ‖s̃_ball‖ (the pixels a step of the plan gives): the ball's steps left after the primitive
  (eq. 8 from r_ball + f^i(r_ball, a^i)) plus one, less n_step, and k_far times the steps of
  Δr_max the receiver's misalignment grows by (it shrinks for a turn toward it); scored at g_p^i's
  a^i and the grid

Why the steps far out: far from the ball a stride brings it a pixel or two down the image and a
turn sweeps it ten to fifteen pixels sideways, so s̃_ball (the straight image path cut into
n_step equal pieces) asks for a pixel of sideways flow a step. A turn toward a ball 35° off then
scored a dozen pixels of "error" in both terms, g_p^i answered the compromise (a 0.6 stride with
a 0.1 turn), and the robot walked a long slow curve: far balls took 28–30 primitives, where the
proportional baseline turns first and needs about 22. Counted in steps, a turn that puts the ball
where the walk is quick, and the receiver ahead, wins.

Eq. 12's receiver term is divided by n_step (``receiver_per_step``; the literal term is an
option): both terms are then pixels per step. Taken literally, n_step times any predicted
receiver drift (20 steps out, 0.5 px a step is 10 px) outweighed the ball term, so far from the
ball every turn and every long stride lost to a short side step; near the ball (n_step ≈ 1) the
two readings agree.

One reading of eq. 9 is ours: n_step is a number of steps, so it is at least 1. Taken
literally, a ball closer than Δr_max would be asked to move Δr_max — past the kicking position
on every last step. The kicking position is where this robot saw the ball when the
experimenter held it at its foot (the learner's ``calibrate`` task); of the learned ones, the
nearest to the ball when the request starts is kept for the whole approach.

A request first takes a short look (``idle``), so the first decision sees the world as it is
now, not as the last primitive left it. A missing ball is never guessed: the decision is a
``search`` for the behaviour layer; a receiver out of view drops eq. 12's receiver term (and
the arrival needs it in view). Receiver blobs where the robot sees its own knees are left out.
Two baselines share the same cues and kicking position: ``approach_random`` (random primitive
and parameters) and ``approach_proportional`` (a hand-written proportional controller).
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np
from pydantic import BaseModel, Field

from schemas.commands import RobotDescription
from schemas.cues import VisionCues
from schemas.learning import ModuleRequest, SelectorDecision
from schemas.modules import Module, Outcome
from services.models.approach_maps import ApproachMaps, scaled
from services.models.flow_correction import FlowCorrection
from services.models.kick_net import KickNet
from services.models.names import KICK_MODEL, MAPS_MODEL
from services.perception.cues import ball_px, receiver_px
from services.runtime.model_follow import Codecs
from services.selector.module import LOOK_PRIMITIVE, ModuleRunner, Out, out_of_view


class SelectorConfig(BaseModel):
    """What the selector can be tuned by; nothing here is per robot."""

    k_receiver: float = Field(default=1.0, ge=0.0, description="k of eq. 12.")
    arrive_ball_px: float = Field(
        default=4.0, gt=0.0, description="‖s_ball‖ under which the ball is at the kicking position."
    )
    arrive_receiver_px: float = Field(
        default=6.0, gt=0.0, description="|s_re| under which the receiver is straight ahead."
    )
    som_radius: int = Field(
        default=1, ge=0, description="SOM nodes around the nearest whose primitives are candidates."
    )
    all_near: bool = Field(
        default=True,
        description="Within grid_within_steps every primitive is a candidate, not only g_m's.",
    )
    correct_in_play: bool = Field(
        default=True,
        description="Eq. 12 adds to each f^i what the robot saw its approach steps near there "
        "really do (:class:`FlowCorrection`).",
    )
    look_ahead: bool = Field(
        default=False,
        description="Within grid_within_steps eq. 12 scores where two primitives leave the "
        "ball and the receiver (the first is run), not where one leaves them.",
    )
    param_grid: int = Field(
        default=3,
        ge=0,
        description="Eq. 12 also scores every primitive at this many values per parameter.",
    )
    receiver_per_step: bool = Field(
        default=True,
        description="Eq. 12's receiver term per step, k/n_step ‖s_re − n_step f‖ (else literal).",
    )
    grid_within_steps: float = Field(
        default=2.0, ge=1.0, description="n_step up to which eq. 12 scores the grid too."
    )
    steps_beyond: float = Field(
        default=2.0,
        ge=0.0,
        description="n_step beyond which eq. 12 counts steps left instead of pixels (0: never).",
    )
    k_far: float = Field(
        default=2.0, ge=0.0, description="k of eq. 12 where it counts steps (the receiver's)."
    )
    """Of 1 and 2, 2: at 1 the ball's steps outweighed the receiver's and hoap1 reached the ball
    with the partner 17° and 34° off (seed 0's maps, its 20 placements); on 30 placements of
    another seed (7) 1 gave hoap1 0.93 and hoap2 0.90, 2 gave 0.97 and 0.97."""
    remember_partner: bool = Field(
        default=True,
        description="Within grid_within_steps, a partner out of view counts in eq. 12 where it "
        "was last seen (on any frame), so the robot turns about the ball towards it; arrival "
        "still needs it seen.",
    )
    arrive_within_kick_aim: bool = Field(
        default=False,
        description="Arrive with the ball in place and the receiver anywhere the kick net "
        "learned to aim (the kick aims; the pass), not only straight ahead; with the ball in "
        "place and the receiver out of view, end (partner_lost) so the robot turns to find it.",
    )
    kick_aim_margin_rad: float = Field(
        default=0.05, ge=0.0, description="How far inside the learned aims the receiver lies."
    )
    look_s: float = Field(default=0.2, gt=0.0, description="Length of the look on a new request.")
    look_first: bool = Field(default=True, description="Look before the first decision.")
    receiver_labels: list[str] = Field(
        default=["knee", "pole"],
        description="Vision labels of the receiver, in order of preference.",
    )
    proportional_gain_per_px: float = Field(
        default=0.05, gt=0.0, description="Baseline: parameter fraction per pixel of error."
    )
    proportional_far_px: float = Field(
        default=20.0, gt=0.0, description="Baseline: s_ball,y beyond which it walks and turns."
    )
    proportional_near_gain_per_px: float = Field(
        default=0.25,
        gt=0.0,
        description="Baseline, within proportional_far_px: parameter fraction per pixel (a full "
        "side step moves a ball at the feet about 4 px).",
    )
    proportional_least: float = Field(
        default=0.2, ge=0.0, le=1.0, description="Baseline, near the ball: the smallest step."
    )


def parameter_grid(values_per_param: int, count: int = 2) -> np.ndarray:
    """Every combination of ``values_per_param`` evenly spaced values in [0, 1] (none for 0)."""
    if values_per_param == 0:
        return np.zeros((0, count))
    axis = np.linspace(0.0, 1.0, values_per_param)
    return np.stack(np.meshgrid(*[axis] * count, indexing="ij"), axis=-1).reshape(-1, count)


def evaluate(
    maps: ApproachMaps,
    r_ball: np.ndarray,
    r_re: np.ndarray | None,
    target_px: np.ndarray,
    config: SelectorConfig,
    correction: FlowCorrection | None = None,
) -> tuple[dict[str, np.ndarray], dict[str, float], float]:
    """Eqs. 8–12: per candidate its best parameters a^i (in [0, 1]), V(m_i) there; and n_step.

    n_step counts steps through the local Δr_max field (:meth:`ApproachMaps.steps_to`): the
    walk's length, not the far ball's pixel a stride stretched over the whole way. V is scored
    at the inverse net's (clamped) a^i and, once n_step is within ``grid_within_steps``, at
    every row of the parameter grid (``param_grid`` values each) too, the lowest kept: near
    the ball g_p^i answers the last few pixels with a small step, too little turn to bring the
    receiver round, while f^i can tell a larger one is better. Farther out the grid's standing
    still or side steps would win on the forward nets' pixel or two of noise (hoap1: 17 of 20
    with the grid everywhere, 19 with it near).
    With the receiver out of view (still far to one side, or hidden behind the ball), eq. 12
    keeps only its ball term: the robot walks on to the ball, which turns the receiver in.

    Beyond ``steps_beyond`` (when > 0) both terms count steps, in units of ‖s̃_ball‖: the ball's
    n_step after the primitive plus one less n_step now (0 for a step that keeps to the plan,
    negative for one that puts the ball where the walk is quicker), and ``k_far`` times the
    change of the receiver's misalignment in units of Δr_max (the longest flow: a full turn).
    The grid is scored there too, so a full turn is on offer. A step on the spot (all
    parameters 0: the grid's first row, or g_p^i's answer clamped there) is never scored: it
    moves nothing, yet the forward nets give it a pixel or two of bias, and near the ball that
    pixel won again and again while nothing moved (a primitive left with nothing to score is
    no candidate).

    With ``all_near``, within ``grid_within_steps`` every primitive is a candidate: at the
    kicking position the desired flow is about nil, and the SOM nodes of nil flow hold the small
    side and back steps, never the turn that brings the receiver round. With ``look_ahead``
    there, V is the error left after the best second primitive (of the grid) or after this one
    alone, whichever is less (:func:`two_steps`): a turn that brings the receiver round sweeps
    the ball out of place by about as many pixels as it gains, which one step cannot tell from
    standing still, and a side step after it puts the ball back. With ``correction``, every
    f^i prediction adds what the robot saw its steps near there really do."""

    def predict(primitive: str, r_px: np.ndarray, a: np.ndarray) -> np.ndarray:
        flow = maps.predict_flow_px(primitive, r_px, a)
        return flow if correction is None else flow + correction.of(primitive, r_px, a)

    k, k_far = config.k_receiver, config.k_far
    s_ball = target_px - r_ball
    n_step = max(1.0, maps.steps_to(r_ball, target_px))
    desired = s_ball / n_step
    by_steps = 0.0 < config.steps_beyond < n_step
    near = n_step <= config.grid_within_steps
    grid = parameter_grid(config.param_grid)
    extra = grid[grid.any(axis=1)] if near or by_steps else np.zeros((0, 2))
    step_px = float(np.linalg.norm(desired))
    params: dict[str, np.ndarray] = {}
    values: dict[str, float] = {}
    every = config.all_near and near
    candidates = maps.learned if every else maps.candidates(r_ball, desired, config.som_radius)
    for primitive in candidates:
        inverse = np.clip(maps.params_for(primitive, r_ball, desired), 0.0, 1.0)
        tried = np.vstack([inverse, extra])
        tried = tried[tried.any(axis=1)]
        if not len(tried):
            continue
        at = np.repeat(np.atleast_2d(r_ball), len(tried), axis=0)
        flow = predict(primitive, at, tried)
        if by_steps:
            left = np.array([maps.steps_to(r_ball + f, target_px) for f in flow])
            value = step_px * (1.0 + left - n_step)
        else:
            value = np.linalg.norm(desired - flow, axis=1)
        if r_re is not None:
            s_re = np.array([maps.image_size_px[0] / 2.0 - r_re[0], 0.0])
            at_re = np.repeat(np.atleast_2d(r_re), len(tried), axis=0)
            flow_re = predict(primitive, at_re, tried)
            if by_steps:
                grown = np.abs(s_re[0] - flow_re[:, 0]) - abs(s_re[0])
                value = value + k_far * step_px * grown / maps.dr_max_px
            else:
                re_error = s_re - n_step * flow_re
                weight = k / n_step if config.receiver_per_step else k
                value = value + weight * np.linalg.norm(re_error, axis=1)
        if config.look_ahead and near:
            re_1 = None if r_re is None else r_re + flow_re
            value = two_steps(maps, r_ball + flow, re_1, target_px, k, extra)
        best = int(np.argmin(value))
        params[primitive] = tried[best]
        values[primitive] = float(value[best])
    return params, values, n_step


def two_steps(
    maps: ApproachMaps,
    ball_px: np.ndarray,
    receiver_px: np.ndarray | None,
    target_px: np.ndarray,
    k: float,
    grid: np.ndarray,
) -> np.ndarray:
    """Per row of ``ball_px`` (where a first primitive leaves the ball; the receiver likewise,
    or None out of view), ‖target − ball‖ + k |s_re| there or after the best second primitive
    at a ``grid`` row, whichever is less."""

    def error(ball: np.ndarray, receiver: np.ndarray | None) -> np.ndarray:
        value = np.linalg.norm(target_px - ball, axis=-1)
        if receiver is None:
            return value
        return value + k * np.abs(maps.image_size_px[0] / 2.0 - receiver[..., 0])

    best = error(ball_px, receiver_px)
    count, tried = len(ball_px), len(grid)
    if not tried:
        return best
    at = np.repeat(ball_px, tried, axis=0)
    params = np.tile(grid, (count, 1))
    for primitive in maps.learned:
        ball = (at + maps.predict_flow_px(primitive, at, params)).reshape(count, tried, 2)
        receiver = None
        if receiver_px is not None:
            at_re = np.repeat(receiver_px, tried, axis=0)
            flow_re = maps.predict_flow_px(primitive, at_re, params)
            receiver = (at_re + flow_re).reshape(count, tried, 2)
        best = np.minimum(best, error(ball, receiver).min(axis=1))
    return best


def no_arrival(steps: int) -> str:
    """The words of an approach's end after ``steps`` primitives without arriving."""
    return f"no arrival in {steps} steps"


class ApproachSelector(ModuleRunner[SelectorConfig]):
    """One robot's approach modules: a module at a time, one primitive at a time."""

    modules = (Module.approach, Module.approach_random, Module.approach_proportional)
    family = Module.approach
    section = "approach"
    settings = SelectorConfig
    follows: ClassVar[Codecs] = {
        MAPS_MODEL: ApproachMaps.from_bytes,
        KICK_MODEL: KickNet.from_bytes,
    }

    def setup(self, description: RobotDescription) -> None:
        self.specs = {p.name: p for p in description.primitives if p.module == "approach"}
        self.maps: ApproachMaps | None = None
        self.kick_net: KickNet | None = None
        self.target_px: np.ndarray | None = None
        self.rng = np.random.default_rng(self.seed)
        self.steps = self.max_steps = 0
        """Primitives the running approach has chosen, and how many it may (0: no limit)."""
        self.partner_px: np.ndarray | None = None
        """Where the partner was last seen, whichever module ran (:meth:`seen`)..."""
        self.partner_s = self.frame_s = -math.inf
        """... and when; the newest frame's time."""
        self.decided_s = -math.inf
        """The time of the frame the running primitive was chosen on (or the request came)."""
        self.correction = FlowCorrection()
        self.last: tuple[str, np.ndarray, np.ndarray, np.ndarray | None] | None = None
        """The running approach's last primitive: its name, a, and where the ball and the
        receiver were when it was chosen."""

    def set_model(self, name: str, model: ApproachMaps | KickNet) -> None:
        if isinstance(model, KickNet):
            self.kick_net = model
        else:
            self.maps = model
            self.correction.clear()

    # --- inputs -------------------------------------------------------------------------
    def seen(self, cues: VisionCues) -> None:
        """Any frame of the robot's: where the partner was last seen."""
        if self.maps is not None:
            seen = receiver_px(
                cues, self.config.receiver_labels, self.height_px, self.maps.own_body
            )
            if seen is not None:
                self.partner_px, self.partner_s = seen, cues.stamp_s
        self.frame_s = cues.stamp_s

    def on_request(self, request: ModuleRequest, latest: VisionCues | None = None) -> list[Out]:
        """Start an approach module (anything else stops); look first, or decide on ``latest``."""
        self.driver.cancel()
        self.module, self.target_px = None, None
        if request.module not in self.modules:
            return []
        self.module, self.last, self.decided_s = request.module, None, self.frame_s
        self.steps, self.max_steps = 0, request.max_steps
        self.rng = np.random.default_rng([self.seed, request.trial])
        if self.config.look_first or latest is None:
            return [self.driver.command(LOOK_PRIMITIVE, {"duration": self.config.look_s})]
        return self.decide(latest)

    def next(self, cues: VisionCues) -> list[Out]:
        return self.decide(cues)

    def decide(self, cues: VisionCues) -> list[Out]:
        """The next primitive for the running module on these cues, with its logged decision."""
        assert self.module is not None
        r_ball = ball_px(cues)
        if self.maps is None or len(self.maps.kick_targets_px) == 0:
            return [self._stop(Outcome.no_model, "no maps: learn first")]
        seen_re = receiver_px(cues, self.config.receiver_labels, self.height_px, self.maps.own_body)
        self._learn(r_ball, seen_re)
        r_re = seen_re if seen_re is not None else self._glimpsed()
        self.decided_s = cues.stamp_s
        if r_ball is None:
            return [self._stop(Outcome.ball_lost, out_of_view("ball"))]
        if self.target_px is None:
            targets = self.maps.kick_targets_px
            self.target_px = targets[np.argmin(np.linalg.norm(targets - r_ball, axis=1))]
        s_ball = self.target_px - r_ball
        s_re = None if r_re is None else self.width_px / 2.0 - r_re[0]
        in_place = np.linalg.norm(s_ball) <= self.config.arrive_ball_px
        if (
            in_place
            and r_re is not None
            and s_re is not None
            and (abs(s_re) <= self.config.arrive_receiver_px or self._kick_aims(r_ball, r_re))
        ):
            where = f"s_ball {s_ball.round(1).tolist()} px, s_re {s_re:.1f} px"
            return [self._stop(Outcome.arrived, f"arrived: {where}")]
        if in_place and r_re is None and self.config.arrive_within_kick_aim:
            return [self._stop(Outcome.partner_lost, out_of_view("partner"))]
        if self.max_steps and self.steps >= self.max_steps:
            return [self._stop(Outcome.no_arrival, no_arrival(self.max_steps))]
        self.steps += 1
        if self.module == Module.approach:
            weighed, how = r_re, "" if seen_re is not None else " (glimpsed)"
            if weighed is None:
                weighed, how = self._remembered(r_ball), " (remembered)"
            re = "none" if weighed is None else f"{self.width_px / 2.0 - weighed[0]:.1f}{how}"
            where = f"s_ball {s_ball.round(1).tolist()} px, s_re {re}"
            return self._approach(r_ball, weighed, where, seen_re)
        if self.module == Module.approach_random:
            return self._random()
        return self._proportional(s_ball, s_re)

    def _learn(self, r_ball: np.ndarray | None, r_re: np.ndarray | None) -> None:
        """What the last primitive did to the ball and the receiver, less what f^i said, to the
        correction (``correct_in_play``)."""
        last, maps, self.last = self.last, self.maps, None
        if last is None or maps is None or not self.config.correct_in_play:
            return
        primitive, a, *before = last
        for now, then in zip((r_ball, r_re), before, strict=True):
            if now is not None and then is not None:
                predicted = maps.predict_flow_px(primitive, then, a)[0]
                self.correction.add(primitive, then, a, now - then - predicted)

    def _glimpsed(self) -> np.ndarray | None:
        """The partner seen on a frame of the running primitive though not on its last: its
        knees come and go at the edge of what the camera resolves, so a frame or two without
        them is no turn of the robot's (``remember_partner``)."""
        glimpsed = self.config.remember_partner and self.partner_s > self.decided_s
        return self.partner_px if glimpsed else None

    def _remembered(self, r_ball: np.ndarray) -> np.ndarray | None:
        """The partner out of view, near the ball (``remember_partner``): where it was last
        seen; else None. Its side is what counts: a turn towards it brings it back in view."""
        seen, maps = self.partner_px, self.maps
        if not self.config.remember_partner or seen is None or maps is None:
            return None
        assert self.target_px is not None
        if maps.steps_to(r_ball, self.target_px) > self.config.grid_within_steps:
            return None
        return seen

    def _kick_aims(self, r_ball: np.ndarray, r_re: np.ndarray) -> bool:
        """The receiver lies where the kick net learned to aim (``arrive_within_kick_aim``)."""
        net = self.kick_net
        if not self.config.arrive_within_kick_aim or net is None:
            return False
        return net.aims_at(r_ball, r_re, self.config.kick_aim_margin_rad)

    def _emit(
        self, primitive: str, a: np.ndarray, reason: str, values: dict[str, float] | None = None
    ) -> list[Out]:
        params = scaled(self.specs[primitive], a)
        decision = SelectorDecision(
            robot=self.robot,
            module=self.module or self.family,
            candidates=sorted(values or {primitive: 0.0}),
            values=values or {},
            chosen=primitive,
            params=params,
            reason=reason,
        )
        return [decision, self.driver.command(primitive, params)]

    def _approach(
        self, r_ball: np.ndarray, r_re: np.ndarray | None, where: str, seen_re: np.ndarray | None
    ) -> list[Out]:
        """Eq. 12's choice with the receiver at ``r_re`` (seen, ``seen_re``, or remembered)."""
        assert self.maps is not None and self.target_px is not None
        correction = self.correction if self.config.correct_in_play else None
        params, values, n_step = evaluate(
            self.maps, r_ball, r_re, self.target_px, self.config, correction
        )
        if not values:
            why = "search: no primitive in the maps for this flow"
            return [self._stop(Outcome.no_candidate, why)]
        chosen = min(values, key=values.__getitem__)
        self.last = (chosen, params[chosen], r_ball, seen_re)
        return self._emit(chosen, params[chosen], f"n_step {n_step:.2f}, {where}", values)

    def _random(self) -> list[Out]:
        names = sorted(self.specs)
        name = names[int(self.rng.integers(len(names)))]
        return self._emit(name, self.rng.uniform(0.0, 1.0, len(self.specs[name].params)), "random")

    def _proportional(self, s_ball: np.ndarray, s_re: float | None) -> list[Out]:
        """Hand-written: turn toward a far ball; near it, centre it sideways, turn the receiver
        ahead, step back from a ball too close, else walk on.

        Image x grows to the right and y downwards: s_ball,y > 0 means the ball must come
        closer (walk forward); s_ball,x > 0 that it must move right (step or turn left);
        s_re > 0 that the receiver must move right (turn left). Near the ball a step moves
        it a few pixels at most, so there the gain is ``proportional_near_gain_per_px`` and no
        step is smaller than ``proportional_least``: a step too small to move the ball would
        be asked for again and again.
        """
        cfg = self.config
        where = f"s_ball {s_ball.round(1).tolist()} px"
        toward_ball = "left" if s_ball[0] > 0 else "right"
        if s_ball[1] > cfg.proportional_far_px:
            turn = cfg.proportional_gain_per_px * abs(s_ball[0])
            return self._emit(f"curve_walk_{toward_ball}", _pair(1.0, turn), f"far: {where}")

        def near(error_px: float) -> float:
            return max(cfg.proportional_least, cfg.proportional_near_gain_per_px * error_px)

        tolerance_px = cfg.arrive_ball_px / 2.0
        forward = near(s_ball[1]) if s_ball[1] > tolerance_px else 0.0
        if abs(s_ball[0]) > tolerance_px:
            side = near(abs(s_ball[0]))
            return self._emit(f"side_step_{toward_ball}", _pair(side, forward), f"side: {where}")
        if s_re is not None and abs(s_re) > cfg.arrive_receiver_px:
            toward_re = "left" if s_re > 0 else "right"
            turn = cfg.proportional_gain_per_px * abs(s_re)
            return self._emit(f"curve_walk_{toward_re}", _pair(forward, turn), f"turn: {where}")
        if s_ball[1] < -tolerance_px:
            back = near(-s_ball[1])
            return self._emit(f"back_step_{toward_ball}", _pair(back, 0.0), f"back: {where}")
        return self._emit(
            f"forward_walk_{toward_ball}", _pair(near(s_ball[1]), 0.0), f"forward: {where}"
        )


def _pair(first: float, second: float) -> np.ndarray:
    return np.clip(np.array([first, second]), 0.0, 1.0)
