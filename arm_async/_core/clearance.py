"""Safety rule 8's checker: how close the arm's collision geoms come to each other and the world.

It works on a private copy of the arm's model (with the keep-out boxes, ``rule8_model``) and a
private ``MjData``: kinematics and one pair's distance at a time (``mj_kinematics``, then
``mj_geomDistance``), never the stepping task's data, never dynamics.

The pairs it watches are ``rule8_model.candidate_pairs`` minus those already closer than
``collision_margin`` at the start pose (the base on its floor). A pair's distance shrinks no
faster than the joints between its two geoms move them: with ``reach[g, j]`` (``reach_table``),
between configurations ``q`` and ``q'`` it changes by at most
``sum_j |q'_j - q_j| * reach[g, j]``, summed for each geom over its joints that do not move the
other one too (``Clearance.coefficients``).

Checking a plan (``first_hit``) is conservative advancement. From a checked tick where every pair
``p`` is at least ``d_p`` apart, the next checked tick is the farthest at which no pair's bound
can have reached ``d_p - (collision_margin + CLEARANCE_EPSILON)``, each joint moving at most
``min(speed·t, |v|·t + |a|·t²/2 + j_max·t³/6)`` in ``t`` from its state at the checked tick
(``speed`` its largest on the plan, or, on a brake, from that tick on; ``j_max`` the jerk limit in
force): every tick in between is proven clear without being checked, and checks come close
together only where the arm is close to something. Lower bounds carry from one checked tick to
the next (each less its pair's ``coefficients @ |dq|``), also from one check to the next (the
last ``ANCHORS`` configurations checked); a pair's distance is computed again only when its bound
decides the step or falls below the margin, so a check costs a few distances, not all. A plan
that stays within known position extrema (one that ends at rest) is first culled at its first
tick: a pair whose distance there, less its ``coefficients @ extent`` (each joint's farthest
excursion within the extrema), stays above the limit is clear on the whole plan and is not
followed further; a plan far from everything is then proven clear by one configuration.
"""

from __future__ import annotations

import heapq
from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np

from trajectories import Plan

from .._mujoco import mujoco
from ..errors import ConfigError
from ..events import TooClose
from ..keep_out import KeepOut
from ..scene import Scene
from .rule8_model import candidate_pairs, moved_by, private_model, reach_table

__all__ = ("CLEARANCE_EPSILON", "FARTHEST", "Clearance", "Hit", "end_tick")

#: A clearance within this of ``collision_margin`` counts as too close [m]: every commanded tick
#: is at least ``collision_margin + CLEARANCE_EPSILON`` clear by the checker's distances, so the
#: rounding of distance computations (MuJoCo's convex solver works to 1e-6 m) never decides a violation.
CLEARANCE_EPSILON = 1e-5
#: Distances are computed up to this [m]; a pair farther apart counts as this far.
FARTHEST = 1.0
#: How many configurations checked before the checker keeps, to start the next check from.
ANCHORS = 16
#: The steps [ticks] a check may take to the next: each twice the one before.
STEPS = 2 ** np.arange(13)
#: A reach without bound (a plane on the arm, an unlimited slide joint under a hinge) counts as this
#: [m/rad]: every tick is checked while that joint moves.
UNBOUNDED = 1e9


