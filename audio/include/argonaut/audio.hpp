// Umbrella header of argonaut::audio.
#pragma once
#include "argonaut/audio/block.hpp"
#include "argonaut/audio/channel_sim.hpp"
#include "argonaut/audio/file.hpp"
#include "argonaut/audio/live.hpp"
#include "argonaut/audio/resample.hpp"
#include "argonaut/audio/ring.hpp"
