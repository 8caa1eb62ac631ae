// The CLI's checks on what it is given and what it writes: whole numbers that are whole, JSON
// integers that fit, and outputs that never overwrite the input or each other.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "cli_common.h"  // UsageError

namespace lanteri::cli {

// `text` as an integer in [lo, hi]; "2.7", "-1" for a count, "1e3x" are UsageErrors naming `flag`.
int64_t parse_whole_number(const std::string& flag, const std::string& text, int64_t lo,
                           int64_t hi);

// A JSON value as an int in [lo, hi], or an InputError naming `what` (never a silent wrap).
int json_int(const nlohmann::json& x, const std::string& what, int64_t lo, int64_t hi);

// Refuses (UsageError) an output that is one of the input files, or two outputs that are the
// same file. Both hold (flag, path) pairs; empty paths are ignored.
using NamedPaths = std::vector<std::pair<std::string, std::string>>;
void check_outputs(const NamedPaths& inputs, const NamedPaths& outputs);

// Writes text atomically (temporary file, checked writes, rename); InputError on failure.
void write_text_file(const std::string& path, const std::string& text);

}  // namespace lanteri::cli
