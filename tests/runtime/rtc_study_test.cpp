// SPDX-License-Identifier: Apache-2.0
// On the shared datasets, splices projected onto the frozen prefix are smoother (A-VI, A-AI) than naive splices.
#include "../../examples/rtc_study_table.hpp"
#include "../support/data.hpp"
#include "acttok/io/csv.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cstddef>
#include <iterator>

TEST_CASE("real-time chunking: projection splices have lower A-VI and A-AI than naive splices on the shared data" *
          acttok::test::needs_shared_data) {
  for (const char* name : acttok::test::shared_dataset_names) {
    const auto file = acttok::test::shared_dataset(name);
    if (!file) {
      acttok::test::skip_missing_dataset(name);
      continue;
    }
    // The tokenizers are fitted on, and replay, the first 12 episodes (the study program uses every episode,
    // docs/runtime.md): fitting on all of pusht's or unitree's would take minutes under the sanitizers.
    const auto episodes = acttok::read_csv(*file).episodes;
    const acttok::dataset<double> first(episodes.begin(),
                                        episodes.begin() + std::min<std::ptrdiff_t>(12, std::ssize(episodes)));
    for (const auto& r : acttok::study::rtc_study(first)) {
      CAPTURE(name);
      CAPTURE(r.paradigm);
      CAPTURE(r.delay);
      // Bridge's 10-step episodes give few or no measurable splices (3 ticks each side needed).
      if (r.naive.splices < 30) continue;
      // d = 4 frozen actions against K = 5 Fourier coefficients: the projection would extrapolate and amplify the
      // residual, so projection_splice falls back to the naive splice (gain_limit, counted): equal, not lower.
      if (r.paradigm == "fourier_flow" && r.delay >= 4) continue;
      CHECK(r.projection.splices == r.naive.splices);
      CHECK(r.projection.a_vi < r.naive.a_vi);
      CHECK(r.projection.a_ai < r.naive.a_ai);
    }
  }
}
