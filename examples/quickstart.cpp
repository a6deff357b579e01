// SPDX-License-Identifier: Apache-2.0
// The README's first program: fit FAST on demonstrations, encode one chunk to tokens, decode it back.
#include <acttok/acttok.hpp>

#include <cstdio>

int main() {
  // 50 deterministic demonstrations of a 7-D arm (6 end-effector deltas + gripper); any dataset<double> works.
  const acttok::dataset<double> demos = acttok::generate_synthetic().episodes;

  acttok::fast tok = acttok::make_fast({.horizon = 10, .vocab_size = 1024});
  tok.fit(demos);  // quantile normalizer, symbol alphabet, BPE merges — deterministic

  const acttok::matrix_d chunk = demos[0].topRows(10);             // 10 steps × 7 dims, raw actions
  const std::vector<acttok::token_id> tokens = tok.encode(chunk);  // what a VLA model learns to predict
  const acttok::matrix_d actions = tok.decode(tokens);             // throws acttok::decode_error on bad tokens

  std::printf("%zu tokens for %td values; max |error| %.4f\n", tokens.size(), chunk.size(),
              (actions - chunk).cwiseAbs().maxCoeff());
  tok.save("fast_tokenizer.json");  // versioned JSON; acttok::fast::load reads it back
}
