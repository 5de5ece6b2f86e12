# The tendon robot of xjoint2.robot (its parameters, one source) with 6 X-joints
# in series: the tendon paper's Section 6 for n = 6. Keys given here replace
# the base file's.
extends = xjoint2
robot = xjoint6
num_joints = 6
