# SPDX-License-Identifier: Apache-2.0
# The io tests read HDF5 fixtures, so acttok_test_io links the HDF5 C library and enables acttok's HDF5 reader.
# Only programs that include acttok/io/hdf5.hpp (or reader.hpp with ACTTOK_WITH_HDF5) need this.
enable_language(C)  # FindHDF5 probes the C wrapper with a C test program
find_package(HDF5 REQUIRED COMPONENTS C)
target_link_libraries(acttok_test_io PRIVATE HDF5::HDF5)
target_compile_definitions(acttok_test_io PRIVATE ACTTOK_WITH_HDF5)
