# Loops of five_bar.urdf: the end of distal link 2 meets the tool point of distal link 1
# (a 3-D point closure: a revolute joint in the plane; its z row is always 0, so the
# constraint Jacobian has rank 2, not 3). Reference: q1 = 1.7, q2 = 1.2, elbows out.
closed_loop: [[tool, distal2_end]]
type: [3d]
name_mot: [q1, q2]
reference: {q1: 1.7, p1: -1.0603200431, q2: 1.2, p2: 1.2365760573}
