// SPDX-License-Identifier: Apache-2.0
// Checks acttok's GPT-2 regex classes against the engine's classification of every code point.
#include "acttok/codec/hf/unicode.hpp"

#include "../support/data.hpp"

#include <doctest/doctest.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

using acttok::hf::char_class;
using acttok::hf::classify;

TEST_CASE("unicode: classes agree with the tokenizers engine on every non-surrogate code point") {
  // hf_unicode_classes.txt is written by generate_hf_unicode_classes.py from the engine's pre-tokenizer.
  std::ifstream in(acttok::test::fixture("hf_unicode_classes.txt"));
  REQUIRE(in);
  std::vector<std::pair<std::uint32_t, char>> runs;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::string hex;
    char cls = 0;
    fields >> hex >> cls;
    runs.emplace_back(std::uint32_t(std::stoul(hex, nullptr, 16)), cls);
  }
  REQUIRE(runs.size() > 100);
  std::size_t checked = 0, wrong = 0;
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const std::uint32_t end = r + 1 < runs.size() ? runs[r + 1].first : 0x110000;
    if (runs[r].second == '-') continue;  // surrogates: the engine cannot see them
    const char_class expected = runs[r].second == 'L'   ? char_class::letter
                                : runs[r].second == 'N' ? char_class::number
                                : runs[r].second == 'S' ? char_class::space
                                                        : char_class::other;
    for (std::uint32_t cp = runs[r].first; cp < end; ++cp) {
      ++checked;
      if (classify(char32_t(cp)) != expected && ++wrong <= 10) {
        FAIL_CHECK("U+", std::hex, cp, " classified ", int(classify(char32_t(cp))), ", engine says ", runs[r].second);
      }
    }
  }
  CHECK(wrong == 0);
  CHECK(checked == 0x110000 - 0x800);
}

TEST_CASE("unicode: a few well-known classes") {
  CHECK(classify(U'a') == char_class::letter);
  CHECK(classify(U'\u0162') == char_class::letter);  // FAST+ coefficient 0
  CHECK(classify(U'\u00D7') == char_class::other);   // ×, FAST+ coefficient −139
  CHECK(classify(U'7') == char_class::number);
  CHECK(classify(U'\u00B2') == char_class::number);  // ², No
  CHECK(classify(U'\u0085') == char_class::space);
  CHECK(classify(U'\u001C') == char_class::other);   // Python isspace() says yes; \s does not
  CHECK(classify(U'\u200B') == char_class::other);   // zero width space is not White_Space
  CHECK(classify(char32_t(0x110000)) == char_class::other);
}
