"""The reactive planner as Python ran it before the core (src/core/planner.cpp) replaced it
(control/planner.py states every rule): the reference the core is compared with."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from parasafe.contact.chain import chain_hypotheses
from parasafe.contact.classify import Classification, Classifier
from parasafe.contact.elbow_opening import LEVERS, MAX_HALVINGS, PATH_SAMPLES, Margins, within
from parasafe.contact.features import contact_features
from parasafe.contact.line_of_action import retraction_target
from parasafe.control.modes import Mode
from parasafe.control.planner import PlannerEvents
from parasafe.control.settings import QuasiStaticSettings, ReactionSettings, Strategy, SupervisorSettings
from parasafe.control.trajectory import PlannedTrajectory, hold, plan_reaction, return_on_line
from parasafe.errors import InputError
from parasafe.model.robot import ModelState, Robot
from reference.detection import Detection
from reference.impedance import StiffnessSchedule
from reference.reactions import (
    ReactionContext,
    ReactionPlan,
    ReactionStrategy,
    elbow_opening_plan,
    make_strategy,
    motor_limited,
)

_SQUEEZE = QuasiStaticSettings()


_SQUEEZE = QuasiStaticSettings()


@dataclass
class PlannerOutput:
    x_d: np.ndarray
    xd_d: np.ndarray
    xdd_d: np.ndarray
    zero_g: bool
    K: np.ndarray
    settle_s: float = 0.0  # zero-g: the settling time constant to apply this cycle (0: none)


class ReactivePlanner:
    def __init__(
        self,
        robot: Robot,
        task: PlannedTrajectory,
        K_task: np.ndarray,
        settings: ReactionSettings = ReactionSettings(),
        classifier: Classifier | None = None,
        margins: Margins | None = None,
        squeeze_lever: float = _SQUEEZE.lever_m,
        squeeze_distance: float = _SQUEEZE.max_distance_m,
        rest_floor_Nm: float = _SQUEEZE.rest_torque_Nm,
    ):
        self.strategy: ReactionStrategy = make_strategy(settings.strategy)
        margins = SupervisorSettings().margins() if margins is None else margins
        # the supervisor's limits, which a reaction stays inside, and the elbow-opening step's bounds
        self.margins = replace(
            margins,
            step_length_max=settings.elbow_opening_step_max,
            step_rotation_max=settings.elbow_opening_rotation_max,
        )
        # m, where the quasi-static path reads its threshold; the release notes state the torque over
        # the whole stretch an object may touch instead (contact.elbow_opening.LEVERS)
        self.squeeze_lever_m = squeeze_lever
        # m, a wrench whose line of action passes this close to C_i is chain i's (control.squeeze)
        self.squeeze_distance_m = squeeze_distance
        self.rest_floor_Nm = rest_floor_Nm  # Nm, the squeeze path's at-rest floor (the probe's reference)
        if self.strategy.needs_chain and classifier is None:
            raise InputError(
                f"strategy {settings.strategy!r} needs a classifier (an FNN model or the scenario oracle) for the chain"
            )
        self.robot = robot
        self.task = task
        self.settings = settings
        self.classifier = classifier
        self.K_task = np.array(K_task, float)
        self.stiffness = StiffnessSchedule(self.K_task)
        self.mode = Mode.TASK
        self.trajectory: PlannedTrajectory = task
        self.events = PlannerEvents()
        self._squeeze_seen: int | None = None  # the chain last seen loaded (control.squeeze)
        self._squeeze_suspect: int | None = None  # a chain the transient path saw pushed open
        self._clamped: int | None = None  # the chain a reaction or a release opened (the at-rest floor's)
        self._seen_N = 0.0  # N, what this cycle's estimate shows of the force on the person (_seen)
        self._eps_N = 0.0  # N, this cycle's largest translational eps_r (the model error it allows for)
        self._eps_held = (0.0, 0.0)  # (N, s): _eps_N held at its peak over the estimator's lag, and when
        # the reaction being watched: (from when on, s; the seen force at its start, N; eps_r then, N)
        self._watch: tuple[float, float, float] | None = None
        self._stopped = False  # braking after a reaction pressed harder (then zero-g)
        self._braking_back = False  # the reaction's first part: back on the line of the motion
        self._decided: tuple[int | None, bool] = (None, False)  # the detection's chain, and if a squeeze
        # the at-rest probe: (chain, its turn's start, the opening torques read over its second half)
        self._probe: tuple[int, float, list[float]] | None = None
        self._probed_free: set[int] = set()  # chains a probe found free at this rest

    def desired(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(x_d, xd_d, xdd_d) of the trajectory being followed at t (before this cycle's decision)."""
        return self.trajectory.at(t)

    # ------------------------------------------------------------------
    def step(self, t: float, F_hat: np.ndarray, det: Detection, st: ModelState) -> PlannerOutput:
        s, ev = self.settings, self.events
        if det.detected and ev.detection_s is None:
            ev.detection_s = t
            ev.detection_path = "transient" if det.transient else "quasi_static"
        self._seen_N = self._seen(F_hat, det)
        self._eps_N = float(np.max(det.eps_r[:2]))
        held, t_held = self._eps_held
        hold = s.press_hold_s
        decay = math.exp(-(t - t_held) / hold) if hold > 0.0 and t >= t_held else 0.0
        self._eps_held = (max(self._eps_N, held * decay), t)
        if self.strategy.reacts:
            if self.mode != Mode.ZERO_G and det.gross and self._reaction_has_acted(t, F_hat, st):  # lines 1-3
                self._enter_zero_g(t, st, "eps_g exceeded")
            elif self.mode == Mode.TASK and det.detected:  # lines 4-21
                self._react(t, F_hat, st, det)
            elif self.mode == Mode.REACTION and (chain := self._corrected_chain(F_hat, det, st)) is not None:
                self._correct(t, F_hat, st, det, chain)  # the closed loop corrects the classifiers
            elif self.mode == Mode.REACTION and self._pressing_harder(t, F_hat, st):
                self._stop(t, st)  # a reaction never presses harder
            elif self.mode == Mode.REACTION and self._braking_back and t >= self.trajectory.end_time:
                self._braking_back = False
                self._plan_at_rest(t, F_hat, st, det)
            elif self.mode == Mode.REACTION and self._stopped and np.all(np.abs(st.xd) < s.rest_speed):
                self._stopped = False  # braked: yield to what is left (never hold a person pressed)
                self._enter_zero_g(t, st, "stopped after pressing harder: yield")
            elif (
                self.mode in (Mode.TASK, Mode.REACTION)
                and t >= self.trajectory.end_time + s.release_settle_s
                and ev.releases < s.max_releases
                and np.all(np.abs(st.xd) < s.rest_speed)
                and (loaded := self._loaded_chain(det) or self._above_floor(det, self._clamped)) is not None
            ):  # never a trapped hand: holding still (the task or a reaction has ended) with a loaded elbow
                # the floor alone, after a task, is probed first (the drives' static friction reads as it)
                floor_only = self.mode == Mode.TASK and self._loaded_chain(det) is None and ev.detection_s is None
                if not (floor_only and self._start_probe(t, st, loaded)):
                    self._release_at_rest(t, F_hat, st, det, loaded)
            elif self.mode == Mode.TASK and self._probe is not None:
                self._end_probe(t, F_hat, st, det)
            elif self.mode == Mode.REACTION and det.detected and t >= self.trajectory.end_time + s.persist_s:
                self._enter_zero_g(t, st, "contact persists after the reaction")
            elif self.mode == Mode.ZERO_G and ev.releases < s.max_releases and np.all(np.abs(st.xd) < s.rest_speed):
                # zero-g at rest after a squeeze: the drives' friction may hold it (the paper's Fig. 8b
                # zero-g never released its clamping), and a squeeze held by friction is invisible to
                # the motor torques: open the elbow last seen loaded once it is at rest
                chain = self._loaded_chain(det) or self._squeeze_suspect or self._above_floor(det, self._clamped)
                if chain is not None:
                    self._squeeze_seen = self._squeeze_suspect = None
                    self._release(t, F_hat, st, det, chain)
        if self.mode != Mode.TASK:
            self._probe = None
        # the chain last seen loaded, until its elbow torque is back below the squeeze's onset level at
        # rest (the threshold itself rises while a reaction accelerates); in zero-g the motors no longer
        # show a squeeze the drives' friction holds, so only a reading under power clears it
        if det.quasi_static:
            self._squeeze_seen = det.chain
        elif det.transient:
            # a fast estimator's transient path fires before the quasi-static path does (the IMU
            # fusion: at a first touch, or an 8 N squeeze): the chain whose elbow the wrench pushes
            # open, consistently, is remembered for zero-g at rest (see above), where a squeeze that
            # builds afterwards can stay below both paths (measured: 3 N left at 0.4 m/s)
            self._squeeze_suspect = self._suspected_chain(F_hat, st) or self._squeeze_suspect
        elif self._squeeze_seen is not None and self.mode != Mode.ZERO_G and det.squeeze is not None:
            # seen free only at rest: while a reaction moves fast the estimate is its dynamics' error
            if det.squeeze.free[self._squeeze_seen - 1] and np.all(np.abs(st.xd) < s.rest_speed):
                self._squeeze_seen = None
        if self.mode == Mode.ZERO_G:
            z = np.zeros(3)
            settle = 0.0 if det.detected else s.zero_g_settle_s
            return PlannerOutput(st.x.copy(), z, z.copy(), True, self.stiffness.at(t), settle)
        x_d, xd_d, xdd_d = self.trajectory.at(t)  # lines 21 / 23
        return PlannerOutput(x_d, xd_d, xdd_d, False, self.stiffness.at(t))

    def _reaction_has_acted(self, t: float, F_hat: np.ndarray, st: ModelState) -> bool:
        """Zero-g (Algorithm 1, lines 1-3) presumes that "the previously initiated reaction is
        disadvantageous". That can only be judged once the reaction has acted: it has run for
        ``eps_g_grace_s``, and it has stopped the robot moving into the contact (the platform's
        velocity along the estimated force, which points away from the contact, is no longer
        negative). Before that a large force is the impact itself, and zero-g would let the
        robot's momentum run on into the person where braking is what helps (measured: a held
        lower arm met at 1.5 m/s needs 4.5 cm to brake; in zero-g the platform coasted into it
        three more times). The paper's observer (a 50 ms lag) crosses eps_r long before eps_g,
        so the paper never met the case; ``eps_g_grace_s = 0`` is its behaviour."""
        grace = self.settings.eps_g_grace_s
        if grace <= 0.0:
            return True
        started = self.events.reaction_start_s
        if self.mode != Mode.REACTION or started is None or t - started < grace:
            return False
        f = np.asarray(F_hat[:2], float)
        n = float(np.hypot(f[0], f[1]))
        return n < 1e-9 or float(st.xd[:2] @ f) / n >= -self.settings.rest_speed

    def _seen(self, F_hat: np.ndarray, det: Detection) -> float:
        """N, what the controller sees of the force on the person: the larger of |f^| and the squeeze a
        loaded elbow means at the quasi-static path's lever (a squeeze shows only 25-45 % of itself in
        F^; the path's own threshold, raised while the motion accelerates, and dwell say which elbow
        readings are a squeeze: control.squeeze)."""
        seen = float(np.hypot(F_hat[0], F_hat[1]))
        return max(seen, det.squeeze.squeeze_N) if det.squeeze is not None else seen

    def _pressing_harder(self, t: float, F_hat: np.ndarray, st: ModelState) -> bool:
        """A reaction never presses harder: once it has acted (``eps_g_grace_s``, as for zero-g: the
        approach before it is what braking explains), what the controller sees of the force on the
        person (``_seen``) has risen beyond ``press_factor`` x its value at the reaction's start +
        ``press_allowance_N`` + eps_r's growth since, and the robot is moving into the contact
        (``_into_contact``: the robot does work on the person). A force that rises while the robot
        moves away is the person's push, or the estimate's lag, not the reaction's."""
        if self._watch is None or self.settings.press_factor == 0:
            return False
        since, ref, eps0 = self._watch
        s = self.settings
        # what the model error adds to the estimate while the reaction accelerates: the growth of the
        # detector's own eps_r since the start (control.settings.ThresholdSettings)
        # (held at its peak over the estimator's lag: ReactionSettings.press_hold_s)
        allowed = s.press_factor * ref + s.press_allowance_N + max(self._eps_held[0] - eps0, 0.0)
        if t < since or self._seen_N <= allowed:
            return False
        if not self._into_contact(F_hat, st):
            return False
        ev = self.events
        ev.pressed_harder_s = t if ev.pressed_harder_s is None else ev.pressed_harder_s
        ev.pressed_seen_N, ev.pressed_allowed_N = self._seen_N, allowed
        return True

    def _into_contact(self, F_hat: np.ndarray, st: ModelState) -> bool:
        """The robot moves into the contact: the contact's power on the robot, xd . F^ (W), is below what
        the press allowance's force does at rest speed (the robot does work on the person)."""
        s = self.settings
        return float(np.dot(st.xd, F_hat)) < -s.rest_speed * s.press_allowance_N

    def _stop(self, t: float, st: ModelState) -> None:
        """The reaction pressed harder: stop it, braking from the measured state to the pose measured now
        (hold where it is). Braking is the one answer that takes the robot's momentum out of the contact
        at once: zero-g lets it coast on into the person (control.planner, eps_g_grace_s), and reversing
        retraces the path back into the squeeze the reaction was meant to end. Once below ``rest_speed``
        it yields in zero-g (step), where the rules for zero-g at rest release what friction holds with an
        elbow opening (itself watched the same way)."""
        ev = self.events
        ev.press_stops += 1
        ev.reactions += (Strategy.HOLD,)
        ev.notes.append(
            f"{t:.3f} s: the reaction pressed harder ({ev.pressed_seen_N:.1f} N seen, {ev.pressed_allowed_N:.1f} N "
            "allowed): stopped"
        )
        target = st.x.copy()
        limits = motor_limited(self.settings.limits, st, self.robot.params.torque_limit, self.settings.torque_margin)
        self.trajectory = plan_reaction(st.x.copy(), st.xd.copy(), np.zeros(3), target, limits, t0=t)
        self.events.target = target
        self._braking_back = False
        self._watch = None  # the stop brakes: what it adds is the approach braking explains
        self._stopped = True

    def _corrected_chain(self, F_hat: np.ndarray, det: Detection, st: ModelState) -> int | None:
        """The chain the quasi-static path finds loaded during a reaction Algorithm 1 decided otherwise
        (a "collision", or a clamping of another chain), while that reaction moves the robot into the
        contact (``_into_contact``): a squeeze the reaction does not relieve. A link-2 collision that
        pushes the elbow open can load it too (control.squeeze), but its retraction moves away
        (link2_collision_chain3_0.4 with auto: loaded 25 ms into the retraction, moving off the contact).
        None if it agrees, or once corrected: the clamping reaction it starts is then watched and
        released as any other."""
        ev = self.events
        if ev.decided_as is None or ev.corrected_s is not None or not det.quasi_static or det.chain is None:
            return None
        if ev.decided_as == "clamping" and ev.decided_chain == det.chain:
            return None
        return det.chain if self._into_contact(F_hat, st) else None

    def _correct(self, t: float, F_hat: np.ndarray, st: ModelState, det: Detection, chain: int) -> None:
        """The closed loop corrects the classifiers: the squeeze path names chain ``chain`` during a
        reaction decided otherwise (``_corrected_chain``), so it is a clamping of that chain; switch to
        its clamping reaction (the elbow opening, ``control.reactions.elbow_opening_plan``) from the
        measured state."""
        ev = self.events
        was = "a collision" if ev.decided_as == "collision" else f"chain {ev.decided_chain}'s clamping"
        ev.corrected_s, ev.decided_as, ev.decided_chain, ev.squeeze_chain = t, "clamping", chain, chain
        self._clamped = chain  # the at-rest floor now watches the chain found clamped
        ctx = self._context(t, F_hat, st, det, ev.classification)
        plan = elbow_opening_plan(ctx, chain)
        ev.notes += plan.notes
        ev.notes.append(f"{t:.3f} s: chain {chain}'s elbow loaded while reacting to {was}: chain {chain}'s clamping")
        if plan.target is None:
            self._enter_zero_g(t, st, "no elbow opening inside the limits")
            return
        ev.reactions += (Strategy.ELBOW_OPENING,)
        self._start(t, st, plan.target, (st.x.copy(), st.xd.copy(), np.zeros(3)))

    def _suspected_chain(self, F_hat: np.ndarray, st: ModelState) -> int | None:
        """The chain whose elbow this cycle's wrench pushes open hardest among those its line of action
        passes within the quasi-static path's distance of (a contact on that chain's links, which a
        squeeze would also be: ``contact.chain``), or None."""
        hyp = chain_hypotheses(st.J_qx, F_hat)
        d, opening = hyp.distance(), hyp.opening_torque(st.q[1::3])
        near = [i for i in range(3) if d[i] <= self.squeeze_distance_m and opening[i] > 0.0]
        return 1 + max(near, key=lambda i: opening[i]) if near else None

    def _above_floor(self, det: Detection, chain: int | None) -> int | None:
        """At rest: the chain whose elbow is loaded above the floor (``QuasiStaticSettings.rest_squeeze_N``)
        with the largest opening torque, or None. Once the robot has reacted only ``chain`` counts (the
        one it found clamped and opened; None: none): after a reaction's fast motion the estimate's
        dynamic error decays slower than at a task's end (measured: 0.57 Nm on an unloaded chain
        0.2 s after an elbow opening, and its opening pressed the released hand again with 25 N)."""
        sq = det.squeeze
        if sq is None or not np.any(sq.above_floor):
            return None
        if self.mode != Mode.TASK:
            return chain if chain is not None and sq.above_floor[chain - 1] else None
        free = np.array([i + 1 in self._probed_free for i in range(3)])
        candidates = np.asarray(sq.above_floor) & ~free
        if not np.any(candidates):
            return None  # every chain above the floor was found free by a probe
        return 1 + int(np.argmax(np.where(candidates, sq.opening_torque, -np.inf)))

    def _release_at_rest(self, t: float, F_hat: np.ndarray, st: ModelState, det: Detection, chain: int) -> None:
        """Never a trapped hand: release chain ``chain``'s elbow while holding still (the detection at
        rest if nothing else detected it)."""
        if self.events.detection_s is None:
            self.events.detection_s, self.events.detection_path = t, "at_rest"
        self._release(t, F_hat, st, det, chain)

    def _probe_motion(self, t: float, p0: np.ndarray, target: np.ndarray) -> PlannedTrajectory | None:
        """The probe's turn: the reaction's limits with the rotation at most ``rest_probe_speed`` and
        ``rest_probe_acceleration``."""
        s = self.settings
        lim = s.limits
        v = (*lim.velocity[:2], min(lim.velocity[2], s.rest_probe_speed))
        a = (*lim.acceleration[:2], min(lim.acceleration[2], s.rest_probe_acceleration))
        try:
            return plan_reaction(p0, np.zeros(3), np.zeros(3), target, replace(lim, velocity=v, acceleration=a), t0=t)
        except InputError:
            return None

    def _start_probe(self, t: float, st: ModelState, chain: int) -> bool:
        """Turn the platform by ``rest_probe_angle`` about chain ``chain``'s coupling joint (that
        chain's links stay still, the other drives slide); False where no turn fits the limits."""
        angle = self.settings.rest_probe_angle
        if not angle > 0.0:
            return False
        C = np.asarray(st.chains.C)[chain - 1]
        p0 = self.trajectory.at(t)[0]
        for d in (angle, -angle):
            c, s = math.cos(d), math.sin(d)
            r = p0[:2] - C
            target = np.array([C[0] + c * r[0] - s * r[1], C[1] + s * r[0] + c * r[1], p0[2] + d])
            if not self._path_inside(p0, target):
                continue
            turn = self._probe_motion(t, p0, target)
            if turn is None:
                continue
            self.trajectory = turn
            self._probe = (chain, t, [])
            self.events.rest_probes += 1
            self.events.notes.append(
                f"{t:.3f} s: chain {chain}'s elbow above the floor ({self.rest_floor_Nm:.2f} Nm) at rest: the "
                f"platform turns {math.degrees(d):.1f} deg about chain {chain}'s coupling joint "
                "(the other drives slide)"
            )
            return True
        return False

    def _end_probe(self, t: float, F_hat: np.ndarray, st: ModelState, det: Detection) -> None:
        """Read the probed elbow over the turn's second half; at its end: released if the mean
        reading stays at or above ``rest_probe_share`` x the floor, else back to the task's goal."""
        assert self._probe is not None
        chain, t0, readings = self._probe
        end = self.trajectory.end_time
        if t >= t0 + 0.5 * (end - t0) and det.squeeze is not None:
            readings.append(float(det.squeeze.opening_torque[chain - 1]))
        if t < end:
            return
        self._probe = None
        mean = sum(readings) / len(readings) if readings else 0.0
        keep = self.settings.rest_probe_share * self.rest_floor_Nm
        if mean >= keep:
            self.events.notes.append(
                f"{t:.3f} s: the turn read chain {chain}'s elbow at {mean:.2f} Nm (>= {keep:.2f}): "
                "still loaded: a squeeze"
            )
            self._release_at_rest(t, F_hat, st, det, chain)
            return
        self.events.notes.append(
            f"{t:.3f} s: the turn read chain {chain}'s elbow at {mean:.2f} Nm (< {keep:.2f}): "
            "the drives' static friction: back to the goal"
        )
        self._probed_free.add(chain)
        self.events.rest_probes_free += 1
        p0 = self.trajectory.at(t)[0]
        back = self._probe_motion(t, p0, self.task.at(self.task.end_time)[0])
        self.trajectory = back if back is not None else hold(p0, t)

    def _loaded_chain(self, det: Detection) -> int | None:
        """The chain whose elbow is loaded now, or was last seen loaded and has not been seen free."""
        return det.chain if det.quasi_static else self._squeeze_seen

    def _enter_zero_g(self, t: float, st: ModelState, why: str) -> None:
        ev = self.events
        self.mode = Mode.ZERO_G
        ev.zero_g_s = t
        if not ev.reactions:
            ev.reactions = (Strategy.ZERO_G,)
            ev.reaction_start_s = t
        else:
            ev.reactions += (Strategy.ZERO_G,)
        ev.notes.append(f"{t:.3f} s: zero-g ({why})")
        self.trajectory = hold(st.x, t)
        self._braking_back = False

    def _classify(self, t: float, F_hat: np.ndarray, st: ModelState) -> Classification | None:
        """Lines 9-16: the features at detection and the classifiers' answer."""
        ev = self.events
        ev.features = contact_features(self.robot, F_hat, st.q, st.x, st.xd)
        if self.classifier is None:
            return None
        c = self.classifier.classify(ev.features)
        ev.classification, ev.classifier = c, self.classifier.name
        return c

    def _context(
        self, t: float, F_hat: np.ndarray, st: ModelState, det: Detection, classification: Classification | None
    ) -> ReactionContext:
        s = self.settings
        # a squeeze the quasi-static path found alone names its chain (the classifiers were trained on
        # estimates above eps_r); once the transient path fires, Algorithm 1's classifiers decide, and
        # a loaded elbow only names the chain of a clamping they found
        loaded = bool(det.quasi_static and det.chain is not None)
        squeeze = loaded and not det.transient
        if loaded and (squeeze or (classification is not None and classification.clamping)):
            chain = det.chain
        else:
            chain = classification.chain if classification is not None else None
        # open the elbow back to where the squeeze began, and the stated angle beyond
        closed = 0.0 if chain is None or det.squeeze is None else float(det.squeeze.closed_since_onset[chain - 1])
        return ReactionContext(
            t=t,
            F_hat=np.asarray(F_hat, float),
            st=st,
            robot=self.robot,
            task_pose=self.task.at(t)[0],
            distance=s.distance,
            opening_angle=s.opening_angle,
            classification=classification,
            chain=chain,
            squeeze=squeeze,
            elbow_opening_angle=min(s.elbow_opening_angle + closed, s.elbow_opening_max),
            clearance=s.clearance,
            margins=self.margins,
        )

    def _react(self, t: float, F_hat: np.ndarray, st: ModelState, det: Detection) -> None:
        ev = self.events
        classification = self._classify(t, F_hat, st) if self.strategy.needs_chain else None
        ctx = self._context(t, F_hat, st, det, classification)
        self._decided = (ctx.chain, ctx.squeeze)  # kept by the plan at rest after the brake back
        if ctx.squeeze:
            ev.squeeze_chain = ctx.chain
        if ctx.squeeze or (classification is not None and classification.clamping):
            self._clamped = ctx.chain
        if self.strategy.needs_chain:
            clamping = ctx.squeeze or (classification is not None and classification.clamping)
            ev.decided_as = "clamping" if clamping else "collision"
            ev.decided_chain = ctx.chain if clamping else None
        plan: ReactionPlan = self.strategy.plan(ctx)
        ev.notes += plan.notes
        # moving, every strategy but zero-g brakes back first (a plan with no step plans again at rest)
        moving = not np.all(np.abs(st.xd) < self.settings.rest_speed)
        brake = self.settings.brake_back and moving and self.settings.strategy != Strategy.ZERO_G
        if plan.target is None and not brake:  # zero-g
            self._enter_zero_g(t, st, f"strategy {self.strategy.name}")
            return
        # line 5: softer translational stiffness (blended, see impedance.StiffnessSchedule)
        K = self.stiffness.target
        K[:2] = self.settings.stiffness
        self.stiffness.set(K, t)
        ev.reaction_start_s = t
        if brake and self._brake_back(t, st, self.task.at(t)):
            ev.reactions = (Strategy.BRAKE_BACK,)
            return
        if plan.target is None:  # no line to brake on
            self._enter_zero_g(t, st, f"strategy {self.strategy.name}")
            return
        self._start(t, st, plan.target, self.task.at(t))
        ev.reactions = (plan.name,)

    def _brake_back(self, t: float, st: ModelState, desired: tuple[np.ndarray, np.ndarray, np.ndarray]) -> bool:
        """The reaction's first part: on the line of the motion back to the pose of the detection.
        False when there is no line to brake on (the reaction is then planned from the moving state)."""
        s = self.settings
        p0, v0, a0 = self._start_state(st, desired)
        limits = motor_limited(s.limits, st, self.robot.params.torque_limit, s.torque_margin, v0)
        back = return_on_line(p0, v0, a0, limits, t0=t, return_share=s.return_share)
        if back is None:
            return False
        self.trajectory, self.mode, self._braking_back = back, Mode.REACTION, True
        self.events.target = p0
        self._watch, self._stopped = None, False  # not watched: the brake back is the stop and the reverse
        return True

    def _plan_at_rest(self, t: float, F_hat: np.ndarray, st: ModelState, det: Detection) -> None:
        """The brake back has ended: while the contact still shows, the strategy plans from rest with
        the estimate now and the detection's decision; a plan along F^ (and no plan) retraces the
        task's path instead (or holds, where no retrace fits)."""
        ev = self.events
        shows = det.quasi_static or abs(F_hat[0]) >= det.eps_r[0] or abs(F_hat[1]) >= det.eps_r[1]
        seen = "the contact still shows" if shows else "the contact no longer shows"
        ev.notes.append(
            f"{t:.3f} s: braked back to the pose of the detection ({self._seen_N:.1f} N seen, {seen}): the reaction "
            "planned from rest"
        )
        p0 = self.trajectory.at(t)[0]
        rest = (p0, np.zeros(3), np.zeros(3))
        plan: ReactionPlan | None = None
        if shows:
            ctx = self._context(t, F_hat, st, det, ev.classification)
            ctx = replace(ctx, chain=self._decided[0], squeeze=self._decided[1])
            plan = self.strategy.plan(ctx)
            ev.notes += plan.notes
        along_F = plan is not None and plan.name in (Strategy.RETRACTION, Strategy.RETRACTION_STRUCTURE_OPENING)
        if plan is None or (plan.target is not None and along_F):
            target = self._retrace_target(st)
            if target is None:
                ev.reactions += (Strategy.HOLD,)
                self.trajectory = hold(p0, t)
                return
            ev.reactions += (Strategy.RETRACE,)
            ev.notes.append(f"{t:.3f} s: retraces its path by {np.hypot(*(target[:2] - st.x[:2])) * 1e3:.0f} mm")
            self._start(t, st, target, rest, self.settings.return_share)  # a move away after the stop
            return
        if plan.target is None:
            self._enter_zero_g(t, st, f"strategy {self.strategy.name}")
            return
        ev.reactions += (plan.name,)
        self._start(t, st, plan.target, rest)

    def _retrace_target(self, st: ModelState) -> np.ndarray | None:
        """The task's pose the retraction distance back along its path from the detection (or its
        start), halved until the straight path from here stays inside the limits with room."""
        t_det = self.events.reaction_start_s
        p_det = self.task.at(t_det)[0]
        d = self.settings.distance
        for _ in range(MAX_HALVINGS + 1):
            target = self._task_back(t_det, p_det, d)
            if np.hypot(*(target[:2] - st.x[:2])) > 0.0 and self._path_inside(st.x, target):
                return target
            d *= 0.5
        return None

    def _task_back(self, t_det: float, p_det: np.ndarray, d: float) -> np.ndarray:
        def back(tb: float) -> float:
            p = self.task.at(tb)[0]
            return float(np.hypot(p[0] - p_det[0], p[1] - p_det[1]))

        lo, hi = self.task.start_time, t_det
        if not hi > lo or back(lo) <= d:
            return self.task.at(lo)[0]
        for _ in range(48):  # bisection on time: back(lo) > d >= back(hi)
            mid = 0.5 * (lo + hi)
            if back(mid) > d:
                lo = mid
            else:
                hi = mid
        return self.task.at(hi)[0]

    def _path_inside(self, x: np.ndarray, target: np.ndarray) -> bool:
        room = self.margins.with_room()
        path = (x + s * (target - x) for s in np.linspace(1.0, 1.0 / PATH_SAMPLES, PATH_SAMPLES))
        return all(within(self.robot, p, room) is None for p in path)

    def _start_state(self, st: ModelState, desired: tuple[np.ndarray, np.ndarray, np.ndarray]) -> tuple:
        """The state a reaction starts from: ``desired`` (the paper) or the measured one (``start_from``)."""
        if self.settings.start_from == "desired":
            return desired
        return st.x.copy(), st.xd.copy(), np.zeros(3)

    def _start(
        self,
        t: float,
        st: ModelState,
        target: np.ndarray,
        desired: tuple[np.ndarray, np.ndarray, np.ndarray],
        margin_share: float = 1.0,
    ) -> None:
        """The reaction trajectory to the plan's ``target`` (line 21), from the ``desired`` state (the
        paper) or the measured one (``start_from``)."""
        s = self.settings
        p0, v0, a0 = self._start_state(st, desired)
        margin = margin_share * s.torque_margin
        limits = motor_limited(s.limits, st, self.robot.params.torque_limit, margin, target - p0)
        self.trajectory = plan_reaction(p0, v0, a0, target, limits, t0=t)  # line 21
        self.mode = Mode.REACTION
        self.events.target = target
        self._braking_back = False
        self._watch_from(t, st)

    def _watch_from(self, t: float, st: ModelState) -> None:
        # a reaction never presses harder: watched from its start, or once it has braked an approach
        s = self.settings
        moving = not np.all(np.abs(st.xd) < s.rest_speed)
        self._watch = (t + (s.eps_g_grace_s if moving else 0.0), self._seen_N, self._eps_N)
        self._stopped = False

    def _release(self, t: float, F_hat: np.ndarray, st: ModelState, det: Detection, chain: int) -> None:
        """The robot holds still and chain ``chain``'s elbow is loaded: open it (never a trapped hand).
        No elbow-opening step inside the limits: the robot yields to the squeeze instead
        (``_yield_target``); only when no such step fits either does it go to zero-g."""
        ev = self.events
        ev.releases += 1
        ev.release_s = t if ev.release_s is None else ev.release_s
        self._clamped = chain
        ctx = self._context(t, F_hat, st, det, ev.classification)
        plan = elbow_opening_plan(ctx, chain)
        ev.notes += plan.notes
        torque = float(det.squeeze.opening_torque[chain - 1]) if det.squeeze is not None else float("nan")
        near, far = min(LEVERS), max(LEVERS)
        ev.notes.append(
            f"{t:.3f} s: chain {chain}'s elbow loaded while holding ({torque:.2f} Nm: {torque / far:.1f}-"
            f"{torque / near:.1f} N at {far * 100:.0f}-{near * 100:.0f} cm): released"
        )
        target, name = plan.target, Strategy.ELBOW_OPENING
        if target is None:
            target, name = self._yield_target(ctx), Strategy.RETRACTION
            ev.notes.append(
                f"{t:.3f} s: "
                + ("no yielding step inside the limits" if target is None else "yields to the squeeze instead")
            )
        if target is None:  # zero-g
            if self.mode != Mode.ZERO_G:
                self._enter_zero_g(t, st, "no elbow opening inside the limits")
            return
        ev.reactions += (name,)
        desired = self.trajectory.at(t) if self.mode == Mode.REACTION else (st.x.copy(), np.zeros(3), np.zeros(3))
        self._start(t, st, target, desired)

    def _yield_target(self, ctx: ReactionContext) -> np.ndarray | None:
        """The fallback of a release without an elbow-opening step: the platform gives way to the
        squeeze along the estimated force F^ (eq. 15's retraction), by the retraction distance
        ``distance``, the orientation held: a motion dx with F^ . dx > 0 takes energy out of the
        springs that push (the object's pads and the arm holding it), so it unloads the squeeze to
        first order wherever the object sits. Halved until the straight path stays inside the limits
        with room (as the elbow opening's), at most ``MAX_HALVINGS`` times; None if none fits."""
        x = ctx.st.x
        d = self.settings.distance
        for _ in range(MAX_HALVINGS + 1):
            target = np.array([*retraction_target(x, ctx.F_hat, d), x[2]])
            if np.linalg.norm(target[:2] - x[:2]) > 0.0 and self._path_inside(x, target):
                return target
            d *= 0.5
        return None
