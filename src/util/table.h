// Lookups shared by sbv's tables (methods, metric groups, density models,
// depth conventions): rows with a `name`, found by it and listed for help
// and error messages.
#pragma once

#include <string>
#include <vector>

namespace sbv {

// The row named `name`, or nullptr.
template <class Row>
const Row* find_row(const std::vector<Row>& table, const std::string& name) {
  for (const Row& r : table)
    if (name == r.name) return &r;
  return nullptr;
}

// "a, b, c": the rows' names in table order.
template <class Row>
std::string row_names(const std::vector<Row>& table) {
  std::string s;
  for (const Row& r : table) s += (s.empty() ? "" : ", ") + std::string(r.name);
  return s;
}

// "a: help of a; b: help of b": the rows' names and help texts, for --help.
template <class Row>
std::string row_help(const std::vector<Row>& table) {
  std::string s;
  for (const Row& r : table) s += (s.empty() ? "" : "; ") + std::string(r.name) + ": " + r.help;
  return s;
}

}  // namespace sbv
