// Alphabets of letters (UTF-8 code points or short strings) for the letter mode of the paper.
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace argonaut::phonemes {

/// An ordered set of letters. Letter i is coded by phoneme i of a PhonemeSet.
struct Alphabet {
  std::string name;
  std::vector<std::string> letters;  ///< each one UTF-8 code point (or a short string)

  [[nodiscard]] std::size_t size() const noexcept { return letters.size(); }
  /// Index of `letter`, or nullopt.
  [[nodiscard]] std::optional<std::size_t> index_of(std::string_view letter) const;
  /// Splits UTF-8 text into letter indices. @throws std::invalid_argument naming the first
  /// character that is not in the alphabet (after the alphabet's case folding, if any).
  [[nodiscard]] std::vector<std::size_t> encode(std::string_view text) const;
  [[nodiscard]] std::string decode(const std::vector<std::size_t>& indices) const;
};

/// Built-in alphabets: "binary" (0 1), "hex" (0-9 a-f), "latin" (A-Z a-z 0-9 space and
/// punctuation), "russian" (the 33 letters, digits, space). @throws std::invalid_argument.
[[nodiscard]] Alphabet builtin_alphabet(std::string_view name);
[[nodiscard]] std::vector<std::string> builtin_alphabet_names();

/// Splits UTF-8 text into code points. @throws std::invalid_argument on malformed UTF-8.
[[nodiscard]] std::vector<std::string> utf8_code_points(std::string_view text);

}  // namespace argonaut::phonemes
