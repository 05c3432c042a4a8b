"""The tool's tracking controller on MuJoCo's soft-contact plant (``simulation: {engine: mujoco}``).

The plant is the exported MJCF (``arcstudy.export``): seven coordinates, a floating base, the arc
feet as cylinders touching the ground through MuJoCo's soft, compliant contacts with Coulomb
friction. The controller is the tool's own ``TrackingController``: at each control tick (``control_rate``,
1 kHz by default) it reads the joint state, forms the tool's ``(q, q')`` with the stance leg's
absolute angle as th3 (``export.coordinates.tool_from_qpos``), and applies the computed torques of
the rigid rolling model (its D(q), H(q, q')), held until the next tick. The stance leg changes when
the swing foot touches the ground after the touchdown test is armed (the rigid simulator's
``GUARD_FRACTION`` of the step); nothing else of the rigid model enters the plant.

What is measured per step (``MujocoStep``): xi = sigma^2 / 2 with sigma the plant's own angular
momentum about the point under the stance foot's arc centre, on the stance ground (from MuJoCo's
bodies, not from the tool's model), just before the physics step in which the swing foot first
touches; the step's duration, length, the ground reaction's extremes and friction ratio over single
support, the double-support time, the stance foot's slip and its deepest penetration.

How a run ends uses the rigid simulator's outcome names (``sim.outcomes``): ``rocked_back`` (th3'
>= 0 in single support), ``lift_off`` (the stance foot without contact for ``LIFT_TICKS`` control
ticks), ``slip`` (the stance foot slid more than ``slip_tolerance`` from rolling), ``trip`` (the
swing foot touching before the test is armed, once it has left the ground, or never leaving it),
``no_touchdown`` (no touchdown within ``max_step_time``, or |th3| past pi/2),
``impact_inadmissible`` (the landing foot bounces off before the trailing foot leaves) and
``integration_failed`` (MuJoCo's warnings of unstable accelerations, or a non-finite state).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..control.tracking import Gains, TrackingController
from ..export.coordinates import qpos_from_tool, rolling_jacobian, tool_from_qpos
from ..export.mjcf import MujocoContact, mjcf
from ..model.biped import Biped
from .ground import GUARD_FRACTION
from .hybrid import TRAJECTORY_COLUMNS as HYBRID_COLUMNS
from .outcomes import OK, TH3_LIMIT

#: Control ticks without contact of the stance foot after which it has lifted off [-].
LIFT_TICKS = 3
#: Height of the lowest box top at which the ground of a step-free run is a plane [m].
OTHER = {"a": "b", "b": "a"}


def _mujoco():
    try:
        import mujoco
    except ImportError as exc:  # pragma: no cover - the tests skip without it
        raise ImportError("the mujoco engine needs the mujoco package: pip install 'arcstudy[mujoco]'") from exc
    return mujoco


class _ScalarPath:
    """``path.h(th3, derivative)`` for a scalar th3 at a fraction of the cost (the coefficients of
    the derivatives precomputed, one Horner sum each): what the controller reads 1000 times a second."""

    def __init__(self, path):
        self.path = path
        a = np.asarray(path.coeffs, float)
        self.coeffs = [a]
        for _ in range(2):
            a = a[:, 1:] * np.arange(1, a.shape[1])[None, :] if a.shape[1] > 1 else np.zeros((4, 1))
            self.coeffs.append(a)
        self._exponents = [np.arange(c.shape[1], dtype=float) for c in self.coeffs]

    def h(self, th3, derivative=0):
        if np.ndim(th3) != 0:
            return self.path.h(th3, derivative)
        a = self.coeffs[derivative]
        powers = float(th3) ** self._exponents[derivative]
        return a @ powers

    def __getattr__(self, name):
        return getattr(self.path, name)


@dataclass
class MujocoStep:
    """One step on the soft-contact plant. Lengths in m, xi in (kg m^2/s)^2, times in s, forces in N."""

    step: int
    t_start: float
    duration: float
    xi_start: float
    xi_pre: float
    th3_pre: float
    dth3_pre: float
    tracking_error: float
    min_normal_force: float
    max_friction_ratio: float
    x_origin: float
    y_origin: float
    ground_height: float
    step_length: float
    double_support: float
    slip: float
    penetration: float
    status: str
    reason: str = ""


@dataclass
class MujocoResult:
    steps: list
    trajectory: dict
    status: str
    reason: str
    physics_steps: int = 0

    @property
    def success(self) -> bool:
        return self.status == OK


@dataclass
class MujocoSimulator:
    """The tracking controller of ``path`` on MuJoCo's plant of ``biped.robot``.

    Parameters
    ----------
    biped, path : Biped, ReferencePath
        The tool's model (for the controller) and the designed path.
    gains : Gains
    contact : MujocoContact
        MuJoCo's timestep, solref, solimp, friction, cone and integrator.
    control_rate : float
        Control ticks per second [Hz]; a whole number of physics steps per tick.
    slip_tolerance : float
        Slip of the stance foot from rolling, over one step, that ends the run as ``slip`` [m].
    max_step_time : float
        A step lasting longer ends the run as ``no_touchdown`` [s].
    sample_rate : float
        Trajectory samples per second (0: none) [Hz].
    """

    biped: Biped
    path: object
    gains: Gains = field(default_factory=Gains)
    contact: MujocoContact = field(default_factory=MujocoContact)
    control_rate: float = 1000.0
    slip_tolerance: float = 0.01
    max_step_time: float = 10.0
    sample_rate: float = 0.0

    def __post_init__(self):
        self.mj = _mujoco()
        self.controller = TrackingController(self.biped, _ScalarPath(self.path), self.gains)
        ticks = 1.0 / (self.control_rate * self.contact.timestep)
        self.substeps = int(round(ticks))
        if self.substeps < 1 or abs(ticks - self.substeps) > 1e-6 * ticks:
            raise ValueError(f"control_rate {self.control_rate:g} Hz is not a whole number of timesteps "
                             f"({self.contact.timestep:g} s)")
        self.radius = float(self.biped.robot.radius)

    # --- the plant ------------------------------------------------------------------------------
    def build(self, boxes=None):
        """(MjModel, MjData) of the robot on a plane, or on ``boxes`` [(x_low, x_high, top), ...]."""
        model = self.mj.MjModel.from_xml_string(mjcf(self.biped.robot, contact=self.contact, boxes=boxes))
        return model, self.mj.MjData(model)

    def xi(self, model, data, stance: str, ground: float) -> float:
        """sigma^2 / 2 of the plant about the point under the stance foot's arc centre, on the
        stance ground (sigma counter-clockwise, from MuJoCo's bodies) [(kg m^2/s)^2]."""
        self.mj.mj_subtreeVel(model, data)
        centre = data.geom_xpos[self._foot[stance]]
        com, vel = data.subtree_com[1], data.subtree_linvel[1]
        mass = self.biped.total_mass
        sigma = -data.subtree_angmom[1][1] + mass * ((com[0] - centre[0]) * vel[2] - (com[2] - ground) * vel[0])
        return 0.5 * sigma * sigma

    def _contact_forces(self, model, data):
        """(in contact, world force (x, z) on the foot, deepest penetration [m]) per foot."""
        touching = {"a": False, "b": False}
        force = {"a": np.zeros(2), "b": np.zeros(2)}
        depth = {"a": 0.0, "b": 0.0}
        buf = np.zeros(6)
        for i in range(data.ncon):
            con = data.contact[i]
            for side in ("a", "b"):
                foot = self._foot[side]
                if con.geom1 != foot and con.geom2 != foot:
                    continue
                touching[side] = True
                depth[side] = max(depth[side], -float(con.dist))
                self.mj.mj_contactForce(model, data, i, buf)
                frame = np.asarray(con.frame).reshape(3, 3)
                world = frame.T @ buf[:3]
                if con.geom1 == foot:  # the force MuJoCo gives acts on geom2
                    world = -world
                force[side] += world[[0, 2]]
        return touching, force, depth

    # --- a run ------------------------------------------------------------------------------------
    def run(self, q0, dq0, steps: int, ground=None, boxes=None) -> MujocoResult:
        """Simulate up to ``steps`` steps from a state just after an impact (the tool's step frame).

        Parameters
        ----------
        q0, dq0 : array_like (5,)
            The tool's post-impact state; the plant starts with the stance foot rolling at the
            origin and the trailing foot where the rigid model has it.
        ground : sequence of float, optional
            Landing heights, one per step (the simulation study's ``ground``), recorded; the
            terrain itself is ``boxes``.
        boxes : sequence of (x_low, x_high, top), optional
            The terrain (default: a plane at z = 0).
        """
        mj = self.mj
        model, data = self.build(boxes)
        self._foot = {side: mj.mj_name2id(model, mj.mjtObj.mjOBJ_GEOM, f"foot_{side}") for side in "ab"}
        self._foot_radius = float(model.geom_size[self._foot["a"]][0])
        spec = mj.mjtState.mjSTATE_INTEGRATION
        saved = np.empty(mj.mj_stateSize(model, spec))
        stance = "a"
        q0 = np.asarray(q0, float)
        data.qpos[:] = qpos_from_tool(q0, self.radius, stance)
        data.qvel[:] = rolling_jacobian(q0, self.radius, stance) @ np.asarray(dq0, float)
        mj.mj_forward(model, data)
        guard = self.path.th3_i - GUARD_FRACTION * (self.path.th3_i - self.path.th3_f)
        levels = list(ground or [])
        records, samples = [], []
        sample_every = max(1, int(round(self.control_rate / self.sample_rate))) if self.sample_rate > 0 else 0
        status, why = OK, ""
        y_origin = 0.0
        x_origin = float(data.geom_xpos[self._foot[stance]][0] + self.radius * q0[4])
        t_start = 0.0
        xi_start = self.xi(model, data, stance, y_origin)
        physics, tick = 0, 0
        for k in range(steps):
            landing = float(levels[k]) if k < len(levels) else 0.0
            swing = OTHER[stance]
            q, dq = tool_from_qpos(data.qpos, data.qvel, stance)
            th3_start = q[4]
            x_centre0 = float(data.geom_xpos[self._foot[stance]][0])
            double_support, trailing_left = 0.0, False
            min_fn, max_ratio, tracking, slip, depth = math.inf, 0.0, 0.0, 0.0, 0.0
            lifted_ticks = 0
            clear_since = None
            touchdown = failure = None
            while touchdown is None and failure is None:
                # the state is consistent (mj_forward): read it, as the controller would
                q, dq = tool_from_qpos(data.qpos, data.qvel, stance)
                touching, force, pen = self._contact_forces(model, data)
                e, _ = self.controller.errors(q, dq)
                tracking = max(tracking, float(np.max(np.abs(e))))
                slip_now = float(data.geom_xpos[self._foot[stance]][0] - x_centre0 + self.radius * (q[4] - th3_start))
                slip = max(slip, abs(slip_now))
                if not np.all(np.isfinite(data.qpos)) or data.warning[mj.mjtWarning.mjWARN_BADQACC].number:
                    failure = ("integration_failed", "MuJoCo reported unstable accelerations (mjWARN_BADQACC) "
                                                     "or a non-finite state")
                    break
                if not trailing_left:
                    # the trailing foot has left once it is clear for LIFT_TICKS ticks in a row (a
                    # soft contact may touch again while the stance foot settles into the ground)
                    if touching[swing]:
                        clear_since = None
                    elif clear_since is None and not touching[stance]:
                        pass
                    elif clear_since is None:
                        clear_since = (data.time, self.xi(model, data, stance, y_origin))
                    if clear_since is not None and data.time - clear_since[0] >= (LIFT_TICKS - 0.5) / self.control_rate:
                        trailing_left = True
                        double_support = clear_since[0] - t_start
                        if k > 0:
                            xi_start = clear_since[1]
                if trailing_left:
                    fx, fz = force[stance]
                    if touching[stance]:
                        lifted_ticks = 0
                        min_fn = min(min_fn, fz)
                        max_ratio = max(max_ratio, abs(fx) / fz if fz > 0 else math.inf)
                        depth = max(depth, pen[stance])
                    else:
                        lifted_ticks += 1
                        min_fn = min(min_fn, 0.0)
                    if touching[swing]:
                        failure = ("trip", f"the swing foot touched the ground at th3 = {q[4]:.4f} rad, before "
                                           f"the touchdown test is armed (th3 <= {guard:.4f} rad)")
                    elif dq[4] >= 0.0:
                        failure = ("rocked_back", f"th3' reversed at th3 = {q[4]:.4f} rad: the step is not completed")
                    elif lifted_ticks >= LIFT_TICKS:
                        failure = ("lift_off", "the stance foot left the ground in single support")
                elif touching[stance]:
                    lifted_ticks = 0
                else:
                    lifted_ticks += 1
                    if lifted_ticks >= LIFT_TICKS and dq[4] >= 0.0:
                        failure = ("rocked_back", f"th3' reversed at th3 = {q[4]:.4f} rad: the robot fell back "
                                                  "onto the trailing foot")
                    elif lifted_ticks >= LIFT_TICKS:
                        failure = ("impact_inadmissible", "the landing foot bounced off before the trailing foot "
                                                          "left the ground")
                if failure is None:
                    if abs(slip_now) > self.slip_tolerance:
                        failure = ("slip", f"the stance foot slid {slip_now:+.3g} m from rolling (slip_tolerance "
                                           f"{self.slip_tolerance:g} m)")
                    elif abs(q[4]) > TH3_LIMIT:
                        failure = ("no_touchdown", "|th3| passed pi/2 without touchdown")
                    elif data.time - t_start > self.max_step_time:
                        failure = ("no_touchdown", f"no touchdown within max_step_time = {self.max_step_time:g} s")
                    elif q[4] <= guard and not trailing_left:
                        failure = ("trip", "the swing foot never left the ground")
                if failure is not None:
                    break
                torques, _ = self.controller.torques(q, dq)
                data.ctrl[:] = torques if stance == "a" else torques[[1, 0, 3, 2]]
                if sample_every and tick % sample_every == 0:
                    com = data.subtree_com[1]
                    centre = data.geom_xpos[self._foot[stance]]
                    swing_height = float(data.geom_xpos[self._foot[swing]][2] - self._foot_radius - y_origin)
                    samples.append(np.concatenate([[data.time, k], q, dq, torques, [com[0], com[2], centre[0]],
                                                   force[stance], [swing_height], e, [x_origin]]))
                tick += 1
                armed = q[4] <= guard
                if armed:
                    mj.mj_getState(model, data, saved, spec)
                mj.mj_step(model, data, self.substeps)
                mj.mj_forward(model, data)
                physics += self.substeps
                if armed and self._touches(data, swing):
                    # the swing foot touched within this tick: again, one physics step at a time
                    mj.mj_setState(model, data, saved, spec)
                    for _ in range(self.substeps):
                        mj.mj_step(model, data)
                        mj.mj_forward(model, data)
                        if self._touches(data, swing):
                            break
                    q_pre, dq_pre = tool_from_qpos(data.qpos, data.qvel, stance)
                    touchdown = (data.time, q_pre, dq_pre, self.xi(model, data, stance, y_origin))
            if failure is not None:
                status, why = failure
                records.append(MujocoStep(k, t_start, data.time - t_start, xi_start, math.nan, q[4], dq[4], tracking,
                                          min_fn, max_ratio, x_origin, y_origin, landing, math.nan, double_support,
                                          slip, depth, status, why))
                break
            t_pre, q_pre, dq_pre, xi_pre = touchdown
            stance = swing
            q_new, _ = tool_from_qpos(data.qpos, data.qvel, stance)
            x_new = float(data.geom_xpos[self._foot[stance]][0] + self.radius * q_new[4])
            records.append(MujocoStep(k, t_start, t_pre - t_start, xi_start, xi_pre, q_pre[4], dq_pre[4], tracking,
                                      min_fn, max_ratio, x_origin, y_origin, landing, x_new - x_origin,
                                      double_support, slip, depth, OK))
            x_origin, t_start = x_new, t_pre
            y_origin += landing
        trajectory = {}
        if samples:
            rows = np.array(samples)
            trajectory = {name: rows[:, i].copy() for i, name in enumerate(TRAJECTORY_COLUMNS)}
        return MujocoResult(records, trajectory, status, why, physics)

    def _touches(self, data, side: str) -> bool:
        """Whether foot ``side`` has a contact at the current (forwarded) state."""
        if data.ncon == 0:
            return False
        geoms = data.contact.geom[:data.ncon]
        return bool(np.any(geoms == self._foot[side]))


#: Columns of a MuJoCo run's trajectory: the simulation study's (``TRAJECTORY_COLUMNS`` of
#: ``sim.hybrid``, with com_x, contact_x in the world and the ground reaction from MuJoCo's contacts).
TRAJECTORY_COLUMNS = tuple(HYBRID_COLUMNS) + ("x_origin",)


def terrain_boxes(rigid_steps, radius: float, th3_i: float, th3_f: float, step_length: float,
                  extent: float = 50.0) -> list:
    """Boxes [(x_low, x_high, top), ...] of a ground of steps, placed from the rigid simulation's
    footholds (``StepRecord``s of a run with the same landing heights).

    Step k's stance ground (at ``y_origin``) ends, and the level it lands on begins, midway between
    its stance foot's last contact point (``x_origin - R th3_f``) and the landing foot's first
    (the next step's ``x_origin - R th3_i``): the edge is where neither foot's lowest point rolls
    over it, so the plant meets the same step heights as the rigid model while its footholds stay
    near the rigid model's. A step the rigid run did not complete lands, for the edge, where the
    designed cycle would (``step_length`` [m] on from its origin). After the last foothold the last
    level goes on. (A round foot is a whole cylinder here, not only its lowest point: on a step down
    it can meet the box's edge, which the rigid model's flat levels do not have.)
    """
    edges, tops = [-extent], [0.0]
    for this, nxt in zip(rigid_steps, rigid_steps[1:]):
        edges.append(0.5 * ((this.x_origin - radius * th3_f) + (nxt.x_origin - radius * th3_i)))
        tops.append(nxt.y_origin)
    if rigid_steps and rigid_steps[-1].status != OK and rigid_steps[-1].ground_height != 0.0:
        last = rigid_steps[-1]
        edges.append(0.5 * ((last.x_origin - radius * th3_f) + (last.x_origin + step_length - radius * th3_i)))
        tops.append(last.y_origin + last.ground_height)
    edges.append(max(edges[-1], 0.0) + extent)
    return [(edges[i], edges[i + 1], tops[i]) for i in range(len(tops))]
