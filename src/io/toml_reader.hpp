#pragma once
// Strict reading of one TOML table: every key read is recorded, every value checked against a stated rule, and
// whatever was not read is an unknown key. Errors carry file, line, dotted key and the allowed range.
#include <toml++/toml.h>

#include <array>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "emff/io/scenario_error.hpp"
#include "override_document.hpp"

namespace emff::io::detail {

/// A validity rule for a number: a predicate and the text shown to the user ("finite and > 0").
struct NumberRule {
  std::string allowed;
  std::function<bool(double)> accepts;
};
NumberRule positive();
NumberRule nonzero();
NumberRule at_least(double minimum);
NumberRule in_range(double minimum, double maximum);
NumberRule whole_number(double minimum, double maximum);

/// Names from a scenario (cost levels, formations, spacecraft) become parts of file names and CSV headers: 1 to 32
/// characters from A-Z a-z 0-9 _ -, nothing else (no '/', '.', ',', newline, space).
bool is_valid_name(const std::string& name);
inline constexpr const char* kNameRule = "1 to 32 characters from A-Z a-z 0-9 _ - (they name CSV columns and files)";

/// A TOML syntax error as a ScenarioError at its line; the parser's description is cut to 200 characters, so that a
/// hostile file is never echoed back whole.
ScenarioError syntax_error(const toml::parse_error& error, const std::string& source);

/// The largest scenario file read (the paper's is 3 kB; a scenario is hand-written text).
inline constexpr long kMaxScenarioBytes = 1 << 20;

/// A scenario file's text: refused (ScenarioError naming the path) unless it is a regular file of at most
/// kMaxScenarioBytes (a directory, a device such as /dev/zero, a FIFO, a larger file: refused before reading).
std::string read_scenario_file(const std::filesystem::path& path);

class TableReader {
 public:
  /// `origins`: keys set by overrides, whose errors name the override rather than a file line (may be null; it must
  /// outlive the reader and its sub-readers).
  TableReader(const toml::table& table, std::string prefix, std::string source,
              const OverrideOrigins* origins = nullptr);

  [[nodiscard]] bool has(const std::string& key) const;
  /// Whether the key is present and an array.
  [[nodiscard]] bool is_array(const std::string& key) const;
  /// Required number (integers are accepted as numbers).
  double number(const std::string& key, const NumberRule& rule);
  std::optional<double> optional_number(const std::string& key, const NumberRule& rule);
  bool boolean(const std::string& key, bool default_value);
  std::string string(const std::string& key, const std::set<std::string>& allowed, const std::string& default_value);
  /// An array of distinct strings, each one of `allowed`; empty when absent.
  std::set<std::string> string_set(const std::string& key, const std::set<std::string>& allowed);
  std::array<double, 3> triple(const std::string& key, const NumberRule& rule);
  /// An array of exactly `size` numbers, each obeying `rule`.
  std::vector<double> numbers(const std::string& key, std::size_t size, const NumberRule& rule);
  /// An array of between min_size and max_size numbers, each obeying `rule`.
  std::vector<double> number_list(const std::string& key, std::size_t min_size, std::size_t max_size,
                                  const NumberRule& rule);
  /// An array of `rows` arrays of `cols` numbers, each obeying `rule`.
  std::vector<std::vector<double>> matrix(const std::string& key, std::size_t rows, std::size_t cols,
                                          const NumberRule& rule);
  /// Every key of this table (all marked as read; the caller validates each).
  std::vector<std::string> all_keys();
  /// A sub-table; nullopt when absent. A present key of another type is an error.
  std::optional<TableReader> table(const std::string& key);
  /// Throws ScenarioError naming the first key that was never read.
  void reject_unknown_keys() const;

  /// A ScenarioError located at `key` (its line if present, else the table's).
  [[nodiscard]] ScenarioError error(const std::string& key, const std::string& problem,
                                    const std::string& allowed) const;
  [[nodiscard]] std::string dotted(const std::string& key) const;
  /// The same for entry `index` of the array at `key`: an overridden entry is named by its override.
  [[nodiscard]] ScenarioError element_error(const std::string& key, const std::string& element,
                                            const std::string& problem, const std::string& allowed) const;

 private:
  const toml::node* node(const std::string& key);
  /// The origin of an override that set `dotted_key` or something below it; null if none did.
  [[nodiscard]] const std::string* origin_of(const std::string& dotted_key) const;
  double checked_number(const toml::node& n, const std::string& key, const NumberRule& rule) const;

  const toml::table& table_;
  std::string prefix_;
  std::string source_;
  std::set<std::string> read_;
  const OverrideOrigins* origins_ = nullptr;
};

/// A [*.cost_levels] table: name = factor on the input weights (> 0), at most kMaxCostLevels, names starting with a
/// letter. Replaces `levels` when the table is present; refuses an empty one.
inline constexpr std::size_t kMaxCostLevels = 16;  // emff reproduce runs levels × offsets × 2 starts
void read_cost_levels(TableReader& parent, std::map<std::string, double>& levels);

}  // namespace emff::io::detail
