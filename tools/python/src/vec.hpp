// 3-vectors and lists of them from Python sequences (tuples, lists, (n, 3) arrays).
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cmath>
#include <string>
#include <vector>

#include <argonaut/audio/channel_sim.hpp>

namespace argonaut::python {

/// (x, y, z) or (x, y) (z = 0), finite, metres. ValueError naming `what` otherwise.
inline audio::Vec3 to_vec3(const pybind11::handle& obj, const std::string& what) {
  namespace py = pybind11;
  if (!py::isinstance<py::sequence>(obj) && !py::isinstance<py::array>(obj))
    throw py::value_error(what + ": needs (x, y, z) in metres");
  const py::tuple seq(py::reinterpret_borrow<py::object>(obj));
  if (seq.size() != 2 && seq.size() != 3)
    throw py::value_error(what + ": needs (x, y, z) in metres, got " +
                          std::to_string(seq.size()) + " values");
  double v[3] = {0, 0, 0};
  for (std::size_t i = 0; i < seq.size(); ++i) {
    try {
      v[i] = seq[i].cast<double>();
    } catch (const py::cast_error&) {
      throw py::value_error(what + ": coordinates must be numbers (metres)");
    }
    if (!std::isfinite(v[i])) throw py::value_error(what + ": coordinates must be finite");
  }
  return {v[0], v[1], v[2]};
}

inline std::vector<audio::Vec3> to_vec3_list(const pybind11::handle& obj,
                                             const std::string& what) {
  namespace py = pybind11;
  std::vector<audio::Vec3> out;
  std::size_t i = 0;
  for (const auto item : py::iter(obj)) out.push_back(to_vec3(item, what + "[" + std::to_string(i++) + "]"));
  if (out.empty()) throw py::value_error(what + ": at least one position");
  return out;
}

inline pybind11::tuple from_vec3(const audio::Vec3& v) { return pybind11::make_tuple(v.x, v.y, v.z); }

}  // namespace argonaut::python
