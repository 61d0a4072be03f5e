"""The three motion types as training tasks: commands, phase timing and reference.

The path frame and phase themselves advance in ``puppet.control.path_frame.advance``,
the function the runtime calls too; a task only supplies what that needs (the
walking phase rate, the episodic duration). The references come from sim.reference.
"""

from __future__ import annotations

import numpy as np

from puppet.control.commands import StandCommand, WalkCommand, with_head_of
from puppet.control.phase import walk_start_phase
from puppet.robot import POLICY_DT
from sim.envs.rewards import WeightBoost


# The outer share of a command range, at either end, that an edge draw lands in.
EDGE_FRACTION = 0.25


def _uniform_commands(ctype, rng: np.random.Generator, n: int, p_default: float,
                      p_edge: float = 0.0) -> np.ndarray:
    """Uniform over the declared ranges; each entry is its default with probability p_default.

    Otherwise, with probability p_edge, the entry is drawn from the outer EDGE_FRACTION of its
    range at either end instead, so that the corners where several entries sit near their
    limits at once come more often than a uniform draw makes them."""
    lo, hi = ctype.lower(), ctype.upper()
    out = rng.uniform(lo, hi, (n, lo.size))
    if p_edge > 0.0:  # no extra draws otherwise: a run without edge draws keeps its sequence
        depth = rng.uniform(0.0, EDGE_FRACTION, (n, lo.size)) * (hi - lo)
        edge = np.where(rng.random((n, lo.size)) < 0.5, lo + depth, hi - depth)
        out = np.where(rng.random((n, lo.size)) < p_edge, edge, out)
    keep_default = rng.random((n, lo.size)) < p_default
    return np.where(keep_default, ctype.default().to_array(), out)


def _other_starts(rng: np.random.Generator, n: int, p: float) -> np.ndarray | None:
    """Which of ``n`` episodes start from the other policy's state (probability ``p``), or None
    for none. At p = 0 nothing is drawn, so a run without such starts keeps its sequence."""
    if p <= 0.0:
        return None
    mask = rng.random(n) < p
    return mask if mask.any() else None


def _histories(n: int, mask: np.ndarray, other):
    """A ControlHistory of ``n`` rows holding ``other``'s at ``mask`` (None without one)."""
    if other is None:
        return None
    from sim.handover_bank import ControlHistory

    history = ControlHistory.unset(n)
    history.put(mask, other)
    return history


class Task:
    """What the three motion types share: an episode starts from the task's own reference."""

    def start_state(self, rng, frame, phase, command):
        """The state an episode starts from (reference state initialisation): a RefState and a
        sim.handover_bank.ControlHistory, or None where the start pose counts as held. A start
        from the other policy may move its rows of ``phase`` and of ``command`` (the command the
        episode starts at; the rate limit sweeps it on to the drawn one) in place."""
        return self.reference(frame, phase, command)[0], None


class StartsFromStanding:
    """Starts from standing: with probability ``stand_start_probability`` an episode starts from
    a state standing hands over in (the switcher switches at once, on standing's path frame).
    With a ``stand_bank`` (sim.handover_bank) those are states the standing policy itself
    reached, with its sway under the pushes, action history and filter state; without one, the
    standing reference at rest at a random standing command."""

    stand_start_probability = 0.0  # per episode (training's --stand-start-probability)
    stand_bank = None  # a HandoverBank from standing (training's --stand-start-bank)
    _standing = None  # the standing reference, built on the first start without a bank

    def start_state(self, rng, frame, phase, command):
        """As Task's, with the stand starts drawn; ``took_over_from_standing`` moves their rows
        of ``phase`` and ``command`` to where the switcher starts the task."""
        ref, _ = super().start_state(rng, frame, phase, command)
        still = _other_starts(rng, len(ref), self.stand_start_probability)
        if still is None:
            return ref, None
        stand, stand_command, stand_history = self.stand_handover(rng, frame[still])
        self.took_over_from_standing(still, stand_command, phase, command)
        return ref.where(still, stand), _histories(len(ref), still, stand_history)

    def took_over_from_standing(self, still, stand_command, phase, command) -> None:
        """Rows ``still`` start from standing, whose command there was ``stand_command``."""
        raise NotImplementedError

    def stand_handover(self, rng, frame):
        """States on standing path frames ``frame`` (N, 3) that standing hands over in, the
        standing commands there and the standing policy's control history: the bank's, or else
        the standing reference's at random standing commands, without a history (None)."""
        if self.stand_bank is not None:
            return self.stand_bank.sample(rng, frame)
        if self._standing is None:
            from sim.reference.standing import StandingReference

            self._standing = StandingReference()
        stand = _uniform_commands(StandCommand, rng, len(frame), StandTask.default_command_probability)
        return self._standing.evaluate(frame, stand), stand, None


