# SPDX-License-Identifier: Apache-2.0
# Tests that run the built `acttok` tool (target acttok_tool, built from examples/ when ACTTOK_BUILD_EXAMPLES is on):
# the built-in data, the committed tiny fixtures tests/fixtures/tool_*, and bad input with its exit codes
# (1: bad data, 2: usage) and one-line messages. acttok_test_tool itself (report_test.cpp) needs none of this.
if(NOT ACTTOK_BUILD_EXAMPLES)
  return()
endif()

set(run ${CMAKE_CURRENT_SOURCE_DIR}/run_tool.cmake)
set(fx ${PROJECT_SOURCE_DIR}/tests/fixtures)
set(work ${CMAKE_CURRENT_BINARY_DIR}/work)
file(MAKE_DIRECTORY ${work})

# acttok_tool_test(<name> EXIT <code> ARGS <args...> [STDOUT <regex>] [STDERR <regex>] [NOT_STDOUT <regex>]
#                  [INPUT <stdin file>] [OUTPUT <stdout file>])
function(acttok_tool_test name)
  cmake_parse_arguments(T "" "EXIT;STDOUT;STDERR;NOT_STDOUT;INPUT;OUTPUT" "ARGS" ${ARGN})
  string(REPLACE ";" "|" args "${T_ARGS}")
  add_test(NAME tool.${name}
           COMMAND ${CMAKE_COMMAND} -DTOOL=$<TARGET_FILE:acttok_tool> "-DARGS=${args}" -DEXIT=${T_EXIT}
                   "-DSTDOUT=${T_STDOUT}" "-DSTDERR=${T_STDERR}" "-DNOT_STDOUT=${T_NOT_STDOUT}" "-DINPUT=${T_INPUT}"
                   "-DOUTPUT=${T_OUTPUT}" -P ${run})
endfunction()

set(all_paradigms fast stable-fast token-targeted vq binning fourier-flow bspline fast-hf)  # the registry's order
string(REPLACE ";" "," all_csv "${all_paradigms}")
string(REPLACE ";" "|" all_bar "${all_paradigms}")

# ---- help and usage errors (exit 2) ----------------------------------------------------------------------------
acttok_tool_test(help EXIT 0 ARGS --help STDOUT "compare.*fit.*encode.*decode.*stats")
acttok_tool_test(no_subcommand EXIT 2 ARGS "" STDERR "^acttok: .*subcommand")
acttok_tool_test(unknown_option EXIT 2 ARGS compare --frobnicate STDERR "^acttok: .*--frobnicate")
acttok_tool_test(unknown_paradigm EXIT 2 ARGS compare --paradigms fast,turbo
                 STDERR "unknown paradigm 'turbo', expected one of fast, stable-fast")
acttok_tool_test(bad_horizon EXIT 2 ARGS compare --horizon 0 STDERR "--horizon")
acttok_tool_test(bad_holdout EXIT 2 ARGS compare --holdout 1.5 STDERR "--holdout: .*expected a fraction")
acttok_tool_test(fit_missing_out EXIT 2 ARGS fit --paradigm fast --data ${fx}/tool_small.csv STDERR "--out")

# ---- compare on the built-in data: the README's first command --------------------------------------------------
acttok_tool_test(compare_builtin EXIT 0 ARGS compare --json ${work}/builtin.json --plots ${work}/builtin_plots
                 STDOUT "synthetic-7d.*paradigm +code +tokens/chunk.*\nfast .*\nstable-fast .*\ntoken-targeted .*\nvq .*\nbinning .*\nfourier-flow .*\nbspline .*\nfast-hf .*single-threaded")
set_tests_properties(tool.compare_builtin PROPERTIES FIXTURES_SETUP tool_builtin TIMEOUT 300)
add_test(NAME tool.compare_builtin_json
         COMMAND ${CMAKE_COMMAND} -DJSON=${work}/builtin.json -DPARADIGMS=${all_bar} -DEPISODES=50 -DSTEPS= -DDIMS=7
                 -DHORIZON=10 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_compare_json.cmake)
set_tests_properties(tool.compare_builtin_json PROPERTIES FIXTURES_REQUIRED tool_builtin)

