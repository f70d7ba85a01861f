// argonaut motion: differential-drive kinematics and dynamics, Cornu-spiral trajectories,
// synthesis, control, the robot train and sound seeking (paper sections 2-4, docs/MOTION.md).
#pragma once

#include "argonaut/motion/controller.hpp"
#include "argonaut/motion/dynamics.hpp"
#include "argonaut/motion/obstacles.hpp"
#include "argonaut/motion/seeking.hpp"
#include "argonaut/motion/solver.hpp"
#include "argonaut/motion/spiral.hpp"
#include "argonaut/motion/train.hpp"
#include "argonaut/motion/types.hpp"
