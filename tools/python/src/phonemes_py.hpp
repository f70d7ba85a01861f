// What the hearing bindings share with the phonemes bindings.
#pragma once

#include <pybind11/pybind11.h>

#include <argonaut/phonemes/profile.hpp>

namespace argonaut::python {
/// A profile from a name or a Profile object (TypeError otherwise).
phonemes::Profile profile_of(const pybind11::handle& obj);
}  // namespace argonaut::python
