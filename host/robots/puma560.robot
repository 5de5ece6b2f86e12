# Puma 560, as in the Robotics Toolbox model (Corke, "A computer tool for
# simulation and analysis: the Robotics Toolbox for MATLAB"; values of
# roboticstoolbox-python 1.5 rtb.models.DH.Puma560(), ../shared/robots/puma560.md).
# Standard DH with the Paul and Zhang frames: A_i = Rz(q_i + offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i).
#
# The one source of these parameters for the simulator, the firmware and the
# identification tool. SI units; angles in rad. Per-link vectors list joint 1 first.
robot = puma560
model = serial_dh
convention = standard
num_joints = 6
gravity_vector_m_s2 = [0, 0, -9.81]
joint_prismatic = [0, 0, 0, 0, 0, 0]           # 0 revolute, 1 prismatic
dh_a_m = [0, 0.4318, 0.0203, 0, 0, 0]
dh_d_m = [0.67183, 0, 0.15005, 0.4318, 0, 0]   # d1 = 0.67183: the pedestal (26.45 in)
dh_alpha_rad = [1.5707963267948966, 0, -1.5707963267948966, 1.5707963267948966, -1.5707963267948966, 0]
dh_offset = [0, 0, 0, 0, 0, 0]                 # rad (revolute) or m (prismatic)
# Joint limits: [-160 160], [-45 225], [-225 45], [-110 170], [-100 100], [-266 266] deg.
q_min_rad = [-2.792526803190927, -0.7853981633974483, -3.9269908169872414, -1.9198621771937625, -1.7453292519943295, -4.642575810304916]
q_max_rad = [2.792526803190927, 3.9269908169872414, 0.7853981633974483, 2.9670597283903604, 1.7453292519943295, 4.642575810304916]

# Link inertial data: centre of mass and inertia about it, both in link frame {i}.
mass_kg = [0, 17.4, 4.8, 0.82, 0.34, 0.09]
com_m = [0, 0, 0,   -0.3638, 0.006, 0.2275,   -0.0203, -0.0141, 0.07,   0, 0.019, 0,   0, 0, 0,   0, 0, 0.032]
# Per link: Ixx Iyy Izz Ixy Iyz Ixz (kg m^2).
inertia_kgm2 = [0, 0.35, 0, 0, 0, 0,   0.13, 0.524, 0.539, 0, 0, 0,   0.066, 0.086, 0.0125, 0, 0, 0,   0.0018, 0.0013, 0.0018, 0, 0, 0,   0.0003, 0.0004, 0.0003, 0, 0, 0,   0.00015, 0.00015, 0.00004, 0, 0, 0]

# Drives, motor side (the toolbox's Jm, G, B, Tc+, Tc-). Referred to the link
# the toolbox adds G^2 Jm to the inertia diagonal, G^2 B qd and |G| Tc (Tc+ for
# qd > 0, Tc- for qd < 0, nothing at qd = 0) to the torque.
motor_inertia_kgm2 = [0.0002, 0.0002, 0.0002, 3.3e-05, 3.3e-05, 3.3e-05]
gear_ratio = [-62.6111, 107.815, -53.7063, 76.0364, 71.923, 76.686]
viscous_motor_nm_s_rad = [0.00148, 0.000817, 0.00138, 7.12e-05, 8.26e-05, 3.67e-05]
coulomb_pos_motor_nm = [0.395, 0.126, 0.132, 0.0112, 0.00926, 0.00396]
coulomb_neg_motor_nm = [-0.435, -0.071, -0.105, -0.0169, -0.0145, -0.0105]

# Named poses.
pose_qz = [0, 0, 0, 0, 0, 0]
pose_qr = [0, 1.5707963267948966, -1.5707963267948966, 0, 0, 0]
pose_qs = [0, 0, -1.5707963267948966, 0, 0, 0]
pose_qn = [0, 0.7853981633974483, -3.141592653589793, 0, 0.7853981633974483, 0]

# Limits (not in the toolbox model). Link-side torque limits with room for the
# 2 kg payload of the tracking scenario; the firmware counts every clamp.
tau_max_nm = [200, 300, 150, 30, 30, 30]
qd_max_rad_s = [4, 4, 4, 8, 8, 8]

# Payload box of the controller's gain bound (SMC paper eq. 13): a point mass
# of up to payload_mass_max_kg at payload_com_m in the last link's frame (the
# flange). The nominal model carries no payload.
payload_mass_max_kg = 2.5
payload_com_m = [0, 0, 0]

# The simulator's integrator (rcs-sim, docs/integrator.md): one step of
# Tsitouras's fifth-order rule per 1 ms period, 6 accel calls, keeps the figures
# of `make run` within 1e-9 rad of RK4 at ten steps (40 calls); RK4 needs two (8).
sim_integrator = tsit5
sim_substeps = 1
