argonaut_test(motion_kinematics_test SOURCES kinematics_test.cpp LIBS argonaut::motion)
argonaut_test(motion_spiral_test SOURCES spiral_test.cpp LIBS argonaut::motion)
argonaut_test(motion_dynamics_test SOURCES dynamics_test.cpp LIBS argonaut::motion)
argonaut_test(motion_solver_test SOURCES solver_test.cpp LIBS argonaut::motion)
