#include "file_source.hpp"

#include "interrupt.hpp"

namespace argonaut::tools {

FileSource::FileSource(const std::string& path, std::size_t block_frames)
    : reader_(path), name_(path), block_frames_(block_frames) {
  if (reader_.is_stream()) {
    audio::set_stream_interrupt_check(&stop_requested);
    install_stop_handler();
  }
}

const audio::BlockView* FileSource::next() {
  if (stop_requested()) return nullptr;
  return reader_.read(block_frames_);
}

}  // namespace argonaut::tools