def _powers(dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The times of ``STEPS`` ticks of ``dt`` [s], and their ``t``, ``t²/2``, ``t³/6`` as rows."""
    t = STEPS * dt
    return t, np.stack([t, t * t / 2, t * t * t / 6])


#: A plan's state at one time: position [rad], velocity [rad/s], acceleration [rad/s²] lists.
Sample = tuple[list[float], list[float], list[float]]


class Hit(NamedTuple):
    """Where a plan breaks rule 8: the first tick found closer than the margin."""

    tick: int
    """Ticks into the plan."""
    time: float
    """Time into the plan [s]."""
    position: tuple[float, ...]
    """The configuration [rad or m]."""
    first: str
    """One geom of the pair (its name, or its body's)."""
    second: str
    """The other geom, or the keep-out box."""
    distance: float
    """Their distance [m] (negative: they overlap by that much)."""
    geoms: tuple[int, int] = (-1, -1)
    """The pair's geom ids in the checker's model (the scene's, then the boxes'); -1: none."""

    def describe(self, margin: float) -> str:
        """The pair and where, for messages."""
        q = ", ".join(f"{x:.4g}" for x in self.position)
        gap = (f"overlap by {-self.distance * 1e3:.1f} mm" if self.distance < 0
               else f"come within {self.distance * 1e3:.1f} mm")
        return (f"{self.first} and {self.second} {gap} (collision_margin {margin * 1e3:g} mm) "
                f"at t={self.time:.3f} s into the plan, at ({q})")


def end_tick(plan: Plan, dt: float) -> int:
    """The first tick [ticks into the plan] at or after its end, as ``Stepper`` counts it."""
    return int(-(-plan.duration // dt)) if plan.duration > 0 else 0


class Clearance:
    """Rule 8's checker for one arm: clearances of its configurations, and of plans.

    Args:
        scene: The arm's scene.
        keep_out: The keep-out boxes.
        start: The start pose [rad or m]: pairs closer than ``margin`` there are left out.
        margin: ``collision_margin`` when the arm opens [m].

    Raises:
        ConfigError: a box needs an MJCF scene, or the start pose is within ``margin`` of a box.
    """

    def __init__(self, scene: Scene, keep_out: Sequence[KeepOut], start: Sequence[float], margin: float) -> None:
        model = private_model(scene, keep_out)
        self.model = model
        self.data = mujoco.MjData(model)
        if scene.home_key >= 0:  # the other joints where the stepping task starts them
            mujoco.mj_resetDataKeyframe(model, self.data, scene.home_key)
        self._qpos = scene.qpos
        self.boxes = tuple(keep_out)
        self._first_box = scene.model.ngeom
        self.checks = 0
        """Configurations checked so far."""
        self.distances = 0
        """Pair distances computed so far."""
        arm = [int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)) for name in scene.joints]
        moved = moved_by(model, arm)
        pairs = candidate_pairs(model, moved)
        self.pairs = pairs
        self._pose(start)
        at_start = [self._distance(i) for i in range(len(pairs))]
        for (g1, g2), d in zip(pairs, at_start, strict=True):
            if d < margin and g2 >= self._first_box:
                raise ConfigError(
                    f"the start pose {tuple(start)} puts {self.name(g1)} within collision_margin {margin:g} m "
                    f"of {self.name(g2)} (at {d:.4f} m): move the box or start elsewhere"
                )
        self.pairs = [p for p, d in zip(pairs, at_start, strict=True) if d >= margin]
        """The pairs rule 8 watches, as geom ids ``(g1, g2)``, ``g1 < g2``."""
        g1s = np.array([p[0] for p in self.pairs], dtype=np.int64)
        g2s = np.array([p[1] for p in self.pairs], dtype=np.int64)
        m1, m2 = moved[model.geom_bodyid[g1s]], moved[model.geom_bodyid[g2s]]
        reach = reach_table(model, arm)
        self.coefficients: np.ndarray = reach[g1s] * (m1 & ~m2) + reach[g2s] * (m2 & ~m1)
        """Per pair and arm joint: how fast their distance can shrink per unit of joint speed
        [m/rad, or 1 for a slide joint]."""
        self._coefficients = np.minimum(self.coefficients, UNBOUNDED)  # (finite: a joint at rest moves nothing)
        # The last ``ANCHORS`` configurations checked (rows of ``_places``), each with lower bounds
        # of every pair's distance there (rows of ``_bounds``): a ring, ``_anchored`` rows filled.
        self._places = np.empty((ANCHORS, len(arm)))
        self._bounds = np.empty((ANCHORS, len(self.pairs)))
        self._anchored = 0
        self._next_anchor = 0
        self._powers: dict[float, tuple[np.ndarray, np.ndarray]] = {}  # per control period: ``_powers``

    def name(self, g: int) -> str:
        """Geom ``g`` for messages: its name or its body's, or the keep-out box."""
        m = self.model
        if g >= self._first_box:
            return f"keep-out box {g - self._first_box + 1} ({self.boxes[g - self._first_box]})"
        body = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.geom_bodyid[g])) or f"body {m.geom_bodyid[g]}"
        own = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g)
        return f"{own} ({body})" if own and own != body else own or f"{body} (geom {g})"

    def too_close(self, hit: Hit, margin: float) -> TooClose:
        """``hit`` as the observers' events carry it (``collision_margin`` ``margin`` [m]): geom ids
        of the arm's model, a keep-out box as its index into ``arm.keep_out``."""
        first = self._first_box
        box = next((g - first for g in hit.geoms if g >= first), None)
        g1, g2 = (g if 0 <= g < first else -1 for g in hit.geoms)
        return TooClose(hit.first, hit.second, (g1, g2), box, hit.distance, margin, hit.time, hit.position)

    def _pose(self, q: Sequence[float]) -> None:
        self.data.qpos[self._qpos] = q
        mujoco.mj_kinematics(self.model, self.data)

    def _distance(self, i: int) -> float:
        g1, g2 = self.pairs[i]
        self.distances += 1
        return float(mujoco.mj_geomDistance(self.model, self.data, g1, g2, FARTHEST, None))

    def clearances(self, q: Sequence[float]) -> list[float]:
        """Each watched pair's distance at configuration ``q`` [m], at most ``FARTHEST``."""
        self.checks += 1
        self._pose(q)
        return [self._distance(i) for i in range(len(self.pairs))]

    def _from_anchors(self, q: np.ndarray) -> np.ndarray:
        """Lower bounds of every pair's distance at ``q`` from the configurations checked before: the
        best, pair by pair, of each one's bounds less its pair's ``coefficients @ |q - there|``."""
        n = self._anchored
        best: np.ndarray = (self._bounds[:n] - np.abs(q - self._places[:n]) @ self._coefficients.T).max(axis=0)
        return best

    def _anchor(self, q: np.ndarray, bounds: np.ndarray) -> None:
        """Keep ``q`` and its pairs' lower ``bounds`` [m] among the last ``ANCHORS`` checked."""
        k = self._next_anchor
        self._places[k], self._bounds[k] = q, bounds
        self._next_anchor = (k + 1) % ANCHORS
        self._anchored = min(self._anchored + 1, ANCHORS)

    def reach_within(self, velocity: Sequence[float], acceleration: Sequence[float], speeds: Sequence[float],
                     jerk: Sequence[float], dt: float, coefficients: np.ndarray | None = None) -> np.ndarray:
        """Per pair and step of ``STEPS`` ticks: how far the pair may close in [m] within that step
        from a state with ``velocity`` [rad/s] and ``acceleration`` [rad/s²], each joint at most at
        ``speeds`` [rad/s] and its jerk within ``jerk`` [rad/s³]: each joint then moves at most
        ``min(speed·t, |v|·t + |a|·t²/2 + j·t³/6)`` in ``t``. ``coefficients``: some pairs' rows of
        ``coefficients`` (default: every pair's)."""
        t, powers = self._powers.get(dt) or self._powers.setdefault(dt, _powers(dt))
        vaj = np.abs(np.array((velocity, acceleration, jerk), dtype=float))  # (3, joints)
        moved = np.minimum(np.multiply.outer(np.asarray(speeds, dtype=float), t), vaj.T @ powers)  # (joints, steps)
        closing: np.ndarray = (self._coefficients if coefficients is None else coefficients) @ moved  # (pairs, steps)
        return closing

    def _unproven(self, here: np.ndarray, low: list[float],
                  extrema: tuple[Sequence[float], Sequence[float]], limit: float) -> list[int]:
        """The pairs that some configuration within ``extrema`` (each joint between its two values
        [rad]) might bring within ``limit`` [m]: from ``here``, where each pair is at least ``low``
        apart, a pair closes by at most its ``coefficients @ |q - here|``, each joint moving at
        most to the farther of its extrema. (No distance is computed for it: where the bounds
        cannot prove a pair clear, following it costs no more than computing its distance here.)"""
        lo, hi = np.asarray(extrema[0], dtype=float), np.asarray(extrema[1], dtype=float)
        extent = np.maximum(np.maximum(hi - here, here - lo), 0.0)
        closing = (self._coefficients @ extent).tolist()
        return [i for i, (x, c) in enumerate(zip(low, closing, strict=True)) if x - c < limit]

    def first_hit(self, plan: Plan, first: int, last: int, margin: float, dt: float, jerk: Sequence[float],
                  speeds: Sequence[float] | Callable[[int, Sample], Sequence[float]] | None = None,
                  extrema: tuple[Sequence[float], Sequence[float]] | None = None) -> Hit | None:
        """The first tick of ``plan`` in ``first..last`` [ticks into it] closer than ``margin`` [m]
        (within ``CLEARANCE_EPSILON``), or None: every tick in between was checked or proven clear.

        ``jerk`` bounds each joint's |jerk| on the plan [rad/s³] (the limits in force); ``speeds``
        its |velocity| [rad/s] (default: its exact largest, ``Plan.max_speed``), or, called with a
        tick and the plan's state there, from that tick on (a brake slows down: its steps grow).
        ``extrema``, each joint's smallest and largest position over those ticks (or wider) [rad],
        lets the first tick prove clear, for the whole range at once, every pair that no
        configuration within them can bring within the margin (``_unproven``): only the others are
        followed from there.
        """
        if not self.pairs:
            return None
        if callable(speeds):
            dynamic: Callable[[int, Sample], Sequence[float]] | None = speeds
            top: Sequence[float] = ()
        else:
            dynamic, top = None, plan.max_speed() if speeds is None else speeds
        limit = margin + CLEARANCE_EPSILON
        distance = self._distance
        watched = list(range(len(self.pairs)))  # the pairs followed (indices into ``pairs``)
        coefficients = self._coefficients  # (their rows)
        inverse: list[float] = []
        pad: np.ndarray | None = None
        k = first
        before: tuple[np.ndarray, np.ndarray] | None = None  # the last tick checked: where, and its bounds
        while True:  # (small lists: plain Python is faster than NumPy here)
            state = plan.sample(k * dt)
            q = state[0]
            here = np.asarray(q)
            if dynamic is not None or not inverse:  # (how fast each pair may close from here on)
                if dynamic is not None:
                    top = dynamic(k, state)
                rates = (coefficients @ np.asarray(top, dtype=float)).tolist()
                inverse = [1.0 / max(r, 1e-300) for r in rates]  # (a pair the plan does not move: a step without end)
            self.checks += 1
            self._pose(q)
            n = len(watched)
            if before is not None:  # from the last tick checked: each pair moved by at most sum |dq_j| * reach
                low = (before[1] - coefficients @ np.abs(here - before[0])).tolist()
                fresh = [False] * n
            elif self._anchored:  # from the configurations checked before, the same way
                low = self._from_anchors(here).tolist()
                fresh = [False] * n
            else:  # every distance, once
                low = [distance(i) for i in range(n)]
                fresh = [True] * n
            if before is None and extrema is not None:  # the pairs this whole range cannot bring close
                unproven = self._unproven(here, low, extrema, limit)
                if len(unproven) < n:
                    if not unproven:
                        self._anchor(here, np.array(low))
                        return None
                    watched = unproven
                    pad = np.array(low)  # (this anchor's bounds: every pair's here, none later for the others)
                    coefficients = self._coefficients[watched]
                    low, fresh = [low[i] for i in watched], [fresh[i] for i in watched]
                    inverse = [inverse[i] for i in watched]
                    n = len(watched)
            # At full speed, the pair with the least time left [s] decides the step: when its bound
            # is not its real distance yet, compute that, until the one that decides is a real
            # distance. A bound below the limit has a negative time: it comes first.
            heap = [((x - limit) * w, i) for i, (x, w) in enumerate(zip(low, inverse, strict=True))]
            heapq.heapify(heap)
            while not fresh[heap[0][1]]:
                i = heap[0][1]
                low[i], fresh[i] = distance(watched[i]), True
                heapq.heapreplace(heap, ((low[i] - limit) * inverse[i], i))
            seconds, i = heap[0]
            bounds = np.array(low)
            if pad is None:
                self._anchor(here, bounds)
            else:
                pad[watched] = bounds
                self._anchor(here, pad)
                pad.fill(-np.inf)
            if low[i] < limit:
                g1, g2 = self.pairs[watched[i]]
                return Hit(k, k * dt, tuple(q), self.name(g1), self.name(g2), low[i], (g1, g2))
            if k >= last:
                return None
            before = (here, bounds)
            steps = int(seconds / dt) if seconds < (last - k) * dt else last - k
            if steps < STEPS[-1]:  # a short step: the jerk limit may prove a longer one (a slow start, a stop)
                closing = self.reach_within(state[1], state[2], top, jerk, dt, coefficients)
                allowed = int((closing <= (bounds - limit)[:, None]).sum(axis=1).min())
                if allowed:
                    steps = max(steps, int(STEPS[allowed - 1]))
            k = min(k + max(steps, 1), last)
