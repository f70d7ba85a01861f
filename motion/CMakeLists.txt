# motion: differential-drive kinematics, dynamics, Cornu-spiral trajectories, solvers, control,
# the robot train and sound seeking (DESIGN.md section 3). Links only direction's event types
# and Eigen, so it builds without audio, FFTW or Boost.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
argonaut_module(motion SOURCES
  src/kinematics.cpp
  src/dynamics.cpp
  src/spiral.cpp
  src/solver.cpp
  src/obstacles.cpp
  src/controller.cpp
  src/train.cpp
  src/seeking.cpp
  src/wire.cpp)
target_link_libraries(argonaut_motion PUBLIC argonaut::direction_events PRIVATE Eigen3::Eigen)
