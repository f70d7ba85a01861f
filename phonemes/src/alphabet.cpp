#include "argonaut/phonemes/alphabet.hpp"

#include <stdexcept>

namespace argonaut::phonemes {

std::vector<std::string> utf8_code_points(std::string_view text) {
  std::vector<std::string> out;
  std::size_t i = 0;
  while (i < text.size()) {
    const auto lead = static_cast<unsigned char>(text[i]);
    std::size_t n = 0;
    if (lead < 0x80)
      n = 1;
    else if ((lead >> 5) == 0x6)
      n = 2;
    else if ((lead >> 4) == 0xe)
      n = 3;
    else if ((lead >> 3) == 0x1e)
      n = 4;
    else
      throw std::invalid_argument("malformed UTF-8 at byte " + std::to_string(i));
    if (i + n > text.size())
      throw std::invalid_argument("truncated UTF-8 at byte " + std::to_string(i));
    for (std::size_t k = 1; k < n; ++k)
      if ((static_cast<unsigned char>(text[i + k]) >> 6) != 0x2)
        throw std::invalid_argument("malformed UTF-8 at byte " + std::to_string(i + k));
    out.emplace_back(text.substr(i, n));
    i += n;
  }
  return out;
}

std::optional<std::size_t> Alphabet::index_of(std::string_view letter) const {
  for (std::size_t i = 0; i < letters.size(); ++i)
    if (letters[i] == letter) return i;
  return std::nullopt;
}

std::vector<std::size_t> Alphabet::encode(std::string_view text) const {
  std::vector<std::size_t> out;
  for (const auto& cp : utf8_code_points(text)) {
    auto index = index_of(cp);
    if (!index) throw std::invalid_argument("'" + cp + "' is not in the " + name + " alphabet");
    out.push_back(*index);
  }
  return out;
}

std::string Alphabet::decode(const std::vector<std::size_t>& indices) const {
  std::string out;
  for (auto i : indices) out += i < letters.size() ? letters[i] : std::string("?");
  return out;
}

namespace {
Alphabet from_code_points(std::string name, std::string_view all) {
  return Alphabet{std::move(name), utf8_code_points(all)};
}
}  // namespace

Alphabet builtin_alphabet(std::string_view name) {
  if (name == "binary") return from_code_points("binary", "01");
  if (name == "hex") return from_code_points("hex", "0123456789abcdef");
  if (name == "latin")
    return from_code_points("latin",
                            "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789 "
                            ".,!?:;'\"-()/+=*@#&%");
  if (name == "russian")
    return from_code_points("russian", "АБВГДЕЁЖЗИЙКЛМНОПРСТУФХЦЧШЩЪЫЬЭЮЯ0123456789 ");
  throw std::invalid_argument("unknown alphabet '" + std::string(name) +
                              "' (known: binary, hex, latin, russian, or a file path)");
}

std::vector<std::string> builtin_alphabet_names() {
  return {"binary", "hex", "latin", "russian"};
}

}  // namespace argonaut::phonemes
