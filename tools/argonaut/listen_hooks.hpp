// Extension points of `argonaut listen`, so that other modules (direction) can add options and
// annotate messages without listen knowing them. add_listen_extras() is defined in
// listen_direction.cpp when the direction module is built, else in listen_plain.cpp.
#pragma once

#include <functional>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <argonaut/audio/block.hpp>
#include <argonaut/phonemes/frame.hpp>

#include "block_source.hpp"

namespace argonaut::tools {

struct ListenExtras {
  std::function<void()> prepare;                                          ///< after parsing
  std::function<void(const BlockSource&)> begin_file;                     ///< each input
  std::function<void(const audio::BlockView&)> on_block;                  ///< every block read
  std::function<void(const phonemes::Frame&, nlohmann::json&)> annotate;  ///< each frame (JSON)
  bool annotate_text = false;
  bool hear_first_channel = false;  ///< set by prepare: listen on channel 0 only (--array)
};

void add_listen_extras(CLI::App& cmd, ListenExtras& extras);

}  // namespace argonaut::tools
