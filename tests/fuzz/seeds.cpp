// SPDX-License-Identifier: Apache-2.0
// acttok fuzz seeds: writes valid inputs for every fuzz target into <out>/<target>/ (run by generate_corpus.py).
// The seeds come from the same small fitted tokenizers the targets attack (fuzz_support.hpp), so they start the
// fuzzer deep inside the formats: real codes, real saved files, real Hugging Face directories, real CSV files.
#include <iostream>
#include <sstream>

#include "acttok/codec/hf/files.hpp"
#include "acttok/io/csv.hpp"
#include "fuzz_registry.hpp"
#include "fuzz_support.hpp"

namespace {

using namespace acttok;
using namespace acttok::fuzz;

class seed_dir {
 public:
  seed_dir(const std::filesystem::path& root, const std::string& target) : dir_(root / target) {
    std::filesystem::create_directories(dir_);
  }
  void add(const std::string& bytes) {
    char name[32];
    std::snprintf(name, sizeof name, "seed_%03d", count_++);
    write_bytes(dir_ / name, bytes);
  }
  [[nodiscard]] int count() const noexcept { return count_; }

 private:
  std::filesystem::path dir_;
  int count_ = 0;
};

// Some chunks to encode: the first chunks of two training episodes and of an unseen walk.
std::vector<matrix_d> sample_chunks(acttok::index horizon) {
  std::vector<matrix_d> out;
  const dataset<double>& train = training_data();
  const dataset<double> unseen = walks(1, 40, fuzz_dims, 99);
  for (const matrix_d* ep : {&train[0], &train[3], &unseen[0]})
    for (acttok::index start = 0; start + horizon <= ep->rows() && out.size() % 4 != 3; start += 7)
      out.push_back(ep->middleRows(start, horizon));
  return out;
}

std::string with_options(char flags, const std::string& rest, std::string lengths = {}) {
  return std::string(1, flags) + lengths + rest;
}

template <class Tok>
void token_seeds(seed_dir& out, const Tok& tok, const std::string& prefix = {}) {
  for (const matrix_d& c : sample_chunks(tok.chunker().max_length())) {
    std::string ids;
    const auto code = tok.encode(c);
    write_tokens(ids, code);
    out.add(prefix + with_options(options_byte(decode_mode::strict), ids));
    out.add(prefix + with_options(options_byte(decode_mode::reference), ids));
    out.add(prefix + with_options(options_byte(decode_mode::relaxed), ids.substr(0, ids.size() / 2)));
    // horizon = H and render_length = 2H (bits 2 and 3), as lengths bytes.
    const auto h = static_cast<char>(tok.chunker().max_length() - 1);
    out.add(prefix + with_options(static_cast<char>(4 | 8), ids, std::string{h, static_cast<char>(2 * h + 1)}));
  }
  // Hostile classics: nothing, a negative id, the first id past the vocabulary.
  std::string bad;
  const token_id hostile[] = {-1, static_cast<token_id>(tok.vocab_size()), 0};
  write_tokens(bad, hostile);
  out.add(prefix + with_options(0, {}));
  out.add(prefix + with_options(0, bad));
}

void continuous_seeds(seed_dir& out, const fourier_flow& tok) {
  for (const matrix_d& c : sample_chunks(tok.chunker().max_length())) {
    const auto code = tok.encode(c);
    std::string bytes(code.size() * sizeof(double), '\0');
    std::memcpy(bytes.data(), code.data(), bytes.size());
    out.add(with_options(options_byte(decode_mode::strict), bytes));
    out.add(with_options(options_byte(decode_mode::relaxed), bytes.substr(0, bytes.size() / 2)));
  }
}

void logits_seeds(seed_dir& out) {
  // rows, width (0: the fitted bins'), temperature index, how (bit 7 small logits, bit 6 double, bits 1-2 values).
  std::string s = {2, 0, 0, static_cast<char>(0x80)};
  for (int i = 0; i < 2 * 257; ++i) s.push_back(static_cast<char>((i * 37) % 251));
  out.add(s);
  out.add(std::string{3, 5, 1, static_cast<char>(0x80 | 4)} + std::string(15 + 5, '\x40'));
  out.add(std::string{1, 4, 2, 0x40} + std::string(32, '\0') + std::string(32, '\x01'));
  out.add(std::string{1, 0, 0, 1} + std::string(4 * 256, '\x3f'));
}

template <class Tok>
void file_seeds(seed_dir& out, const Tok& tok) {
  const std::string text = tok.to_json().dump(1) + "\n";
  for (const char mode : {'\0', '\1', '\2', '\3'}) out.add(std::string(1, mode) + text);
}

void hf_seeds(seed_dir& out, const hf_bpe& codec) {
  const std::string tj = hf::tokenizer_json_text(codec);
  hf_fast_config config;
  config.min_token = codec.min_token();
  config.time_horizon = 8;
  config.action_dim = fuzz_dims;
  const std::string pc = hf::processor_config_text(config);
  const std::string tc = hf::tokenizer_config_text(false);
  std::string min_token(4, '\0');
  const auto m = static_cast<std::uint32_t>(codec.min_token());
  for (int i = 0; i < 4; ++i) min_token[static_cast<std::size_t>(i)] = static_cast<char>((m >> (8 * i)) & 0xFF);
  out.add(std::string(1, '\0') + min_token + tj);
  out.add(std::string(1, '\1') + pc);
  out.add(std::string(1, '\2') + tc);
  out.add(std::string(1, '\3') + tj + "\n---\n" + pc + "\n---\n" + tc);
  out.add(std::string(1, '\3') + tj + "\n---\n" + pc);
}

void csv_seeds(seed_dir& out) {
  labeled_dataset d;
  d.name = "seed";
  for (acttok::index e = 0; e < 3; ++e)
    d.episodes.push_back(training_data()[static_cast<std::size_t>(e)].topRows(e + 2));
  d.columns = {"a0", "a1", "a2"};
  std::ostringstream text;
  write_csv(text, d);
  out.add(text.str());
  d.episodes.resize(1);
  std::ostringstream one;
  write_csv(one, d);
  out.add(one.str());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: acttok_fuzz_seeds <corpus root>\n";
    return 2;
  }
  const std::filesystem::path root = argv[1];
  seed_dir bpe(root, "fuzz_bpe_decode"), hf(root, "fuzz_hf_bpe_decode"), vqs(root, "fuzz_vq_decode"),
      bins(root, "fuzz_binning_decode"), ff(root, "fuzz_fourier_flow_decode"), lg(root, "fuzz_logits_decode"),
      files(root, "fuzz_tokenizer_load"), hfl(root, "fuzz_hf_load"), csv(root, "fuzz_csv");
  token_seeds(bpe, fitted_fast());
  token_seeds(hf, fitted_fast_hf());
  token_seeds(vqs, fitted_vq());
  token_seeds(bins, fitted_binning(), std::string(1, '\0'));
  token_seeds(bins, fitted_binning_openvla(), std::string(1, '\1'));
  token_seeds(bins, fitted_bspline(), std::string(1, '\2'));
  continuous_seeds(ff, fitted_fourier_flow());
  logits_seeds(lg);
  file_seeds(files, fitted_fast());
  file_seeds(files, fitted_fast_hf());
  file_seeds(files, fitted_stable_fast());
  file_seeds(files, fitted_vq());
  file_seeds(files, fitted_binning());
  file_seeds(files, fitted_binning_openvla());
  file_seeds(files, fitted_bspline());
  file_seeds(files, fitted_fourier_flow());
  hf_seeds(hfl, fitted_fast_hf().codec());
  csv_seeds(csv);
  // fuzz_paradigm_decode: the paradigm byte, then a strict-mode code of each registered paradigm.
  seed_dir registry(root, "fuzz_paradigm_decode");
  for (std::size_t i = 0; i < registered_paradigm_count(); ++i) {
    const any_tokenizer& tok = registered_paradigm(i);
    const matrix_d chunk = training_data()[1].topRows(tok.max_length());
    std::string code;
    std::visit(
        [&](const auto& v) {
          if constexpr (std::is_same_v<typename std::decay_t<decltype(v)>::value_type, token_id>) {
            write_tokens(code, v);
          } else {
            for (const double x : v) code.append(reinterpret_cast<const char*>(&x), sizeof x);
          }
        },
        tok.encode(chunk));
    registry.add(std::string(1, static_cast<char>(i)) + with_options(options_byte(decode_mode::strict), code));
  }
  for (const auto* s : {&bpe, &hf, &vqs, &bins, &ff, &lg, &files, &hfl, &csv, &registry})
    if (s->count() == 0) return 1;
  std::cout << "acttok_fuzz_seeds: wrote seeds under " << root.string() << "\n";
  return 0;
}