# ---- compare on the tiny fixture, a subset of paradigms, every output ------------------------------------------
acttok_tool_test(compare_fixture EXIT 0
                 ARGS compare --data ${fx}/tool_small.csv --horizon 8 --paradigms ${all_csv} --holdout 0.34
                      --json ${work}/small.json --plots ${work}/small_plots --min-time 0
                 STDOUT "tool_small \\(3 episodes, 127 steps, 3 dims\\).*fit on 2 episodes, measured on 1 held-out")
set_tests_properties(tool.compare_fixture PROPERTIES FIXTURES_SETUP tool_small)
add_test(NAME tool.compare_fixture_json
         COMMAND ${CMAKE_COMMAND} -DJSON=${work}/small.json -DPARADIGMS=${all_bar} -DEPISODES=3 -DSTEPS=127 -DDIMS=3
                 -DHORIZON=8 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_compare_json.cmake)
set_tests_properties(tool.compare_fixture_json PROPERTIES FIXTURES_REQUIRED tool_small)
find_program(ACTTOK_TOOL_PYTHON NAMES python3)
if(ACTTOK_TOOL_PYTHON)  # every figure must be well-formed XML with an <svg> root (what browsers and GitHub need)
  add_test(NAME tool.compare_fixture_svg
           COMMAND ${ACTTOK_TOOL_PYTHON} -c
                   "import sys, xml.etree.ElementTree as E; [sys.exit(f + ': root is not svg') for f in sys.argv[1:] if not E.parse(f).getroot().tag.endswith('svg')]"
                   ${work}/small_plots/token_lengths.svg ${work}/small_plots/complexity.svg
                   ${work}/small_plots/trajectories.svg)
  set_tests_properties(tool.compare_fixture_svg PROPERTIES FIXTURES_REQUIRED tool_small)
endif()
# ---- sweeps: a grid over registry options, one JSON with every point, the trade-off figure ------------------------
acttok_tool_test(compare_sweep EXIT 0
                 ARGS compare --data ${fx}/tool_small.csv --horizon 8 --paradigms fast,vq,binning --holdout 0.34
                      --min-time 0 --sweep vocab_size=64,128 --sweep codes=16,32 --token-budget 20 --rate 10
                      --json ${work}/sweep.json --plots ${work}/sweep_plots
                 STDOUT "paradigm +code +tokens/chunk +p50/p90/p99/max +> 20 .*tokens/s.*Pareto\n-+\nfast vocab_size=64 .*\nfast vocab_size=128 .*\nvq codes=16 .*\nvq codes=32 .*\nbinning .*wrote .*sweep_plots/tradeoff.svg")
set_tests_properties(tool.compare_sweep PROPERTIES FIXTURES_SETUP tool_sweep)
add_test(NAME tool.compare_sweep_json
         COMMAND ${CMAKE_COMMAND} -DJSON=${work}/sweep.json -DPARADIGMS=fast|fast|vq|vq|binning -DEPISODES=3 -DSTEPS=127
                 -DDIMS=3 -DHORIZON=8 -DSWEEP=vocab_size|codes -DBUDGET=20 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_compare_json.cmake)
set_tests_properties(tool.compare_sweep_json PROPERTIES FIXTURES_REQUIRED tool_sweep)
if(ACTTOK_TOOL_PYTHON)
  add_test(NAME tool.compare_sweep_svg
           COMMAND ${ACTTOK_TOOL_PYTHON} -c
                   "import sys, xml.etree.ElementTree as E; r = E.parse(sys.argv[1]).getroot(); sys.exit(0 if r.tag.endswith('svg') and 'Pareto front' in E.tostring(r, encoding='unicode') else 'tradeoff.svg: no svg root or no Pareto front')"
                   ${work}/sweep_plots/tradeoff.svg)
  set_tests_properties(tool.compare_sweep_svg PROPERTIES FIXTURES_REQUIRED tool_sweep)
endif()
acttok_tool_test(sweep_unknown_option EXIT 2 ARGS compare --sweep vocab_sz=1,2
                 STDERR "^acttok: compare --sweep: unknown option 'vocab_sz'; the options of fast, .* are horizon, stride")
acttok_tool_test(sweep_not_of_paradigm EXIT 2 ARGS compare --paradigms fast,stable-fast --sweep codes=16
                 STDERR "^acttok: compare --sweep: 'codes' is not an option of fast, stable-fast; it is one of vq")
