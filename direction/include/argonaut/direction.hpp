// Umbrella header of argonaut::direction.
#pragma once
#include "argonaut/direction/cue.hpp"
#include "argonaut/direction/estimator.hpp"
#include "argonaut/direction/events.hpp"
#include "argonaut/direction/gcc_phat.hpp"
#include "argonaut/direction/geometry.hpp"
#include "argonaut/direction/music.hpp"
#include "argonaut/direction/srp_phat.hpp"
#include "argonaut/direction/tracker.hpp"
#include "argonaut/direction/wire.hpp"
