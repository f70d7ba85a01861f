// Umbrella header of argonaut::phonemes: the tonal language of the robots.
#pragma once
#include "argonaut/phonemes/alphabet.hpp"
#include "argonaut/phonemes/assembler.hpp"
#include "argonaut/phonemes/frame.hpp"
#include "argonaut/phonemes/link.hpp"
#include "argonaut/phonemes/profile.hpp"
#include "argonaut/phonemes/receiver.hpp"
#include "argonaut/phonemes/synth.hpp"
