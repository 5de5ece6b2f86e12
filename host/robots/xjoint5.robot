# The tendon robot of xjoint2.robot (its parameters, one source) with 5 X-joints
# in series: the tendon paper's Section 6 for n = 5. Keys given here replace
# the base file's.
extends = xjoint2
robot = xjoint5
num_joints = 5
