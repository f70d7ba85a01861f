#include "argonaut/phonemes/assembler.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace argonaut::phonemes {

std::string_view to_string(Incomplete reason) noexcept {
  switch (reason) {
    case Incomplete::none: return "complete";
    case Incomplete::superseded: return "its sender began another message";
    case Incomplete::timed_out: return "timed out waiting for the next frame";
    case Incomplete::conflict: return "two different frames claimed the same place";
    case Incomplete::evicted: return "too many messages in reception at once";
    case Incomplete::ended: return "the input ended";
  }
  return "?";
}

namespace {
// One multi-frame text in reception. Piece i sits at i * kMaxPayload in `bytes`.
struct Pending {
  bool active = false;
  const Profile* profile = nullptr;
  std::uint8_t from = 0;
  Segment segment;
  std::bitset<kMaxSegments> received;
  std::size_t frames = 0;
  std::array<std::uint8_t, kMaxSegments> length{};
  std::vector<char> bytes;  // kMaxSegments * Frame::kMaxPayload, allocated once
  Frame first;              // the earliest frame that arrived
  double last_end_s = 0;
  double longest_frame_s = 0;
  float snr_db = 0;
  std::uint32_t corrected = 0, rs_corrected = 0;
  std::uint64_t age = 0;  // arrival order of its first frame, for eviction
};

bool same_profile(const Profile* a, const Profile* b) noexcept {
  if (a == b) return true;
  return a && b && a->name == b->name;
}
}  // namespace

struct Assembler::Impl {
  AssemblerOptions options;
  std::vector<Pending> pending;
  std::vector<char> joined;  // the whole text of the one being handed out
  std::uint64_t clock = 0;

  void emit_single(const Frame& f, TextSink& sink) noexcept {
    Text t;
    t.complete = true;
    t.from = f.from;
    t.to = f.to;
    t.profile = f.profile;
    t.frames_received = 1;
    t.text = f.text();
    t.first = &f;
    t.start_s = f.start_s();
    t.end_s = f.end_s();
    t.snr_db = f.snr_db;
    t.corrected_symbols = f.corrected_symbols;
    t.rs_corrected_bytes = f.rs_corrected_bytes;
    sink.on_text(t);
  }

  // Hands out p (complete when reason is none) and frees its slot.
  void emit(Pending& p, Incomplete reason, TextSink& sink) noexcept {
    Text t;
    t.complete = reason == Incomplete::none;
    t.reason = reason;
    t.from = p.from;
    t.to = p.first.to;
    t.profile = p.profile;
    t.segment = p.segment;
    t.received = p.received;
    t.frames_received = p.frames;
    t.first = &p.first;
    t.start_s = p.first.start_s();
    t.end_s = p.last_end_s;
    t.snr_db = p.snr_db;
    t.corrected_symbols = p.corrected;
    t.rs_corrected_bytes = p.rs_corrected;
    if (t.complete) {
      std::size_t n = 0;
      for (std::size_t i = 0; i < p.segment.count; ++i) {
        const char* piece = p.bytes.data() + i * Frame::kMaxPayload;
        std::copy(piece, piece + p.length[i], joined.data() + n);
        n += p.length[i];
      }
      t.text = std::string_view(joined.data(), n);
    }
    p.active = false;
    sink.on_text(t);
  }

  Pending* find(const Profile* profile, std::uint8_t from) noexcept {
    for (auto& p : pending)
      if (p.active && p.from == from && same_profile(p.profile, profile)) return &p;
    return nullptr;
  }

  Pending& take_slot(TextSink& sink) noexcept {
    for (auto& p : pending)
      if (!p.active) return p;
    Pending* oldest = &pending.front();
    for (auto& p : pending)
      if (p.age < oldest->age) oldest = &p;
    emit(*oldest, Incomplete::evicted, sink);
    return *oldest;
  }

