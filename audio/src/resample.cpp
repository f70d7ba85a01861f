// Sample-rate conversion through libsoxr.
//
// libsoxr's linear-phase filters are delay-compensated at the start of a stream (the first output
// sample corresponds to input time 0); its output comes in bursts of one filter block. The
// Resampler therefore feeds soxr in small chunks and keeps a preallocated FIFO of produced but not
// yet delivered samples, so the caller sees a steady stream and nothing allocates after the
// constructor (soxr's own FIFOs stay within their initial size for chunks this small).
#include "argonaut/audio/resample.hpp"

#include <soxr.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "resample_core.hpp"

namespace argonaut::audio {
namespace {
constexpr std::size_t kChunkIn = 256;  // input samples per soxr_process call
constexpr std::size_t kTmpOut = 1024;  // soxr output scratch per call (soxr never exceeds it)
}  // namespace

struct Resampler::Impl {
  soxr_t soxr = nullptr;
  std::vector<float> tmp;
  std::vector<float> fifo;  // ring of produced, undelivered samples
  std::size_t head = 0, count = 0;
  std::size_t burst = 0;  // bound on samples soxr may produce beyond the input's share
  bool flushed = false;
  std::size_t discard = 0;  // outputs of the priming silence still to drop (see the constructor)

  ~Impl() {
    if (soxr) soxr_delete(soxr);
  }

  void push(const float* data, std::size_t n) noexcept {
    const std::size_t dropped = std::min(n, discard);
    discard -= dropped;
    data += dropped;
    n -= dropped;
    for (std::size_t i = 0; i < n; ++i) {
      fifo[(head + count) % fifo.size()] = data[i];
      ++count;
    }
  }
  std::size_t pop(float* out, std::size_t max) noexcept {
    const std::size_t n = std::min(max, count);
    for (std::size_t i = 0; i < n; ++i) {
      out[i] = fifo[head];
      head = (head + 1) % fifo.size();
    }
    count -= n;
    return n;
  }
  std::size_t free_space() const noexcept { return fifo.size() - count; }

