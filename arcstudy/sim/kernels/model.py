"""The generated model functions the kernels call, compiled: ``<name>_at(x, p, out, offset)``
writes the function at the state x (q = x[:5], q' = x[5:]; qe = x[:7]) into ``out[offset:offset +
size]`` (``arcstudy.model.generated.biped``, emitted by ``model.codegen`` from the derivation).
Scalars and an offset instead of array slices (``x[:5]``, ``work[a:b]``) were measured to cut a
generated row's call from 0.20 to 0.06 us (slices cost numba a view and its reference counting);
each is a ``leaf`` (no reference counting of its arrays at all, ``jit``).
"""

from ...model.generated import biped as generated
from .jit import leaf

mass_matrix_at = leaf(generated.mass_matrix_at)
bias_at = leaf(generated.bias_at)
zero_dynamics_row_at = leaf(generated.zero_dynamics_row_at)
# with their sines and cosines handed in (``derivation.EMIT_TRIG``), those of TRIG_ANGLES in turn
TRIG_ANGLES = generated.TRIG_ANGLES
zero_dynamics_row_trig_at = leaf(generated.zero_dynamics_row_trig_at)
com_trig_at = leaf(generated.com_trig_at)
event_terms_trig_at = leaf(generated.event_terms_trig_at)
plant_terms_trig_at = leaf(generated.plant_terms_trig_at)
com_at = leaf(generated.com_at)
com_jacobian_at = leaf(generated.com_jacobian_at)
com_accel_bias_at = leaf(generated.com_accel_bias_at)
momentum_row_at = leaf(generated.momentum_row_at)
swing_foot_at = leaf(generated.swing_foot_at)
swing_foot_jacobian_at = leaf(generated.swing_foot_jacobian_at)
hip_at = leaf(generated.hip_at)
hip_jacobian_at = leaf(generated.hip_jacobian_at)
mass_matrix_ext_at = leaf(generated.mass_matrix_ext_at)
contact_jacobians_ext_at = leaf(generated.contact_jacobians_ext_at)
# several functions from one call, each output bitwise its own function's (``derivation.MERGED``)
com_terms_at = leaf(generated.com_terms_at)        # com_jacobian, com_accel_bias
event_terms_at = leaf(generated.event_terms_at)    # those, swing_foot, swing_foot_jacobian
plant_terms_at = leaf(generated.plant_terms_at)    # mass_matrix, bias