class StandTask(Task):
    """Perpetual: standing under random head and torso commands.

    With probability ``walk_start_probability`` an episode starts instead from the walking
    reference at the start of a double-support window, at a random walking command: the state
    the switcher hands standing over in when a walk ends (puppet.onboard.switcher). Standing
    that only ever starts at rest meets that momentum first in use. With a ``walk_bank``
    (sim.handover_bank) those starts are states the walking policy itself reached there. As
    the switcher does, the standing command's head fields start at the walking command's.

    With probability ``episodic_start_probability`` an episode starts instead from an
    ``episodic_bank`` state: where an episodic motion ended (phase 1) and the switcher hands
    standing over, with the motion's end pose, momentum and control history, on the feet
    frame there. Standing then takes the episode's command as drawn, as the switcher gives it
    the command of the moment.
    """

    kind = "perpetual"
    command_type = StandCommand
    command_size = len(StandCommand.names())
    episode_seconds = 12.0
    boosts: tuple[WeightBoost, ...] = ()
    default_command_probability = 0.3  # per entry (training's --default-command-probability)
    edge_command_probability = 0.0  # per entry (training's --edge-command-probability)
    walk_start_probability = 0.0  # per episode (training's --walk-start-probability)
    walk_bank = None  # a HandoverBank (training's --walk-start-bank)
    episodic_start_probability = 0.0  # per episode (training's --episodic-start-probability)
    episodic_bank = None  # a HandoverBank from episodic motions (training's --episodic-start-bank)

    def __init__(self):
        from sim.reference.standing import StandingReference

        self.generator = StandingReference()
        self._walking = None  # the walking reference, built on the first walk start

    def start_state(self, rng, frame, phase, command):
        ref, _ = super().start_state(rng, frame, phase, command)
        history = None
        moving = _other_starts(rng, len(ref), self.walk_start_probability)
        if moving is not None:
            walk, walk_command, walk_history = self.walk_handover(rng, frame[moving])
            command[moving] = with_head_of(command[moving], StandCommand, walk_command, WalkCommand)
            ref, history = ref.where(moving, walk), _histories(len(ref), moving, walk_history)
        ended = _other_starts(rng, len(ref), self.episodic_start_probability)
        if ended is not None and moving is not None:
            ended &= ~moving  # a walk start stays one
        if ended is not None and ended.any():
            if self.episodic_bank is None:
                raise ValueError("episodic starts need an episodic_bank (training's --episodic-start-bank)")
            end, _, end_history = self.episodic_bank.sample(rng, frame[ended])
            if history is None:
                history = _histories(len(ref), ended, end_history)
            else:
                history.put(ended, end_history)
            ref = ref.where(ended, end)
        return ref, history

    def walk_handover(self, rng, frame):
        """States in ``frame`` (N, 3) where the switcher leaves a walk, the walking commands
        there and the walking policy's control history: the bank's, or else the walking
        reference's within one policy period of a double-support window's start at random
        walking commands, without a history (None)."""
        if self.walk_bank is not None:
            return self.walk_bank.sample(rng, frame)
        if self._walking is None:
            from sim.reference.walking import WalkingReference

            self._walking = WalkingReference()
        walk, n = self._walking, len(frame)
        cmd = _uniform_commands(WalkCommand, rng, n, WalkTask.default_command_probability)
        start, end = walk.double_support_windows(cmd)[np.arange(n), rng.integers(0, 2, n)].T
        # The switcher checks once per tick, so it switches within a tick's phase advance.
        into = rng.random(n) * np.minimum(walk.phase_rate(cmd) * POLICY_DT, end - start)
        phase = (start + into) % 1.0
        return walk.evaluate(frame, phase, cmd)[0], cmd, None

    def sample_commands(self, rng, n):
        return _uniform_commands(StandCommand, rng, n, self.default_command_probability,
                                 self.edge_command_probability)

    def sample_command_hold(self, rng, n):
        return rng.uniform(1.0, 4.0, n)

    def initial_phase(self, rng, n):
        return np.zeros(n)

    def reference(self, frame, phase, command):
        return self.generator.evaluate(frame, command), None


