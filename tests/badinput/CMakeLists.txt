# SPDX-License-Identifier: Apache-2.0
# The bad-input tests read HDF5 files through acttok's reader, so acttok_test_badinput links the HDF5 C library.
enable_language(C)  # FindHDF5 probes the C wrapper with a C test program
find_package(HDF5 REQUIRED COMPONENTS C)
target_link_libraries(acttok_test_badinput PRIVATE HDF5::HDF5)
target_compile_definitions(acttok_test_badinput PRIVATE ACTTOK_WITH_HDF5)
