"""What the SciPy comparisons share: the absolute tolerances emff gives CVODE for the paper's closed loop
(sim::simulate_closed_loop: rtol times each state's physical scale), so that SciPy is held to the same accuracy."""
import numpy as np

R0_M, SPIN_RAD_S = 7.5, 2 * np.pi / 7200


def state_scales(x0):
    """The 22 states' scales: r0 for r, 1 rad for the angles, r0·Ω for ṙ, Ω for the rates, |RW-3 rate| for δ̇3, ε̇3."""
    scale = np.ones(22)
    scale[0] = R0_M
    scale[11:20] = SPIN_RAD_S
    scale[11] = R0_M * SPIN_RAD_S
    scale[20:22] = abs(x0[11 + 9])
    return scale
