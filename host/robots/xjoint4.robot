# The tendon robot of xjoint2.robot (its parameters, one source) with 4 X-joints
# in series: the tendon paper's Section 6 for n = 4. Keys given here replace
# the base file's.
extends = xjoint2
robot = xjoint4
num_joints = 4
