"""The layout the compiled kernels and Python share: offsets into the kernels' vectors, the codes
they return, and the constants they take from the model and outcome tables (numba-free: importing it
compiles nothing, and ``sim.compile`` hashes its values into the kernels' cache key).

Conventions: a state ``x = [q, q']`` (10), ``q = [l1, l2, th1, th2, th3]`` [m, m, rad, rad, rad];
``p`` the model parameter vector (``RobotParams.vector()``, offsets ``P_*``); ``coeffs`` the
(4, degree + 1) monomial reference-path coefficients (degree 4: the paper's quartic); ``kp``, ``kd``
the PD gains [s^-2, s^-1] (``kp`` may carry disturbances after them, ``K_*``). Everything is
allocation-free inside the integration loop: scratch arrays live in a ``work`` vector (``W_*``).
"""

from ...model.impact_rule import ALL_MODES, FAILURE_NONE, MAX_MODE_PAIRS, MODE_LIFT, MODE_SLIDE, MODE_STICK
from ...model.params import MODEL_PARAMETERS
from ..outcomes import (
    OUTCOME_INTEGRATION_FAILED,
    OUTCOME_LIFT_OFF,
    OUTCOME_NO_TOUCHDOWN,
    OUTCOME_ROCKED_BACK,
    OUTCOME_SLIP,
    OUTCOME_TOUCHDOWN,
    OUTCOME_TRIP,
    TH3_LIMIT,
)

#: Re-exported for the kernels, which take every value from outside the engine through this module
#: (so that the cache key, which hashes this module's values, covers them).
__all__ = ["ALL_MODES", "FAILURE_NONE", "MAX_MODE_PAIRS", "MODE_LIFT", "MODE_SLIDE", "MODE_STICK",
           "OUTCOME_INTEGRATION_FAILED", "OUTCOME_TRIP", "TH3_LIMIT"]

# --- the model parameter vector p (``MODEL_PARAMETERS``) --------------------------------------------
P_RADIUS = MODEL_PARAMETERS.index("radius")   # foot radius R [m]

# --- offsets into the work vector ------------------------------------------------------------------
W_D = 0        # D(q), 5x5 row-major
W_H = 25       # H(q, q'), 5
W_TAU = 30     # torques Gamma, 4 [N, N, N m, N m]
W_E = 34       # output errors e, 4
W_L = 38       # Cholesky factor of D, 5x5
W_RHS = 63     # B Gamma - H, 5
# W_J, W_A, W_FOOT, W_SJ in a row, the order of the generated ``event_terms`` (and W_J, W_A of
# ``com_terms``), which fill them in one call; W_D, W_H likewise for ``plant_terms``.
W_J = 68       # CoM Jacobian, 2x5
W_A = 78       # CoM acceleration bias, 2
W_FOOT = 80    # swing foot (x, height) [m]
W_SJ = 82      # swing-foot Jacobian, 2x5
W_R = 92       # ground reaction (R_x, R_y) [N]
W_COM = 94     # CoM (x_G, y_G) [m]
W_Z = 96       # the unactuated row of the dynamics: D[4, :], H[4]
W_CQ = 102     # q'' = cq th3'' + vq under the tracking law: cq, 5
W_VQ = 107     # and vq, 5
W_XM = 112     # the state the controller measures (disturbed loop), 10
W_FM = 122     # the controller's own [q', q''] there, 10
W_TRIG = 132   # sines and cosines of the right-hand side's angles (``biped.cached_sincos``), 2x3
W_TRIG_BASE = 138  # their cache: per angle the last one computed, its sine and its cosine, 3x3 (NaN: none)
W_SIZE = 147

# --- settings vector ---------------------------------------------------------------------------------
S_TORQUE_FREE = 0   # 1.0: apply no torques
S_FRICTION = 1      # Coulomb coefficient (inf: no slip test) [-]
S_MASS = 2          # total mass M [kg]
S_GRAVITY = 3       # g [m s^-2]
S_TH3_GUARD = 4     # th3 where the touchdown test is switched on [rad]
S_LANDING = 5       # height of the level the swing foot lands on [m]
S_RTOL = 6
S_ATOL = 7
S_BEHIND = 8        # height of the ground under the swing foot while th3 > 0 [m]
S_TRIP_CHECK = 9    # 1.0: at the guard the swing foot must be above S_LANDING (else OUTCOME_TRIP)
S_EDGE_MODE = 10    # where a drop's lower level begins (run_steps): EDGE_SWING_CROSSING, EDGE_TRAILING_CONTACT, EDGE_DISTANCE
S_EDGE_DISTANCE = 11  # EDGE_DISTANCE: the edge's distance ahead of the stance foot's foothold [m]
S_SIZE = 12

# --- the step edge of a drop (S_EDGE_MODE) ------------------------------------------------------------
EDGE_SWING_CROSSING = 0    # th3 = 0 (D30): the swing foot is over the upper level while th3 > 0
EDGE_TRAILING_CONTACT = 1  # the stance foot's contact at the impact: the upper tread ends under the trailing foot
EDGE_DISTANCE = 2          # S_EDGE_DISTANCE ahead of the foothold the stance foot landed on

