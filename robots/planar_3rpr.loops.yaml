# Loops of planar_3rpr.urdf (exercise 6.2): legs 2 and 3 end on the platform. Keys as in
# Gepetto's example-parallel-robots robot.yaml; reference is robojac's: an assembly with the
# platform at p = (1, 0.6), phi = 0.6 (closed to 1e-9 at load). At phi = 0 the three legs
# meet in one point for every p near there: a parallel singularity.
closed_loop: [[platform_b2, leg2_end], [platform_b3, leg3_end]]
type: [6d, 6d]
name_mot: [rho1, rho2, rho3]
reference: {a1: 0.2977443897, rho1: 0.9051540103, b1: 0.3022556103,
            a2: 2.3844433672, rho2: 0.8798479326, b2: -1.7844433672,
            a3: -1.8248325843, rho3: 0.6740317262, b3: 2.4248325843}