  void add(Pending& p, const Frame& f) noexcept {
    const std::size_t i = f.segment.index;
    const std::size_t n = std::min(f.length, Frame::kMaxPayload);
    std::copy(f.payload.begin(), f.payload.begin() + static_cast<std::ptrdiff_t>(n),
              p.bytes.begin() + static_cast<std::ptrdiff_t>(i * Frame::kMaxPayload));
    p.length[i] = static_cast<std::uint8_t>(n);
    p.received.set(i);
    ++p.frames;
    if (f.start_s() < p.first.start_s()) p.first = f;
    p.last_end_s = std::max(p.last_end_s, f.end_s());
    p.longest_frame_s = std::max(p.longest_frame_s, f.end_s() - f.start_s());
    p.snr_db = std::min(p.snr_db, f.snr_db);
    p.corrected += f.corrected_symbols;
    p.rs_corrected += f.rs_corrected_bytes;
  }

  bool same_piece(const Pending& p, const Frame& f) const noexcept {
    const std::size_t i = f.segment.index;
    const char* piece = p.bytes.data() + i * Frame::kMaxPayload;
    return p.length[i] == f.length && std::equal(piece, piece + f.length, f.payload.begin());
  }
};

Assembler::Assembler(const AssemblerOptions& options) : impl_(std::make_unique<Impl>()) {
  if (options.max_pending < 1 || options.max_pending > 256)
    throw std::invalid_argument("max_pending must be in [1, 256]");
  if (!(std::isfinite(options.gap_timeout_s) && options.gap_timeout_s > 0))
    throw std::invalid_argument("gap_timeout_s must be finite and > 0");
  impl_->options = options;
  impl_->pending.resize(options.max_pending);
  for (auto& p : impl_->pending) p.bytes.resize(kMaxSegments * Frame::kMaxPayload);
  impl_->joined.resize(kMaxSegments * Frame::kMaxPayload);
}

Assembler::~Assembler() = default;

void Assembler::push(const Frame& f, TextSink& sink) noexcept {
  if (!f.ok) return;
  Impl& m = *impl_;
  Pending* p = m.find(f.profile, f.from);
  const bool segmented = f.segment.segmented();
  // A sender speaks one text at a time on a band: another text from it ends the one before.
  if (p && (!segmented || p->segment.message_id != f.segment.message_id ||
            p->segment.count != f.segment.count)) {
    m.emit(*p, Incomplete::superseded, sink);
    p = nullptr;
  }
  if (!segmented) {
    m.emit_single(f, sink);
    return;
  }
  if (p && p->received.test(f.segment.index)) {
    if (m.same_piece(*p, f)) return;  // the same frame heard twice
    m.emit(*p, Incomplete::conflict, sink);
    return;
  }
  if (!p) {
    p = &m.take_slot(sink);
    p->active = true;
    p->profile = f.profile;
    p->from = f.from;
    p->segment = {f.segment.message_id, 0, f.segment.count};
    p->received.reset();
    p->frames = 0;
    p->first = f;
    p->last_end_s = f.end_s();
    p->longest_frame_s = 0;
    p->snr_db = f.snr_db;
    p->corrected = p->rs_corrected = 0;
    p->age = m.clock++;
  }
  m.add(*p, f);
  if (p->frames == p->segment.count) m.emit(*p, Incomplete::none, sink);
}

void Assembler::advance(double now_s, TextSink& sink) noexcept {
  Impl& m = *impl_;
  for (auto& p : m.pending)
    if (p.active && now_s - p.last_end_s > m.options.gap_timeout_s + p.longest_frame_s)
      m.emit(p, Incomplete::timed_out, sink);
}

void Assembler::finish(TextSink& sink) noexcept {
  Impl& m = *impl_;
  // Oldest first, so that texts come out in the order they began.
  for (;;) {
    Pending* oldest = nullptr;
    for (auto& p : m.pending)
      if (p.active && (!oldest || p.age < oldest->age)) oldest = &p;
    if (!oldest) return;
    m.emit(*oldest, Incomplete::ended, sink);
  }
}

}  // namespace argonaut::phonemes
