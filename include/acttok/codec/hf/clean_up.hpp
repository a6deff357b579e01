// SPDX-License-Identifier: Apache-2.0
// acttok: transformers' clean_up_tokenization_spaces, applied to decoded text when a tokenizer's config asks for it.
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace acttok::hf {

/// transformers' `clean_up_tokenization` on decoded code points: " ." → ".", " ?" → "?", " !" → "!", " ," → ",",
/// " ' " → "'", " n't" → "n't", " 'm" → "'m", " 's" → "'s", " 've" → "'ve", " 're" → "'re": Python's str.replace in
/// this order, each left to right and non-overlapping (it changes the length, hence the symbol count).
template <class = void>
void clean_up_tokenization_spaces(std::vector<char32_t>& text) {
  static const std::pair<std::u32string_view, std::u32string_view> rules[] = {
      {U" .", U"."},   {U" ?", U"?"},     {U" !", U"!"},     {U" ,", U","},     {U" ' ", U"'"},
      {U" n't", U"n't"}, {U" 'm", U"'m"}, {U" 's", U"'s"}, {U" 've", U"'ve"}, {U" 're", U"'re"}};
  std::u32string s(text.begin(), text.end());
  for (const auto& [from, to] : rules) {
    std::u32string r;
    std::size_t pos = 0;
    for (std::size_t hit; (hit = s.find(from, pos)) != std::u32string::npos; pos = hit + from.size()) {
      r.append(s, pos, hit - pos);
      r.append(to);
    }
    r.append(s, pos, std::u32string::npos);
    s = std::move(r);
  }
  text.assign(s.begin(), s.end());
}

}  // namespace acttok::hf