class WalkTask(StartsFromStanding, Task):
    """Periodic: walking at random path velocities with head commands.

    With probability ``stand_start_probability`` an episode starts instead from the standing
    reference at a random standing command, at rest, with the phase where the switcher starts a
    walk (the step on the side of the turn): the state a walk begins from in use. Walking that
    only ever starts on its own reference, mid-stride and moving, meets a start from rest first
    in use, and in the handover trials most of its falls came 1-2 s after one. With a
    ``stand_bank`` (sim.handover_bank) those starts are states the standing policy itself
    reached, with its action history. As the switcher does, the walking command's head fields
    start at the standing command's.
    """

    kind = "periodic"
    command_type = WalkCommand
    command_size = len(WalkCommand.names())
    episode_seconds = 12.0
    boosts: tuple[WeightBoost, ...] = ()
    default_command_probability = 0.15
    edge_command_probability = 0.0

    def __init__(self):
        from sim.export import walk_timing
        from sim.reference.walking import LEFT_STEP_PHASE, RIGHT_STEP_PHASE, WalkingReference

        self.generator = WalkingReference()
        # The phase rate is the table the policy file carries, so the runtime drives the
        # phase exactly as training did.
        self.timing = walk_timing(self.generator, LEFT_STEP_PHASE, RIGHT_STEP_PHASE)

    def took_over_from_standing(self, still, stand_command, phase, command) -> None:
        """The walk's start phase for each command; the head command starts at standing's."""
        names = WalkCommand.names()
        vy, yaw_rate = command[still, names.index("vy")], command[still, names.index("yaw_rate")]
        phase[still] = walk_start_phase(vy, yaw_rate, self.timing.left_step_phase, self.timing.right_step_phase)
        command[still] = with_head_of(command[still], WalkCommand, stand_command, StandCommand)

    def sample_commands(self, rng, n):
        cmd = _uniform_commands(WalkCommand, rng, n, self.default_command_probability,
                                self.edge_command_probability)
        # A third of the time only one velocity axis is active: clean forward, sideways or turning.
        names = WalkCommand.names()
        vel = [names.index(k) for k in ("vx", "vy", "yaw_rate")]
        single = rng.random(n) < 0.33
        axis = rng.integers(0, 3, n)
        for k, col in enumerate(vel):
            cmd[single & (axis != k), col] = 0.0
        return cmd

    def sample_command_hold(self, rng, n):
        return rng.uniform(2.0, 6.0, n)

    def initial_phase(self, rng, n):
        return rng.random(n)

    def phase_rate(self, command):
        table, names = self.timing.phase_rate, WalkCommand.names()
        return table.evaluate(command[:, [names.index(a) for a in table.axes]])

    def reference(self, frame, phase, command):
        return self.generator.evaluate(frame, phase, command)


class EpisodicTask(StartsFromStanding, Task):
    """Episodic: one authored motion from start to end; the path frame is the start frame.

    With probability ``stand_start_probability`` an episode starts instead at phase 0 from a
    state standing hands over in, as every motion starts in use: the switcher starts it at
    once on standing's path frame, from the standing policy's sway and control. A motion that
    only ever starts on its own reference meets that first in use; the tantrum's and the happy
    dance's trial completion moved by up to 2.5 points with each new standing policy alone.
    """

    kind = "episodic"
    command_type = None
    command_size = 0

    def __init__(self, name: str):
        from sim.reference.episodic import EpisodicMotion

        self.name = name
        self.motion = EpisodicMotion.load(name)
        self.episode_seconds = self.motion.duration + 0.5
        # The motion file's boost windows, one WeightBoost per (window, term); term names
        # are the reward table's (sim/envs/rewards.py WEIGHTS), checked here.
        self.boosts = tuple(WeightBoost(term, w.phi_start, w.phi_end, w.extra_weight)
                            for w in self.motion.boosts for term in w.terms)

    def took_over_from_standing(self, still, stand_command, phase, command) -> None:
        """Phase 0, where the switcher starts every motion (a motion has no command)."""
        phase[still] = 0.0

    def sample_commands(self, rng, n):
        return np.zeros((n, 0))

    def sample_command_hold(self, rng, n):
        return np.full(n, np.inf)

    def initial_phase(self, rng, n):
        # Reference state initialisation along the whole motion, with extra weight on its start.
        return np.where(rng.random(n) < 0.3, 0.0, rng.uniform(0.0, 0.95, n))

    @property
    def duration(self) -> float:
        return self.motion.duration

    def reference(self, frame, phase, command):
        return self.motion.evaluate(frame, phase), None


def make_task(name: str):
    """'standing', 'walking' or an episodic motion id (see sim/motions/)."""
    if name == "standing":
        return StandTask()
    if name == "walking":
        return WalkTask()
    return EpisodicTask(name)
