#include "file_source.hpp"

#include "interrupt.hpp"

namespace argonaut::tools {

const audio::BlockView* FileSource::next() {
  if (stop_requested()) return nullptr;
  return reader_.read(block_frames_);
}

}  // namespace argonaut::tools