  // One soxr call; in == nullptr flushes. Returns input consumed.
  std::size_t step(const float* in, std::size_t ilen, std::size_t& produced) noexcept {
    const std::size_t olen = std::min(tmp.size(), free_space());
    std::size_t idone = 0, odone = 0;
    soxr_process(soxr, in, ilen, in ? &idone : nullptr, tmp.data(), olen, &odone);
    push(tmp.data(), odone);
    produced = odone;
    return idone;
  }
};

Resampler::Resampler(double input_rate_hz, double output_rate_hz, ResampleQuality quality)
    : input_rate_hz_(input_rate_hz),
      output_rate_hz_(output_rate_hz),
      impl_(std::make_unique<Impl>()) {
  if (!(input_rate_hz > 0) || !(output_rate_hz > 0) || !std::isfinite(input_rate_hz) ||
      !std::isfinite(output_rate_hz))
    throw std::invalid_argument("Resampler: rates must be > 0 (got " +
                                std::to_string(input_rate_hz) + " -> " +
                                std::to_string(output_rate_hz) + " Hz)");
  const double ratio = output_rate_hz / input_rate_hz;
  if (ratio > 256.0 || ratio < 1.0 / 256.0)
    throw std::invalid_argument("Resampler: ratio " + std::to_string(ratio) +
                                " outside [1/256, 256]");
  soxr_error_t err = nullptr;
  const soxr_io_spec_t io = soxr_io_spec(SOXR_FLOAT32_I, SOXR_FLOAT32_I);
  const unsigned long recipe = quality == ResampleQuality::low      ? SOXR_LQ
                               : quality == ResampleQuality::medium   ? SOXR_MQ
                               : quality == ResampleQuality::high     ? SOXR_HQ
                                                                      : SOXR_VHQ;
  const soxr_quality_spec_t q = soxr_quality_spec(recipe, 0);
  const soxr_runtime_spec_t rt = soxr_runtime_spec(1);
  impl_->soxr = soxr_create(input_rate_hz, output_rate_hz, 1, &err, &io, &q, &rt);
  if (err || !impl_->soxr)
    throw std::invalid_argument(std::string("Resampler: soxr_create failed: ") +
                                (err ? err : "unknown"));
  impl_->tmp.resize(kTmpOut + static_cast<std::size_t>(std::ceil(kChunkIn * ratio)) + 16);
  impl_->burst = detail::resampler_burst_bound(ratio);
  impl_->fifo.resize(impl_->burst + impl_->tmp.size() * 2);
  prime(input_rate_hz, output_rate_hz);
}

// libsoxr grows its FIFOs with realloc during its first calls (up to a filter block and its
// FIFO_MIN): to keep process() free of allocation from the first sample, a second of silence
// goes through here, in the chunks process() uses, and its output is dropped. soxr is linear
// and time-invariant, so after dropping exactly the outputs the silence makes (its duration at
// the output rate: whole samples for whole-number rates), what follows is the output a fresh
// resampler would give.
void Resampler::prime(double input_rate_hz, double output_rate_hz) {
  Impl& m = *impl_;
  const auto n_in = static_cast<std::size_t>(std::llround(input_rate_hz));
  const std::vector<float> silence(kChunkIn, 0.0f);
  std::size_t produced_total = 0;
  for (std::size_t pos = 0; pos < n_in;) {
    const std::size_t n = std::min(kChunkIn, n_in - pos);
    std::size_t produced = 0;
    const std::size_t olen = m.tmp.size();
    std::size_t idone = 0;
    soxr_process(m.soxr, silence.data(), n, &idone, m.tmp.data(), olen, &produced);
    produced_total += produced;
    pos += idone;
    if (idone == 0 && produced == 0) break;
  }
  const auto owed = static_cast<std::size_t>(
      std::llround(static_cast<double>(n_in) * output_rate_hz / input_rate_hz));
  m.discard = owed > produced_total ? owed - produced_total : 0;
}

Resampler::~Resampler() = default;

std::size_t Resampler::max_output(std::size_t input_frames) const noexcept {
  return static_cast<std::size_t>(std::ceil(static_cast<double>(input_frames) * ratio())) +
         impl_->burst;
}

std::size_t Resampler::process(std::span<const float> in, std::span<float> out) noexcept {
  Impl& m = *impl_;
  std::size_t written = m.pop(out.data(), out.size());
  std::size_t pos = 0;
  while (pos < in.size() && !m.flushed) {
    const std::size_t n = std::min(kChunkIn, in.size() - pos);
    std::size_t produced = 0;
    const std::size_t used = m.step(in.data() + pos, n, produced);
    pos += used;
    written += m.pop(out.data() + written, out.size() - written);
    if (used == 0 && produced == 0 && m.free_space() == 0) break;  // caller is not draining
  }
  return written;
}

std::size_t Resampler::flush(std::span<float> out) noexcept {
  Impl& m = *impl_;
  std::size_t written = m.pop(out.data(), out.size());
  m.flushed = true;
  for (;;) {
    if (m.free_space() == 0) break;
    std::size_t produced = 0;
    m.step(nullptr, 0, produced);
    written += m.pop(out.data() + written, out.size() - written);
    if (produced == 0) break;
  }
  return written;
}

namespace detail {

std::size_t resampler_burst_bound(double ratio) {
  // soxr delivers at most one DFT block of output beyond the input's share; its blocks are
  // a few thousand samples at most for HQ. Generous and measured in resample_test.
  return static_cast<std::size_t>(4096.0 * std::max(1.0, ratio)) + 64;
}

std::vector<float> resample_mono(std::span<const float> in, double in_rate, double out_rate,
                                 std::size_t out_frames) {
  Resampler r(in_rate, out_rate);
  std::vector<float> out(r.max_output(in.size()) + r.max_output(0) + 16);
  std::size_t n = r.process(in, out);
  // Drain everything (the FIFO may hold more than `out` after process()).
  for (;;) {
    if (n >= out.size()) out.resize(out.size() * 2);
    const std::size_t got = r.flush(std::span<float>(out).subspan(n));
    n += got;
    if (got == 0) break;
  }
  out.resize(n);
  out.resize(out_frames, 0.0f);
  return out;
}

}  // namespace detail

Buffer resample(const Buffer& in, double output_rate_hz) {
  if (!(in.sample_rate_hz > 0) || !(output_rate_hz > 0))
    throw std::invalid_argument("resample: rates must be > 0");
  Buffer out;
  out.sample_rate_hz = output_rate_hz;
  const double ratio = output_rate_hz / in.sample_rate_hz;
  const auto frames =
      static_cast<std::size_t>(std::llround(static_cast<double>(in.frames()) * ratio));
  if (in.sample_rate_hz == output_rate_hz) {
    out.channel = in.channel;
    return out;
  }
  for (const auto& c : in.channel)
    out.channel.push_back(detail::resample_mono(c, in.sample_rate_hz, output_rate_hz, frames));
  return out;
}

}  // namespace argonaut::audio
