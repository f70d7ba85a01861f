// Receiver stage 3: likelihoods (with the room round's model), Viterbi, Reed-Solomon, CRC,
// header and payload decoding, letter mode.
#include "receiver_impl.hpp"

namespace argonaut::phonemes {

// The tone (within its sub-band) decided for symbol v, or -1 if none is known.
int Receiver::Impl::decided_tone(const Slot& s, std::size_t v) const noexcept {
  if (v < known_until) return sent_tones[v];
  std::size_t best = 0;
  for (std::size_t c = 1; c < candidates; ++c)
    if (s.energy[v * candidates + c] > s.energy[v * candidates + best]) best = c;
  return static_cast<int>(best);
}

// Mean tail energies one and two hop cycles back over symbols [first, count), from the
// symbols' decided tones (known ones where there are, the strongest tone elsewhere): the
// energy at the tone decided one cycle earlier over the symbol's other candidates.
void Receiver::Impl::estimate_tails(const Slot& s, std::size_t first, std::size_t count) noexcept {
  tail_power = {0, 0};
  leak_ratio = 0;
  if (profile.mode != Mode::coded || hop_period == 0) return;
  double sum[2] = {0, 0};
  double used[2] = {0, 0};
  double leak_sum = 0, leak_main = 0;
  for (std::size_t j = std::max(first, preamble_count); j < count; ++j) {
    const bool back1 = j >= preamble_count + hop_period,
               back2 = j >= preamble_count + 2 * hop_period;
    const int dj = decided_tone(s, j), d1 = back1 ? decided_tone(s, j - hop_period) : -1;
    const int d2 = back2 ? decided_tone(s, j - 2 * hop_period) : -1;
    double base = 0, others = 0;
    for (std::size_t c = 0; c < candidates; ++c) {
      const int ci = static_cast<int>(c);
      if (std::abs(ci - dj) <= 1 || ci == d1 || ci == d2) continue;
      base += s.energy[j * candidates + c];
      others += 1;
    }
    if (others < 1) continue;
    base /= others;
    const float* e = &s.energy[j * candidates];
    // Leakage onto the decided tone's neighbours that are not a tail's tone.
    for (const int c : {dj - 1, dj + 1}) {
      if (c < 0 || c >= static_cast<int>(candidates) || c == d1 || c == d2) continue;
      leak_sum += e[c] - base;
      leak_main += e[dj] - base;
    }
    if (!back1) continue;
    if (d1 != dj) {
      sum[0] += e[d1] - base;
      used[0] += 1;
    }
    if (d2 >= 0 && d2 != dj && d2 != d1) {
      sum[1] += e[d2] - base;
      used[1] += 1;
    }
  }
  if (leak_main > 0) leak_ratio = std::clamp(leak_sum / leak_main, 0.0, 0.5);
  if (used[0] < 8) return;
  tail_power[0] = std::max(0.0, sum[0] / used[0]);
  if (used[1] >= 8) tail_power[1] = std::clamp(sum[1] / used[1], 0.0, tail_power[0]);
}

// Predicted tail energy on each candidate of symbol j (see above) into tail[].
void Receiver::Impl::predicted_tails(std::size_t j, double* tail) const noexcept {
  std::fill(tail, tail + candidates, 0.0);
  if (!reverberant || profile.mode != Mode::coded || !(tail_power[0] > 0) || j < preamble_count)
    return;
  const std::size_t band = detail::subband_of(profile, j - preamble_count);
  const std::size_t lo = band * profile.tones_per_symbol;
  for (std::size_t k = 1; k <= 2; ++k) {
    if (j < preamble_count + k * hop_period) break;
    const std::size_t v = j - k * hop_period;
    const double w = tail_power[k - 1];
    if (v < known_until) {
      tail[sent_tones[v]] += w;
    } else {
      const double* post = &posterior[(v % posterior_symbols) * candidates];
      for (std::size_t c = 0; c < candidates; ++c) tail[c] += w * post[c];
    }
  }
  // The preamble's last symbols, whose tones are known, on this sub-band.
  const double decay = tail_power[1] > 0 ? tail_power[1] / tail_power[0] : 0.0;
  for (std::size_t p = preamble_count; p-- > 0;) {
    const std::size_t distance = j - p;
    if (distance > 2 * hop_period) break;
    const std::size_t tone = profile.preamble[p];
    if (tone < lo || tone >= lo + profile.tones_per_symbol) continue;
    // tail_power[0] is the tail one cycle back; per symbol it decays by decay^(1/period).
    const double cycles = static_cast<double>(distance) / static_cast<double>(hop_period);
    tail[tone - lo] +=
        tail_power[0] * std::min(2.0, std::pow(std::clamp(decay, 0.05, 0.9), cycles - 1));
  }
}

// Log-likelihoods of the candidates of symbol j: non-coherent detection with calibrated
// per-tone signal energy g; noise: the larger of the local and the frame noise estimate,
// with each candidate's predicted reverberant tail as noise of its own; and under "tone k
// was sent", its neighbours k -/+ 1 carry leak_ratio g_k more (a tone that builds up within
// the window through a room's reflections is not orthogonal to its neighbours).
void Receiver::Impl::likelihoods(const Slot& s, std::size_t j, double floor) noexcept {
  double local = std::max(floor, static_cast<double>(s.noise[j]));
  double* tail = tail_scratch.data();
  predicted_tails(j, tail);
  double tail_mean = 0, gain_mean = 0;
  for (std::size_t c = 0; c < candidates; ++c) {
    tail_mean += tail[c];
    gain_mean += tone_gain[candidate_tone(s, j, c)];
  }
  tail_mean /= static_cast<double>(candidates);
  gain_mean /= static_cast<double>(candidates);
  // Jammed symbols: two or more cells above half of (signal + noise). An in-band interferer
  // (a sweep crossing a long symbol, another robot's tone bursts, a voice's harmonics) lights
  // cells as loud as the signal or louder; the clip below then still lets them win the symbol
  // with confidence (the robust profile's 3 sub-bands put a third of its symbols under a
  // sweep). The mean of the weaker cells measures the interferer rather than the noise, so
  // where it is more than twice the median cell's the median serves; and every cell may hold
  // an interferer (jam_share: the share of lit cells beyond one), so that lit cells weigh
  // little either way. Noise near the AWGN threshold lights two cells in a few % of symbols,
  // where this changes the likelihoods little. Not in the room round: there a tone's tail and
  // its leakage light cells next to the signal in most symbols, which its own model covers
  // (with it, default at RT60 1.0 s without a direct path: 37 -> 28 of 40).
  double jam_share = 0;
  if (profile.mode == Mode::coded && candidates > 2 && !reverberant) {
    double* sorted = noise_of.data();  // scratch until the loop below
    for (std::size_t c = 0; c < candidates; ++c) sorted[c] = s.energy[j * candidates + c];
    std::nth_element(sorted, sorted + candidates / 2, sorted + candidates);
    const double robust =
        std::max(floor, std::min(local, sorted[candidates / 2] / std::numbers::ln2));
    std::size_t lit = 0;
    for (std::size_t c = 0; c < candidates; ++c)
      lit += s.energy[j * candidates + c] > kJamLitShare * (gain_mean + robust);
    if (lit >= 2) {
      jam_share = std::min(0.5, static_cast<double>(lit - 1) / static_cast<double>(candidates));
      // Only an interferer moves the mean this far from the median (noise: within ~15 %).
      if (robust < 0.5 * local) local = robust;
    }
  }
  const double ln_jam_share = jam_share > 0 ? std::log(jam_share / kJamLogRange) : 0.0;
  // The local estimate (the mean of the weaker candidates) already holds the average tail
  // and leakage: take them out once, put each candidate's own back.
  const double leak_mean = reverberant && candidates > 1
                               ? 2 * leak_ratio * gain_mean / static_cast<double>(candidates - 1)
                               : 0.0;
  const double base = std::max(local - tail_mean - leak_mean, 0.25 * local);
  double* noise = noise_of.data();
  double* energy = energy_of.data();
  for (std::size_t c = 0; c < candidates; ++c) {
    const double g = tone_gain[candidate_tone(s, j, c)];
    noise[c] = base + tail[c];
    // Energy far above what this tone's signal and the noise can give is an interferer (a
    // whistle, a sweep, a voice): clipped, so that it cannot make a confident wrong decision.
    energy[c] =
        std::min(static_cast<double>(s.energy[j * candidates + c]), kEnergyClip * (g + noise[c]));
    // The gain is known only in part (known_gain_share): the rest of the tone's energy is
    // taken as Rayleigh-distributed, i.e. as noise on this candidate under "c was sent".
    // ln [p(E | c sent) / p(E | noise)], E non-central chi-square with 2 degrees of freedom.
    const double specular = known_gain_share * g;
    const double spread = noise[c] + (1 - known_gain_share) * g;
    const double ratio = detail::log_bessel_i0(2 * std::sqrt(specular * energy[c]) / spread) -
                         specular / spread - std::log(spread / noise[c]) - energy[c] / spread +
                         energy[c] / noise[c];
    // In a jammed symbol, a mixture: p(E | c) = p_c(E) + jam(E) under either hypothesis,
    // jam(E) = jam_share / ((E + N) kJamLogRange), a log-uniform spread of energies over
    // kJamLogRange nepers. A lit cell well above what the signal and the (median) noise give
    // then weighs little either way instead of winning the symbol. The clipped energy is
    // used: unclipped, noise spikes in the symbols noise flags cost 0.3 dB in white noise.
    if (jam_share > 0) {
      const double ln_not = -std::log(noise[c]) - energy[c] / noise[c];
      const double ln_jam = ln_jam_share - std::log(energy[c] + noise[c]);
      lambda[c] = detail::log_sum_exp(ratio + ln_not, ln_jam) - detail::log_sum_exp(ln_not, ln_jam);
    } else {
      lambda[c] = ratio;
    }
  }
  if (!reverberant || !(leak_ratio > 0) || profile.mode != Mode::coded) return;
  for (std::size_t k = 0; k < candidates; ++k) {
    const double leak = leak_ratio * tone_gain[candidate_tone(s, j, k)];
    for (const std::size_t c : {k - 1, k + 1}) {
      if (c >= candidates) continue;  // k - 1 wrapped: no neighbour below
      // ln p0(E; N + leak) - ln p0(E; N), p0 = exponential energy of mean N
      const double with = noise[c] + leak;
      lambda[k] += std::log(noise[c] / with) + energy[c] * (1 / noise[c] - 1 / with);
    }
  }
}

// Soft bits of coded symbols [first, first + count) into `soft` (channel order).
std::size_t Receiver::Impl::soft_bits(const Slot& s, std::size_t first, std::size_t count,
                                      double floor) noexcept {
  const unsigned b = profile.bits_per_symbol();
  std::size_t k = 0;
  for (std::size_t j = first; j < first + count; ++j) {
    likelihoods(s, j, floor);
    std::size_t argmax = 0;
    for (std::size_t c = 1; c < candidates; ++c)
      if (lambda[c] > lambda[argmax]) argmax = c;
    hard[j] = static_cast<std::uint16_t>(argmax);
    // This symbol's posterior over its candidates, for the tails it leaves on later ones.
    double* post = &posterior[(j % posterior_symbols) * candidates];
    double total = 0;
    for (std::size_t c = 0; c < candidates; ++c) {
      post[c] = std::exp(std::max(lambda[c] - lambda[argmax], -50.0));
      total += post[c];
    }
    for (std::size_t c = 0; c < candidates; ++c) post[c] /= total;
    for (unsigned bit = 0; bit < b; ++bit) {
      double one = -1e300, zero = -1e300;
      const unsigned mask = 1u << (b - 1 - bit);
      for (std::size_t c = 0; c < candidates; ++c) {
        if (detail::gray(static_cast<unsigned>(c)) & mask)
          one = detail::log_sum_exp(one, lambda[c]);
        else
          zero = detail::log_sum_exp(zero, lambda[c]);
      }
      const double llr = std::clamp(one - zero, -40.0, 40.0);
      soft[k++] = static_cast<std::uint8_t>(std::clamp(128.0 + llr * 12.0, 0.0, 255.0));
    }
  }
  return k;
}

// Deinterleaves and Viterbi-decodes `info_bytes` from the soft bits of `symbols` symbols.
bool Receiver::Impl::decode_block(const Slot& s, std::size_t first, std::size_t symbols,
                                  std::size_t info_bytes, double floor) noexcept {
  const std::size_t nbits = soft_bits(s, first, symbols, floor);
  const std::size_t step = detail::interleave_step(nbits);
  for (std::size_t j = 0; j < nbits; ++j) soft_deinterleaved[j] = soft[(j * step) % nbits];
  const std::size_t used = detail::coded_bits(profile.inner_code, info_bytes);
  return viterbi->decode(std::span<const std::uint8_t>(soft_deinterleaved.data(), used), info_bytes,
                         std::span<std::uint8_t>(bits_out.data(), info_bytes));
}

void Receiver::Impl::finish_header(Slot& s) noexcept {
  const std::size_t count = s.total;
  const TimingFit fit = fit_timing(s, 0, count);
  // The preamble alone pins the drift to a few tenths of a percent in a hostile room; the
  // header's own symbols do better: correct their energies before deciding them.
  const double drift_fix = refine_drift(s, count);
  shift_energies(s, count, drift_fix);
  const double floor = calibrate(s, count);
  known_until = preamble_count;
  estimate_tails(s, preamble_count, count);
  bool ok = false;
  // First as if the room had no memory; if that fails, with the room modelled (as in
  // finish_frame). Each round has a second pass on gains learnt from its first pass's
  // decisions, re-encoded.
  const std::size_t header_end = preamble_count + s.shape.header;
  bool decided = false;  // bits_out holds a decoded (unchecked) header
  for (int attempt = 0; attempt < 4 && !ok; ++attempt) {
    const bool second_pass = attempt % 2 == 1;
    reverberant = attempt >= 2;
    known_gain_share = reverberant ? kReverberantKnownGainShare : 1.0;
    if (reverberant && !second_pass) {
      if (!(tail_power[0] > 0 || leak_ratio > 0)) break;
      calibrate(s, count);  // fresh gains
      known_until = preamble_count;
      estimate_tails(s, preamble_count, count);
    }
    if (profile.mode == Mode::coded) {
      if (second_pass) {
        if (!decided) continue;
        reencode(std::span<const std::uint8_t>(bits_out.data(), detail::kHeaderBytes),
                 s.shape.header, sent_tones.data() + preamble_count);
        if (!learn_tone_gains_from_sent(s, header_end)) continue;
        known_until = header_end;
        estimate_tails(s, preamble_count, count);
      }
      ok = decided = decode_block(s, preamble_count, s.shape.header, detail::kHeaderBytes, floor);
      if (ok)
        std::copy(bits_out.begin(), bits_out.begin() + detail::kHeaderBytes, s.header.begin());
    } else {
      if (second_pass || reverberant) break;
      ok = true;
      letter_digits(s, preamble_count, s.shape.header, floor, s.header.data(),
                    detail::kHeaderBytes);
    }
    const std::uint8_t check = crc8(std::span<const std::uint8_t>(s.header.data(), 4));
    // Unknown flag bits belong to another version of the format: not ours to read. A coded
    // segmented frame's payload holds at least its segment header.
    const bool segmented = (s.header[0] & kFlagSegmented) != 0;
    ok = ok && check == s.header[4] && (s.header[0] >> 4) == kFrameVersion &&
         (s.header[0] & 0x0f & ~kFlagSegmented) == 0 && s.header[3] <= profile.max_payload_bytes &&
         !(segmented && profile.mode == Mode::coded && s.header[3] < kSegmentHeaderBytes);
  }
  reverberant = false;
  known_gain_share = 1;
  const std::size_t length = s.header[3];
  TRACE("header %02x %02x %02x %02x %02x ok=%d\n", s.header[0], s.header[1], s.header[2],
        s.header[3], s.header[4], ok);
  if (!ok) {
    ++counters.header_failures;
    s.active = false;
    return;
  }
  ++counters.headers_ok;
  // The preamble and header together pin the timing better than the preamble alone: the
  // payload's symbols are measured on the refined model.
  anchor_timing(s, fit, 0, count, (1 + s.drift) * (1 + drift_fix) - 1);
  // Two slots on one transmission (a detection on its preamble and one on an echo or a
  // neighbouring alignment): keep the better-aligned one.
  // Overlapping frames on one band are one transmission heard twice (an echo locked on as
  // well): one band carries one frame at a time.
  for (auto& other : slots) {
    if (&other == &s || !other.active || !other.header_done) continue;
    const double span =
        static_cast<double>(std::min(other.total, s.total)) * static_cast<double>(n);
    if (std::abs(other.t0 - s.t0) > span) continue;
    if (other.score >= s.score) {
      s.active = false;
      return;
    }
    other.active = false;
  }
  s.header_done = true;
  s.length = length;
  s.shape = frame_shape_for(length, (s.header[0] & kFlagSegmented) != 0);
  s.total = s.shape.total();
}

// `length` is the header's length byte: coded mode counts the segment header in it, letter
// mode sends the segment header as digits of its own after the header.
FrameShape Receiver::Impl::frame_shape_for(std::size_t length, bool segmented) const noexcept {
  FrameShape shape;
  shape.preamble = preamble_count;
  shape.header = header_symbols();
  if (profile.mode == Mode::coded) {
    shape.payload =
        detail::coded_symbols(profile, length + detail::kCrcBytes + profile.rs_parity_bytes);
  } else {
    shape.segment = segmented ? detail::digits_for_bits(profile, kSegmentHeaderBytes * 8) : 0;
    shape.payload = length * fragments + detail::digits_for_bits(profile, 24);
  }
  return shape;
}

// Hard-decides letter-mode digit symbols into bytes (big-endian bit packing).
void Receiver::Impl::letter_digits(const Slot& s, std::size_t first, std::size_t count,
                                   double floor, std::uint8_t* out,
                                   std::size_t out_bytes) noexcept {
  const unsigned d = detail::letter_digit_bits(profile);
  std::fill(out, out + out_bytes, 0);
  std::size_t bit = 0;
  for (std::size_t j = first; j < first + count; ++j) {
    likelihoods(s, j, floor);
    std::size_t argmax = 0;
    for (std::size_t c = 1; c < (std::size_t{1} << d); ++c)
      if (lambda[c] > lambda[argmax]) argmax = c;
    hard[j] = static_cast<std::uint16_t>(argmax);
    for (unsigned k = 0; k < d; ++k, ++bit) {
      const unsigned v = (static_cast<unsigned>(argmax) >> (d - 1 - k)) & 1u;
      if (bit < out_bytes * 8 && v) out[bit / 8] |= static_cast<std::uint8_t>(0x80u >> (bit % 8));
    }
  }
}

// Up to three passes over the payload: when a pass fails its checks, its decisions,
// re-encoded, tell which tone was sent in each symbol, so every tone's gain in this room (and
// the tails' and leakage's strength) is measured from the frame itself (the preamble samples
// only a few tones); the next pass uses them. True when RS and the CRC-24 pass.
bool Receiver::Impl::decode_payload(const Slot& s, std::size_t payload_first, std::size_t block,
                                    double floor, Frame& f) noexcept {
  known_until = payload_first;
  estimate_tails(s, preamble_count, s.total);
  for (int pass = 0; pass < 3; ++pass) {
    if (pass > 0) {
      if (!learn_tone_gains(s, payload_first, block)) return false;
      known_until = s.total;
      estimate_tails(s, preamble_count, s.total);
    }
    if (!decode_block(s, payload_first, s.shape.payload, block, floor)) return false;
    std::copy(bits_out.begin(), bits_out.begin() + static_cast<std::ptrdiff_t>(block),
              decoded.begin());
    int fixed = rs->decode(std::span<std::uint8_t>(bits_out.data(), block));
    // Erasures only on a round's last pass: each erasure decoding leaves the CRC-24 alone to
    // reject a wrong word, so they are rationed (docs/PHONEMES.md, false-accept arithmetic).
    if (fixed < 0 && pass == 2) fixed = rs_decode_with_erasures(block);
    f.length = s.length;
    for (std::size_t i = 0; i < s.length; ++i) f.payload[i] = static_cast<char>(bits_out[i]);
    if (fixed < 0) continue;
    f.rs_corrected_bytes = static_cast<std::uint32_t>(fixed);
    // CRC-24 over the language tag, the header's first four bytes and the payload.
    detail::Crc24 check;
    check.feed_tag(tag);
    check.feed(std::span<const std::uint8_t>(s.header.data(), 4));
    check.feed(std::span<const std::uint8_t>(bits_out.data(), s.length));
    const std::uint32_t crc = check.value();
    const std::uint32_t sent = (std::uint32_t{bits_out[s.length]} << 16) |
                               (std::uint32_t{bits_out[s.length + 1]} << 8) |
                               bits_out[s.length + 2];
    if (crc == sent) return true;
  }
  return false;
}

// Reed-Solomon with erasures where the Viterbi output is least sure, after errors-only
// decoding failed. A byte's suspicion is the soft weight of the coded bits it drives (its own
// bits' outputs and the next K - 1 bits') that disagree with its re-encoding. The two most
// suspect bytes are erased: with two parity bytes that corrects two wrong bytes if they are
// the ones (errors-only corrects one). The CRC-24 then decides alone (RS with two erasures
// accepts any word), which the false-accept arithmetic counts (docs/PHONEMES.md).
int Receiver::Impl::rs_decode_with_erasures(std::size_t block) noexcept {
  if (profile.rs_parity_bytes < 2) return -1;
  const InnerCode code = profile.inner_code;
  reencoded_bits.clear();
  detail::conv_encode(code, std::span<const std::uint8_t>(decoded.data(), block), reencoded_bits);
  const std::size_t used = std::min(detail::coded_bits(code, block), reencoded_bits.size());
  const std::size_t memory = detail::tail_bits(code);  // K - 1
  double worst[2] = {0, 0};
  int at[2] = {-1, -1};
  for (std::size_t byte = 0; byte < block; ++byte) {
    const std::size_t lo = detail::coded_position(code, 8 * byte);
    const std::size_t hi = std::min(used, detail::coded_position(code, 8 * byte + 8 + memory));
    double suspicion = 0;
    for (std::size_t c = lo; c < hi; ++c) {
      const int soft_bit = soft_deinterleaved[c];
      if ((soft_bit >= 128) != (reencoded_bits[c] != 0)) suspicion += std::abs(soft_bit - 128);
    }
    if (suspicion > worst[0]) {
      worst[1] = worst[0];
      at[1] = at[0];
      worst[0] = suspicion;
      at[0] = static_cast<int>(byte);
    } else if (suspicion > worst[1]) {
      worst[1] = suspicion;
      at[1] = static_cast<int>(byte);
    }
  }
  if (at[1] < 0) return -1;
  std::copy(decoded.begin(), decoded.begin() + static_cast<std::ptrdiff_t>(block),
            bits_out.begin());
  const int erasures[2] = {at[0], at[1]};
  return rs->decode(std::span<std::uint8_t>(bits_out.data(), block), erasures);
}

void Receiver::Impl::finish_frame(Slot& s, FrameSink& sink) noexcept {
  s.active = false;
  const std::size_t count = s.total;
  // Timing is fitted over everything after the header (segment digits included); letters
  // start after the segment digits.
  const std::size_t payload_start = preamble_count + s.shape.header;
  const TimingFit fit = fit_timing(s, payload_start, count);
  double floor = calibrate(s, count);
  anchor_timing(s, fit, payload_start, count, s.drift);
  Frame& f = frame;
  f = Frame{};
  f.header_ok = true;
  f.version = static_cast<std::uint8_t>(s.header[0] >> 4);
  f.flags = static_cast<std::uint8_t>(s.header[0] & 0x0f);
  f.from = s.header[1];
  f.to = s.header[2];
  f.profile = &profile;
  f.drift = static_cast<float>(s.drift);
  const std::size_t payload_first = payload_start + s.shape.segment;
  bool ok = false;
  if (profile.mode == Mode::coded) {
    const std::size_t block = s.length + detail::kCrcBytes + profile.rs_parity_bytes;
    // The checked header's tones are known: they place the first payload symbols' tails.
    reencode(std::span<const std::uint8_t>(s.header.data(), detail::kHeaderBytes), s.shape.header,
             sent_tones.data() + preamble_count);
    // First as if the room had no memory; if that fails, again from fresh gains with the
    // reverberant tails modelled (in rooms where tails are weak against the signal, modelling
    // them costs more than it gains, so it is the second round, not the only one).
    ok = decode_payload(s, payload_first, block, floor, f);
    if (!ok && (tail_power[0] > 0 || leak_ratio > 0)) {
      reverberant = true;
      known_gain_share = kReverberantKnownGainShare;
      floor = calibrate(s, count);
      ok = decode_payload(s, payload_first, block, floor, f);
      reverberant = false;
      known_gain_share = 1;
    }
    if (ok) f.corrected_symbols = count_corrected(s, payload_first);
    // The segment header leads the checked payload: take it out of the text.
    if (ok && (f.flags & kFlagSegmented)) {
      const auto segment = detail::parse_segment(std::span<const std::uint8_t>(
          reinterpret_cast<const std::uint8_t*>(f.payload.data()), f.length));
      ok = segment.has_value();
      if (ok) {
        f.segment = *segment;
        std::copy(f.payload.begin() + kSegmentHeaderBytes,
                  f.payload.begin() + static_cast<std::ptrdiff_t>(f.length), f.payload.begin());
        f.length -= kSegmentHeaderBytes;
      }
    }
  } else {
    ok = decode_letters(s, payload_first, floor, f);
  }
  if (!ok) f.segment = {};
  f.ok = ok;
  fill_stats(s, f);
  if (!ok) {
    // A damaged frame carries no text (its payload bytes are zero) and no correction counts
    // (docs/PHONEMES.md).
    std::fill(f.payload.begin(), f.payload.end(), '\0');
    f.corrected_symbols = 0;
    f.rs_corrected_bytes = 0;
  }
  if (ok)
    ++counters.frames_ok;
  else
    ++counters.frames_damaged;
  if (ok || options.report_damaged) sink.on_frame(f);
}

// Re-encodes `bytes` into the tones (within their sub-band) of `symbols` coded symbols.
void Receiver::Impl::reencode(std::span<const std::uint8_t> bytes, std::size_t symbols,
                              std::uint16_t* tones) noexcept {
  reencoded_bits.clear();
  detail::conv_encode(profile.inner_code, bytes, reencoded_bits);
  const unsigned b = profile.bits_per_symbol();
  const std::size_t nbits = symbols * b;
  reencoded_bits.resize(nbits, 0);
  const std::size_t step = detail::interleave_step(nbits);
  std::uint8_t* channel = soft_deinterleaved.data();  // scratch: bits in channel order
  for (std::size_t j = 0; j < nbits; ++j) channel[(j * step) % nbits] = reencoded_bits[j];
  for (std::size_t q = 0; q < symbols; ++q) {
    unsigned v = 0;
    for (unsigned k = 0; k < b; ++k) v = (v << 1) | channel[q * b + k];
    tones[q] = static_cast<std::uint16_t>(detail::gray_inverse(v));
  }
}

// Decision-directed per-tone gains from the last pass's (unchecked) decoding: the mean
// energy of each tone over the symbols that, re-encoded, sent it. Tones never sent keep the
// calibrated gain. False if nothing could be learnt.
bool Receiver::Impl::learn_tone_gains(const Slot& s, std::size_t payload_first,
                                      std::size_t block) noexcept {
  reencode(std::span<const std::uint8_t>(s.header.data(), detail::kHeaderBytes), s.shape.header,
           sent_tones.data() + preamble_count);
  reencode(std::span<const std::uint8_t>(decoded.data(), block), s.shape.payload,
           sent_tones.data() + payload_first);
  return learn_tone_gains_from_sent(s, s.total);
}

// The same from sent_tones[preamble_count, end) as they stand.
bool Receiver::Impl::learn_tone_gains_from_sent(const Slot& s, std::size_t end) noexcept {
  std::fill(gain_sum.begin(), gain_sum.end(), 0.0);
  std::fill(gain_count.begin(), gain_count.end(), 0u);
  for (std::size_t j = preamble_count; j < end; ++j) {
    const std::size_t c = sent_tones[j];
    const std::size_t tone = candidate_tone(s, j, c);
    gain_sum[tone] += s.energy[j * candidates + c] - s.noise[j];
    ++gain_count[tone];
  }
  bool any = false;
  for (std::size_t k = 0; k < profile.tone_count; ++k) {
    if (gain_count[k] == 0) continue;
    const double measured =
        std::max(gain_sum[k] / gain_count[k], 0.02 * static_cast<double>(tone_gain[k]));
    // One or two samples per tone: blend with the calibrated gain by sample count.
    const double w =
        static_cast<double>(gain_count[k]) / (static_cast<double>(gain_count[k]) + 1.0);
    tone_gain[k] = static_cast<float>(w * measured + (1 - w) * tone_gain[k]);
    any = true;
  }
  return any;
}

// Re-encodes the decoded header and payload and counts channel symbols decided wrongly.
std::uint32_t Receiver::Impl::count_corrected(const Slot& s, std::size_t payload_first) noexcept {
  const std::size_t block = s.length + detail::kCrcBytes + profile.rs_parity_bytes;
  reencode(std::span<const std::uint8_t>(s.header.data(), detail::kHeaderBytes), s.shape.header,
           sent_tones.data() + preamble_count);
  reencode(std::span<const std::uint8_t>(bits_out.data(), block), s.shape.payload,
           sent_tones.data() + payload_first);
  std::uint32_t wrong = 0;
  for (std::size_t j = preamble_count; j < payload_first + s.shape.payload; ++j)
    wrong += sent_tones[j] != hard[j];
  return wrong;
}

bool Receiver::Impl::decode_letters(const Slot& s, std::size_t first, double floor,
                                    Frame& f) noexcept {
  const std::size_t letters = s.length;
  // The segment header's digits sit between the header and the letters.
  std::uint8_t segment[kSegmentHeaderBytes] = {};
  if (s.shape.segment)
    letter_digits(s, first - s.shape.segment, s.shape.segment, floor, segment, kSegmentHeaderBytes);
  std::size_t indices[Frame::kMaxPayload];
  std::size_t text = 0;
  bool fits = true;
  for (std::size_t l = 0; l < letters; ++l) {
    // soft per-letter score: the sum of its fragments' log-likelihoods
    double best = -1e300;
    std::size_t best_letter = 0;
    for (std::size_t q = 0; q < fragments; ++q) {
      likelihoods(s, first + l * fragments + q, floor);
      for (std::size_t c = 0; c < candidates; ++c) s_lambda_[q * candidates + c] = lambda[c];
    }
    for (std::size_t a = 0; a < set.phonemes.size(); ++a) {
      double score = 0;
      for (std::size_t q = 0; q < fragments; ++q)
        score += s_lambda_[q * candidates + set.phonemes[a][q]];
      if (score > best) {
        best = score;
        best_letter = a;
      }
    }
    indices[l] = best_letter;
    const std::string& letter = set.alphabet.letters[best_letter];
    if (text + letter.size() > Frame::kMaxPayload)
      fits = false;
    else {
      std::copy(letter.begin(), letter.end(),
                f.payload.begin() + static_cast<std::ptrdiff_t>(text));
      text += letter.size();
    }
  }
  f.length = text;
  std::uint8_t crc_bytes[3];
  letter_digits(s, first + letters * fragments, detail::digits_for_bits(profile, 24), floor,
                crc_bytes, 3);
  const std::uint32_t sent =
      (std::uint32_t{crc_bytes[0]} << 16) | (std::uint32_t{crc_bytes[1]} << 8) | crc_bytes[2];
  const std::uint32_t crc = detail::letters_crc(
      tag, std::span<const std::uint8_t>(s.header.data(), 4),
      std::span<const std::uint8_t>(segment, s.shape.segment ? kSegmentHeaderBytes : 0),
      std::span<const std::size_t>(indices, letters));
  if (!fits || crc != sent) return false;
  if (s.shape.segment) {
    const auto parsed = detail::parse_segment(segment);
    if (!parsed) return false;
    f.segment = *parsed;
  }
  return true;
}

// SNR as docs/PHONEMES.md and the benchmark define it: the frame's mean signal power over its
// span against the variance of white noise over 0..fs/2 of the input.
// - Noise: the lower of the out-of-band STFT floor (measure_quiet) and the mean energy of the
//   candidates not sent. In noise both see it; on a clean signal the candidates see only the
//   leakage of a window a little off the symbol's timing, the quiet bins next to nothing.
// - Signal: per symbol, the sent tone's energy (the re-encoded frame if it decoded, else the
//   strongest candidate) less the noise, as mean power over its ramped envelope; the sum of
//   the symbols' energies over the span's length.
// Symbols and STFT frames in the silence flush() feeds are not input and are left out; the span
// ends no later than the input.
void Receiver::Impl::fill_stats(const Slot& s, Frame& f) noexcept {
  const bool known = f.ok && profile.mode == Mode::coded;  // sent_tones holds the frame
  double signal = 0, cand_noise = 0;
  std::size_t used = 0, noise_used = 0;
  double last_end = s.t0;
  for (std::size_t j = 0; j < s.total; ++j) {
    const double t = symbol_start(s, j);
    const double end = t + static_cast<double>(n) / (1 + s.drift);
    if (in_silence(static_cast<std::int64_t>(std::floor(t)), static_cast<std::int64_t>(end)))
      continue;
    const std::size_t cc = candidate_count(j);
    const float* e = &s.energy[j * candidates];
    std::size_t sent = 0;
    if (j >= preamble_count && known)
      sent = sent_tones[j];
    else
      for (std::size_t c = 1; c < cc; ++c)
        if (e[c] > e[sent]) sent = c;
    double total = 0;
    for (std::size_t c = 0; c < cc; ++c) total += e[c];
    signal += e[sent];
    ++used;
    last_end = std::max(last_end, end);
    if (cc > 1) {
      cand_noise += (total - e[sent]) / static_cast<double>(cc - 1);
      ++noise_used;
    }
  }
  double noise = noise_used ? cand_noise / static_cast<double>(noise_used) : HUGE_VAL;
  if (s.quiet_frames > 0)
    noise = std::min(noise, quiet_to_goertzel * s.quiet_sum / static_cast<double>(s.quiet_frames));
  const double span = last_end - s.t0;  // internal samples
  double snr_db = kSnrMinDb;
  if (used > 0 && span > 0 && std::isfinite(noise)) {
    const double nn = static_cast<double>(n);
    // Goertzel energy E of a symbol -> its mean power 2 E shape / n^2, over n samples.
    const double energy = std::max(0.0, signal - static_cast<double>(used) * noise);
    const double power = 2 * symbol_shape * energy / nn / span;
    // An n-sample Goertzel sees N = n v_int of white noise, v_int = v fs_int / fs_in.
    const double variance = noise / nn * input_rate_hz / internal_rate_hz;
    snr_db = variance > 0 ? (power > 0 ? 10 * std::log10(power / variance) : kSnrMinDb) : kSnrMaxDb;
  }
  f.snr_db = static_cast<float>(std::clamp(snr_db, kSnrMinDb, kSnrMaxDb));
  const double to_input = input_rate_hz / internal_rate_hz;
  f.sample_rate_hz = input_rate_hz;
  f.first_frame = input_origin + static_cast<std::int64_t>(std::llround(s.t0 * to_input));
  const double end = symbol_start(s, s.total - 1) + static_cast<double>(n) / (1 + s.drift);
  f.end_frame = input_origin + static_cast<std::int64_t>(std::llround(end * to_input));
  // The timing model places the last symbol's end; a frame cut by the end of the input (and
  // completed with flush()'s silence) ends where the input does.
  f.end_frame = std::min(f.end_frame, input_end_frame);
  f.first_frame = std::min(f.first_frame, f.end_frame);
  f.band_low_hz = profile.band_low_hz() * (1 + s.drift);
  f.band_high_hz = profile.band_high_hz() * (1 + s.drift);
}

}  // namespace argonaut::phonemes