# --- disturbances, carried in ``kp`` after its four gains (a 4-vector kp: none) ---------------------
# The disturbed closed loop (``disturbed_accelerations``): the controller computes its torques with its
# own model, at the state it measures; the torques saturate; the plant (``p``) integrates them.
K_MODE = 4        # 1.0: torque limits only (the controller's model is the plant's, exact sensors); 2.0: full
K_LIMIT = 5       # torque limits, 4 [N, N, N m, N m] (inf: none)
K_NOISE = 9       # sensor offsets of th3 and the five rates, 6 [rad; m/s, m/s, rad/s, rad/s, rad/s]
K_MODEL = 15      # the controller's model parameters (its ``p``), to the end of kp

# --- events of integrate_step --------------------------------------------------------------------------
EV_ROCKED_BACK = 0
EV_LIFT_OFF = 1
EV_SLIP = 2
EV_TOUCHDOWN = 3    # the guard in phase 0
EV_BEYOND_RANGE = 4 # |th3| passed TH3_LIMIT
EV_FOOT_RISES = 5   # phase 1: the swing foot's height passed a minimum above the landing level
N_EVENTS = 6
#: Direction of each event (scipy's convention: +1 upward crossings only, -1 downward only).
EVENT_DIRECTIONS = (1.0, -1.0, -1.0, -1.0, -1.0, 1.0)
#: The outcome (code of ``sim.outcomes.OUTCOMES``) of a step that event k ends.
EVENT_OUTCOMES = (OUTCOME_ROCKED_BACK, OUTCOME_LIFT_OFF, OUTCOME_SLIP,
                  OUTCOME_TOUCHDOWN, OUTCOME_NO_TOUCHDOWN, OUTCOME_NO_TOUCHDOWN)
#: The events whose failure can already hold where a step starts, in the order they are named
#: there: an event k fails at t0 when EVENT_DIRECTIONS[k] g_k(t0) > 0 (the side a crossing leads to).
START_CHECKS = (EV_LIFT_OFF, EV_SLIP, EV_ROCKED_BACK, EV_BEYOND_RANGE)

# --- the impact: its contact modes, their orders and tolerances are ``model.impact_rule``'s (imported
# above: MODE_*, ALL_MODES, MAX_MODE_PAIRS, FAILURE_NONE), which the kernels compile (D310).
#: Floats of the impact's scratch vector: hip 0-1, its Jacobian 2-11, De 12-60, contact Jacobians 61-88.
IMPACT_WORK = 89

# --- run_steps' records ---------------------------------------------------------------------------------
#: Columns of sample_step's rows (hybrid.TRAJECTORY_COLUMNS, with com_x and contact_x shifted).
N_COLUMNS = 26
#: Where a run stands between two ``run_steps`` calls (its ``carry``, read at the start and written at
#: the end): the index of the next step, the time, the frame's origin (x, y), the height the last step
#: landed on, and the x where the upper tread the next swing foot leaves ends (-inf: none).
C_STEP = 0
C_T = 1
C_X_ORIGIN = 2
C_Y_ORIGIN = 3
C_LANDING_BEFORE = 4
C_TREAD_X = 5
C_SIZE = 6
#: Columns of run_steps' per-step float records.
R_T_START = 0
R_DURATION = 1
R_XI_START = 2
R_XI_PRE = 3
R_TH3_PRE = 4
R_DTH3_PRE = 5
R_TRACKING = 6
R_MIN_RY = 7
R_MAX_RATIO = 8
R_X_ORIGIN = 9
R_LANDING = 10
R_Y_ORIGIN = 11
R_CLEARANCE = 12
R_BELOW = 13      # time the swing foot spent below the ground under it [s]
R_TREAD = 14      # lowest swing-foot height above the upper tread it leaves after a drop (inf: none) [m]
R_EDGE = 15       # x of the edge of the drop the step lands on, step frame (NaN: none or th3 = 0) [m]
R_SIZE = 16
#: Columns of its integer records: the integration's outcome code, how the step ended (below), the
#: impact's (landing, trailing) mode codes and whether its mode pair was consistent.
I_OUTCOME = 0
I_END = 1
I_LANDING_MODE = 2
I_TRAILING_MODE = 3
I_SIZE = 4
END_NEXT = 0      # touchdown and an admissible impact: the run goes on
END_OUTCOME = 1   # the integration ended the step otherwise (the outcome code says how)
END_SCUFF = 2     # touchdown, but the swing foot went below the ground during the step (scuff)
END_IMPACT = 3    # the impact is not admissible
END_DIG = 4       # the swing foot, leaving the upper tread after a drop, went into it (dig)
END_OFF_EDGE = 5  # the stance foot rolled past the edge of the upper tread before the impact (off_edge)
