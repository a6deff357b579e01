// SPDX-License-Identifier: Apache-2.0
// Static tests: every policy models its role's concept, and things that are not policies do not.
#include <doctest/doctest.h>

#include "acttok/chunk/fixed.hpp"
#include "acttok/normalize/identity.hpp"
#include "acttok/normalize/mean_std.hpp"
#include "acttok/normalize/quantile.hpp"
#include "acttok/quantize/scale_round.hpp"
#include "acttok/transform/dct.hpp"
#include "acttok/transform/identity.hpp"

namespace {
struct missing_inverse {  // a transform that forgot inverse(): must not model Transform
  static constexpr std::string_view kind = "missing_inverse";
  acttok::matrix_f forward(const acttok::matrix_f& x) const { return x; }
  acttok::matrix_d forward(const acttok::matrix_d& x) const { return x; }
  acttok::index rows_for(acttok::index n) const { return n; }
  acttok::index natural_length(acttok::index n) const { return n; }
  acttok::json to_json() const { return {}; }
  static missing_inverse from_json(const acttok::json&) { return {}; }
};
}  // namespace

static_assert(acttok::Transform<acttok::dct2>);
static_assert(acttok::Transform<acttok::identity_transform>);
static_assert(!acttok::Transform<missing_inverse>);
static_assert(!acttok::Transform<int>);
static_assert(acttok::Quantizer<acttok::scale_round>);
static_assert(!acttok::Quantizer<acttok::dct2>);
static_assert(acttok::Normalizer<acttok::quantile_normalizer>);
static_assert(acttok::Normalizer<acttok::mean_std_normalizer>);
static_assert(acttok::Normalizer<acttok::identity_normalizer>);
static_assert(!acttok::Normalizer<acttok::scale_round>);
static_assert(acttok::Chunker<acttok::fixed_chunker>);
static_assert(!acttok::Chunker<acttok::dct2>);
static_assert(!acttok::Serializable<missing_inverse*>);

TEST_CASE("concepts are checked at compile time") { CHECK(acttok::Transform<acttok::dct2>); }
