# Under-actuated tendon-driven manipulator of two X-joints (anti-parallelograms)
# of Testard, Chevallereau and Wenger, "Dynamics and computed torque control
# stability of an under-actuated tendon-driven manipulator", IFToMM WC 2023
# ("the tendon paper"), Sections 2-3: the data of their prototype.
#
# One source of these parameters for the host model (host/include/rcs/tendon.hpp,
# which derives the kinematics and states the equations) and the tools.
# Format: `key = value` or `key = [v1, v2]`, SI units named in the key, `#` starts
# a comment. Unknown keys are errors. rcs-tendon --n N runs the same joints with
# N = 2..6 X-joints in series.
#
# Frames: joint 1's base bar is fixed, its midpoint the origin, x along the bar
# (left end at -b/2), y towards the top; alpha_i is the angle of joint i's top
# bar relative to its base bar (positive: the robot bends left, to the side of
# the left tendon).
robot = xjoint2
model = xjoint
num_joints = 2

bar_length_m = 0.05          # b: base and top bars
diagonal_length_m = 0.1      # L: the crossed bars
# Bars are uniform slender rods (COM at the midpoint, I = m l^2 / 12).
top_bar_mass_kg = 0.162
diagonal_bar_mass_kg = 0.026

# Springs (not stated in the paper, our choice): one along each lateral side of
# each joint, bar end to bar end, all identical; at their free length in the
# straight configuration (`straight` = sqrt(L^2 - b^2) = 0.0866 m), so they carry
# no preload at rest and the equilibrium at rest is alpha = 0.
spring_stiffness_n_m = 600
spring_rest_length_m = straight

# Tendon routing (not stated in the paper, our choice): each tendon leaves the
# fixed base bar at its end through an eyelet, runs over pulleys of this radius
# centred at the ends of the top bars of joints 1..n, on their inner side (towards
# the robot's axis), and is tied to the last pulley. 0 is point routing.
# Fitted (rcs-tendon fit: a golden-section search on r of the static equilibrium
# for step_tension_after_n) to the paper's steady state step_steady_state_deg:
# r = 3.8026 mm, kept to 0.1 mm; it gives [13.68, 12.56] deg (paper [14.0, 12.4]).
pulley_radius_m = 0.0038

# Viscous friction f_v of each of the 4 pivots of a joint (eq. 1).
pivot_viscous_nm_s_rad = 0.02
# The paper neglects gravity; > 0 acts along -y of the base frame.
gravity_m_s2 = 0

# The paper's open-loop experiment (Section 3, Fig. 2): from rest at alpha = 0
# under [10, 10] N, a step to [20, 10] N; its steady state [14.0, 12.4] deg.
step_tension_before_n = [10, 10]
step_tension_after_n = [20, 10]
step_steady_state_deg = [14.0, 12.4]

# The simulator's integrator (rcs-sim, docs/integrator.md): the stiffest robot.
# Two steps of Tsitouras's fifth-order rule per 1 ms period (12 accel calls)
# keep the figures of `make run` within 1e-9 rad of RK4 at ten (40 calls); no
# RK4 count below ten does.
sim_integrator = tsit5
sim_substeps = 2
