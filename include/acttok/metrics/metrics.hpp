// SPDX-License-Identifier: Apache-2.0
// acttok: umbrella header for every metric (smoothness, reconstruction, token statistics, success, correlation).
#pragma once

#include "acttok/metrics/correlation.hpp"
#include "acttok/metrics/reconstruction.hpp"
#include "acttok/metrics/smoothness.hpp"
#include "acttok/metrics/success.hpp"
#include "acttok/metrics/token_stats.hpp"
