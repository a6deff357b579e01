// SPDX-License-Identifier: Apache-2.0
// rtc_study: splice smoothness (A-VI / A-AI around each splice) of real-time chunking for codes, per dataset,
// paradigm, delay and splice policy, on action CSV files (the shared datasets' format).
//   acttok_rtc_study [--episodes N] DATASET_DIR_OR_CSV...
#include "acttok/io/csv.hpp"
#include "rtc_study_table.hpp"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

int main(int argc, char** argv) {
  acttok::study::rtc_study_options opt;
  int first = 1;
  if (argc > 2 && std::string(argv[1]) == "--episodes") {
    opt.max_episodes = std::strtoull(argv[2], nullptr, 10);
    first = 3;
  }
  if (first >= argc) {
    std::fprintf(stderr, "usage: %s [--episodes N] DATASET_DIR_OR_CSV...\n", argv[0]);
    return 2;
  }
  std::printf("policy error sigma = %.2f (normalized units), H = %lld, margin = %lld; A-VI / A-AI over the 6 ticks "
              "around each splice\n\n",
              opt.sigma, static_cast<long long>(opt.horizon), static_cast<long long>(opt.margin));
  std::printf("| dataset | paradigm | d | splices | naive A-VI | projection A-VI | blend A-VI | ensemble A-VI | naive A-AI "
              "| projection A-AI | blend A-AI | ensemble A-AI |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (int i = first; i < argc; ++i) {
    std::filesystem::path p = argv[i];
    if (std::filesystem::is_directory(p)) p /= "actions.csv";
    try {
      const auto data = acttok::read_csv(p);
      const std::string name = p.parent_path().filename().string();
      for (const auto& r : acttok::study::rtc_study(data.episodes, opt)) {
        std::printf("| %s | %s | %lld | %lld | %.4g | %.4g | %.4g | %.4g | %.4g | %.4g | %.4g | %.4g |\n", name.c_str(),
                    r.paradigm.c_str(), static_cast<long long>(r.delay), static_cast<long long>(r.naive.splices),
                    r.naive.a_vi, r.projection.a_vi, r.blend.a_vi, r.ensemble.a_vi, r.naive.a_ai, r.projection.a_ai,
                    r.blend.a_ai, r.ensemble.a_ai);
        std::fflush(stdout);
      }
    } catch (const acttok::error& e) {
      std::fprintf(stderr, "rtc_study: %s\n", e.what());
      return 1;
    }
  }
  return 0;
}
