// expect: required expression .*t\.inverse\(xf, n\).* is invalid
// A transform without inverse() must be rejected where the tokenizer is instantiated, naming the missing member.
#include "acttok/chunk/fixed.hpp"
#include "acttok/normalize/identity.hpp"
#include "acttok/quantize/scale_round.hpp"
#include "acttok/tokenizer.hpp"

struct no_inverse {
  static constexpr std::string_view kind = "no_inverse";
  acttok::matrix_f forward(const acttok::matrix_f& x) const { return x; }
  acttok::matrix_d forward(const acttok::matrix_d& x) const { return x; }
  acttok::index rows_for(acttok::index n) const { return n; }
  acttok::index natural_length(acttok::index n) const { return n; }
  acttok::json to_json() const { return {}; }
  static no_inverse from_json(const acttok::json&) { return {}; }
};

struct int_codec {
  using symbol_type = acttok::symbol;
  using code_type = acttok::token_id;
  static constexpr std::string_view kind = "int_codec";
  std::vector<acttok::token_id> encode(std::span<const acttok::symbol> s) const { return {s.begin(), s.end()}; }
  acttok::result<std::vector<acttok::symbol>> try_decode(std::span<const acttok::token_id> c) const {
    return std::vector<acttok::symbol>(c.begin(), c.end());
  }
  acttok::json to_json() const { return {}; }
  static int_codec from_json(const acttok::json&) { return {}; }
};

int main() {
  acttok::tokenizer<acttok::identity_normalizer, acttok::fixed_chunker, no_inverse, acttok::scale_round, int_codec> t;
  (void)t;
}
