# Loops of delta.urdf: legs 2 and 3 end on the platform (6-D closures); leg 1 carries it.
# Reference: every hip at 0.4 rad, the platform centred at z = -0.3792 m below the base.
closed_loop: [[platform_b2, leg2_end], [platform_b3, leg3_end]]
type: [6d, 6d]
name_mot: [hip1, hip2, hip3]
reference: {hip1: 0.4, elbow1_y: 0.4370842088, wrist1_y: -0.8370842088,
            hip2: 0.4, elbow2_y: 0.4370842088, wrist2_y: -0.8370842088,
            hip3: 0.4, elbow3_y: 0.4370842088, wrist3_y: -0.8370842088}
