# Two-link planar arm of Nguyen, Ha and Nguyen, "A chattering-free variable
# structure controller for tracking of robotic manipulators", Section 4.
#
# The one source of these parameters: the simulator, the firmware and the
# identification tool all read this file, and tests/unit check that they agree.
# Format: `key = value` or `key = [v1, v2, ...]`, SI units named in the key,
# `#` starts a comment. Unknown keys are errors.
#
# Frames: the arm moves in a vertical plane; q1 is measured from the horizontal
# x axis, q2 relative to link 1; gravity acts along -y (the paper's g1, g2).
robot = arm2
model = planar2r
num_joints = 2
gravity_m_s2 = 9.81
link_length_m = [0.203, 0.1524]        # l1, l2
com_distance_m = [0.1554, 0.0818]      # lg1, lg2 from the joint axis
mass_kg = [0.3936, 0.0946]             # m1, m2
inertia_com_kgm2 = [0.00114, 0.0003]   # J1, J2 about the link's centre of mass

# Payload at the tip of link 2: a point mass m_t at distance l2 plus inertia J_t.
# The nominal model (what the controller knows) has none; the bounds are the
# paper's payload box used for the gain bound of eq. (13).
payload_mass_kg = 0
payload_inertia_kgm2 = 0
payload_mass_max_kg = 0.294
payload_inertia_max_kgm2 = 0.001

# Joint friction, tau_f = viscous * qd + coulomb * tanh(qd / coulomb_vel_scale).
# The paper's arm has none.
viscous_nm_s_rad = [0, 0]
coulomb_nm = [0, 0]
coulomb_vel_scale_rad_s = 0.01

# Limits (not in the paper). tau_max is high enough that the Section 4 runs
# are never clipped at the 1 kHz-feasible gain; the firmware counts every clamp.
tau_max_nm = [50, 50]
qd_max_rad_s = [20, 20]
q_min_rad = [-3.1416, -3.1416]
q_max_rad = [3.1416, 3.1416]

# The simulator's RK4 steps per 1 ms period (rcs-sim, docs/integrator.md): the
# smooth laws' figures stay within 1e-9 rad of ten at one step, but the sgn
# law's and the paper gain's chattering ones move by more at any count.
sim_substeps = 10