acttok_tool_test(sweep_bad_value EXIT 2 ARGS compare --paradigms vq --sweep codes=16,abc
                 STDERR "compare --sweep: vq codes=abc is refused: .*option 'codes' is \"abc\", expected an integer")
acttok_tool_test(sweep_no_values EXIT 2 ARGS compare --sweep scale
                 STDERR "compare --sweep: 'scale' is not of the form option=value,value")
acttok_tool_test(bad_token_budget EXIT 2 ARGS compare --token-budget -3 STDERR "--token-budget")
acttok_tool_test(compare_npy EXIT 0 ARGS compare --data ${fx}/tool_small.npy --paradigms fast,binning --horizon 5
                 --min-time 0 STDOUT "tool_small \\(3 episodes, 105 steps, 3 dims\\)")
acttok_tool_test(compare_same_episodes EXIT 0
                 ARGS compare --data ${fx}/tool_small.csv --paradigms vq --holdout 0 --min-time 0
                 STDOUT "fitted and measured on the same 3 episode")

# ---- fit → encode → decode → stats round trip ------------------------------------------------------------------
acttok_tool_test(fit_fast EXIT 0 ARGS fit --paradigm fast --data ${fx}/tool_small.csv --horizon 10 --vocab-size 128
                 --out ${work}/fast.json STDOUT "fitted fast on tool_small \\(3 episodes, 127 steps, 3 dims\\)")
set_tests_properties(tool.fit_fast PROPERTIES FIXTURES_SETUP tool_fitted)
acttok_tool_test(encode_fast EXIT 0 ARGS encode --tokenizer ${work}/fast.json --data ${fx}/tool_small.csv --horizon 10
                 --stride 10 OUTPUT ${work}/codes.jsonl STDOUT "^(\\[[0-9]+(,[0-9]+)*\\]\n)+$")
set_tests_properties(tool.encode_fast PROPERTIES FIXTURES_REQUIRED tool_fitted FIXTURES_SETUP tool_encoded)
# 40, 35 and 52 steps in chunks of 10: 4 + 4 + 6 = 14 chunks, each decoded into one 10-step CSV episode.
acttok_tool_test(decode_fast EXIT 0 ARGS decode --tokenizer ${work}/fast.json --horizon 10 INPUT ${work}/codes.jsonl
                 OUTPUT ${work}/decoded.csv STDOUT "^episode,t,a0,a1,a2\n0,0,")
set_tests_properties(tool.decode_fast PROPERTIES FIXTURES_REQUIRED tool_encoded FIXTURES_SETUP tool_decoded)
acttok_tool_test(stats_decoded EXIT 0 ARGS stats --data ${work}/decoded.csv
                 STDOUT "episodes 14, steps 140, dims 3; episode length min 10, mean 10.0, max 10")
set_tests_properties(tool.stats_decoded PROPERTIES FIXTURES_REQUIRED tool_decoded)
acttok_tool_test(decode_wrong_horizon EXIT 1 ARGS decode --tokenizer ${work}/fast.json --horizon 7
                 INPUT ${work}/codes.jsonl STDERR "^acttok: error: decode: stdin line 1: .*horizon 7")
set_tests_properties(tool.decode_wrong_horizon PROPERTIES FIXTURES_REQUIRED tool_encoded)
file(WRITE ${work}/garbage.jsonl "\nnot json\n")  # the blank line is skipped, the second one is reported
acttok_tool_test(decode_garbage EXIT 1 ARGS decode --tokenizer ${work}/fast.json INPUT ${work}/garbage.jsonl
                 STDERR "^acttok: error: decode: stdin line 2: not valid JSON")
set_tests_properties(tool.decode_garbage PROPERTIES FIXTURES_REQUIRED tool_fitted)
file(WRITE ${work}/unknown_id.jsonl "[99999]\n")
acttok_tool_test(decode_unknown_id EXIT 1 ARGS decode --tokenizer ${work}/fast.json INPUT ${work}/unknown_id.jsonl
                 STDERR "^acttok: error: decode: stdin line 1: .*99999")
