#pragma once
// The one reader of a number from the project's own JSON files (health/<process>.json, summary.json): the
// first `"key":` at any depth. Not a JSON parser; start-up, tests and tools only.
#include <optional>
#include <string>

namespace toro {

/// The number after "key": in `json` (first occurrence at any depth); nullopt when the key is missing or
/// its value is not a number (e.g. null).
std::optional<double> jsonNumber(const std::string& json, const std::string& key);

}  // namespace toro