set_tests_properties(tool.decode_unknown_id PROPERTIES FIXTURES_REQUIRED tool_fitted)
# decode --report: rates per outcome and reason over a file of codes (one good, two too short, one unknown id)
file(WRITE ${work}/mixed_codes.jsonl "[99999]\n[0]\n[0,1]\n")
acttok_tool_test(decode_report EXIT 0 ARGS decode --tokenizer ${work}/fast.json --horizon 10 --mode relaxed --report
                 INPUT ${work}/mixed_codes.jsonl
                 STDOUT "decode report: 3 codes, mode relaxed.*padded +2 +66.67%.*zeros +1 +33.33%.*invalid_token +1 +33.33% +1\n.*wrong_length +2 +66.67% +2\n.*wrong lengths \\(symbols found / expected, 0: any multiple of D\\): 1/30 x1 2/30 x1")
set_tests_properties(tool.decode_report PROPERTIES FIXTURES_REQUIRED tool_fitted)
acttok_tool_test(decode_bad_mode EXIT 2 ARGS decode --tokenizer ${work}/fast.json --mode lenient
                 INPUT ${work}/mixed_codes.jsonl STDERR "--mode is 'lenient', expected strict, reference, relaxed or hold")
set_tests_properties(tool.decode_bad_mode PROPERTIES FIXTURES_REQUIRED tool_fitted)
acttok_tool_test(encode_wrong_dims EXIT 1 ARGS encode --tokenizer ${work}/fast.json --data ${fx}/tool_small_2d.csv
                 --horizon 10 STDERR "^acttok: error: encode: .*tool_small_2d.csv has 2 action dimensions.* fitted on 3")
set_tests_properties(tool.encode_wrong_dims PROPERTIES FIXTURES_REQUIRED tool_fitted)
acttok_tool_test(load_not_a_tokenizer EXIT 1 ARGS encode --tokenizer ${fx}/tool_small.csv --data ${fx}/tool_small.csv
                 STDERR "^acttok: error: .*tool_small.csv.*not valid JSON")
acttok_tool_test(stats_fixture EXIT 0 ARGS stats --data ${fx}/tool_small.csv
                 STDOUT "episodes 3, steps 127, dims 3; episode length min 35, mean 42.3, max 52.*\n2 +a2 +-1.000 +1.000")

# ---- bad data (exit 1, one line naming the file and the place) -------------------------------------------------
acttok_tool_test(missing_file EXIT 1 ARGS compare --data ${work}/does_not_exist.csv
                 STDERR "^acttok: error: .*does_not_exist.csv: no such file\n$")
acttok_tool_test(ragged_csv EXIT 1 ARGS compare --data ${fx}/tool_bad_ragged.csv STDERR "tool_bad_ragged.csv:4: ragged row")
acttok_tool_test(nan_csv EXIT 1 ARGS stats --data ${fx}/tool_bad_nan.csv STDERR "tool_bad_nan.csv:6: .*NaN")
acttok_tool_test(text_csv EXIT 1 ARGS fit --paradigm fast --data ${fx}/tool_bad_text.csv --out ${work}/never.json
                 STDERR "tool_bad_text.csv:8: .*a2")
acttok_tool_test(bad_hdf5_shape EXIT 1 ARGS compare --data ${fx}/tool_bad_shape.hdf5
                 STDERR "tool_bad_shape.hdf5.*demo_1")
acttok_tool_test(unknown_extension EXIT 1 ARGS stats --data ${fx}/generate_tool_fixtures.py
                 STDERR "unknown extension '.py'")

# ---- Hugging Face files: fit fast-hf, export, import; the directory encodes exactly as the acttok file ------------
acttok_tool_test(fit_fast_hf EXIT 0 ARGS fit --paradigm fast-hf --data ${fx}/tool_small.csv --vocab-size 128
                 --out ${work}/hf.json STDOUT "fitted fast-hf on tool_small")
set_tests_properties(tool.fit_fast_hf PROPERTIES FIXTURES_SETUP tool_hf_fit)
acttok_tool_test(export_hf EXIT 0 ARGS export-hf --tokenizer ${work}/hf.json --out ${work}/hf_dir
                 STDOUT "wrote .*hf_dir/tokenizer.json")
set_tests_properties(tool.export_hf PROPERTIES FIXTURES_REQUIRED tool_hf_fit FIXTURES_SETUP tool_hf_dir)
acttok_tool_test(import_hf EXIT 0 ARGS import-hf ${work}/hf_dir --out ${work}/hf_imported.json
                 STDOUT "imported .*hf_dir \\(fast-hf, vocabulary 128, 3 dims\\)")
set_tests_properties(tool.import_hf PROPERTIES FIXTURES_REQUIRED tool_hf_dir)
acttok_tool_test(encode_hf_file EXIT 0 ARGS encode --tokenizer ${work}/hf.json --data ${fx}/tool_small.csv --horizon 10
                 --stride 5 OUTPUT ${work}/hf_file_codes.jsonl STDOUT "^\\[[0-9]")
acttok_tool_test(encode_hf_dir EXIT 0 ARGS encode --tokenizer ${work}/hf_dir --data ${fx}/tool_small.csv --horizon 10
                 --stride 5 OUTPUT ${work}/hf_dir_codes.jsonl STDOUT "^\\[[0-9]")
set_tests_properties(tool.encode_hf_file PROPERTIES FIXTURES_REQUIRED tool_hf_fit FIXTURES_SETUP tool_hf_codes)
set_tests_properties(tool.encode_hf_dir PROPERTIES FIXTURES_REQUIRED tool_hf_dir FIXTURES_SETUP tool_hf_codes)
# Two refused chunks in different parts of a block (encoded in parallel): the first in file order is named.
acttok_tool_test(encode_refused_late EXIT 1 ARGS encode --tokenizer ${work}/hf.json --data ${fx}/tool_refused_late.csv
                 --horizon 1 STDERR "^acttok: error: encode: .*tool_refused_late.csv: episode 4, chunk at step 3: .*int32"
                 STDOUT "^\\[[0-9]")  # STDOUT last: CMake does not split a list at ';' after an unclosed '['
set_tests_properties(tool.encode_refused_late PROPERTIES FIXTURES_REQUIRED tool_hf_fit)
add_test(NAME tool.encode_hf_same
         COMMAND ${CMAKE_COMMAND} -E compare_files ${work}/hf_file_codes.jsonl ${work}/hf_dir_codes.jsonl)
set_tests_properties(tool.encode_hf_same PROPERTIES FIXTURES_REQUIRED tool_hf_codes)
# Tie-prone chunks (values on 0.05 grids, constant runs): the Hugging Face directory gives the reference's ids, from
# SciPy's DCT and the `tokenizers` engine (tests/fixtures/generate_scipy_dct_ties.py), to the last id.
acttok_tool_test(encode_hf_ties EXIT 0 ARGS encode --tokenizer ${fx}/hf_acttok_small --data ${fx}/hf_ties.csv
                 --horizon 10 --stride 10 OUTPUT ${work}/hf_ties_codes.jsonl STDOUT "^\\[[0-9]")
set_tests_properties(tool.encode_hf_ties PROPERTIES FIXTURES_SETUP tool_hf_ties)
add_test(NAME tool.encode_hf_ties_reference
         COMMAND ${CMAKE_COMMAND} -E compare_files ${work}/hf_ties_codes.jsonl ${fx}/hf_ties_ids.jsonl)
set_tests_properties(tool.encode_hf_ties_reference PROPERTIES FIXTURES_REQUIRED tool_hf_ties)
acttok_tool_test(export_native_fast EXIT 1 ARGS export-hf --tokenizer ${work}/fast.json --out ${work}/never_dir
                 STDERR "is a fast tokenizer; only the Hugging Face compatible FAST")
set_tests_properties(tool.export_native_fast PROPERTIES FIXTURES_REQUIRED tool_fitted)
acttok_tool_test(import_not_dir EXIT 1 ARGS import-hf ${fx}/tool_small.csv --out ${work}/never.json
                 STDERR "is not a directory")

# ---- hostile input: every command under a 4 GiB address-space cap and a 5 s time cap ---------------------------
# The inputs (JSON nested 100,000 deep, a 100,000-id code, /dev/zero, a 2 GiB sparse file, ids and sizes of 1e9 in
# files with their checksum fixed up) are generated by the script in the build tree; nothing big is committed.
if(ACTTOK_TOOL_PYTHON)
  add_test(NAME tool.hostile_inputs
           COMMAND ${ACTTOK_TOOL_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/hostile_inputs.py $<TARGET_FILE:acttok_tool>
                   ${fx}/tool_small.csv ${work}/hostile)
  set_tests_properties(tool.hostile_inputs PROPERTIES TIMEOUT 300)
endif()
