#include "toml_reader.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>

namespace emff::io::detail {

NumberRule positive() {
  return {"finite and > 0", [](double v) { return std::isfinite(v) && v > 0.0; }};
}
NumberRule nonzero() {
  return {"finite and != 0", [](double v) { return std::isfinite(v) && v != 0.0; }};
}
NumberRule at_least(double minimum) {
  return {fmt::format("finite and >= {}", minimum), [minimum](double v) { return std::isfinite(v) && v >= minimum; }};
}
NumberRule in_range(double minimum, double maximum) {
  return {fmt::format("in [{}, {}]", minimum, maximum),
          [minimum, maximum](double v) { return std::isfinite(v) && v >= minimum && v <= maximum; }};
}

NumberRule whole_number(double minimum, double maximum) {
  return {fmt::format("a whole number in [{:g}, {:g}]", minimum, maximum),
          [=](double v) { return std::isfinite(v) && v == std::floor(v) && v >= minimum && v <= maximum; }};
}

bool is_valid_name(const std::string& s) {
  if (s.empty() || s.size() > 32) return false;
  for (char c : s) {
    const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

ScenarioError syntax_error(const toml::parse_error& error, const std::string& source) {
  std::string description(error.description());
  if (description.size() > 200) description = description.substr(0, 200) + "…";
  return ScenarioError(source, static_cast<int>(error.source().begin.line), "(syntax)", description,
                       "valid TOML (https://toml.io)");
}

std::string read_scenario_file(const std::filesystem::path& path) {
  const std::string source = path.string();
  const std::string allowed = fmt::format("a readable regular TOML file of at most {} bytes", kMaxScenarioBytes);
  if (source.empty()) throw ScenarioError("''", 0, "(file)", "an empty path names no file", allowed);
  // Open first, then ask the open file what it is: no window between the check and the read.
  const int fd = ::open(source.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) throw ScenarioError(source, 0, "(file)", fmt::format("cannot open: {}", std::strerror(errno)), allowed);
  struct FileCloser {
    int fd;
    ~FileCloser() { ::close(fd); }
  } closer{fd};
  struct stat info {};
  if (::fstat(fd, &info) != 0) {
    throw ScenarioError(source, 0, "(file)", fmt::format("cannot stat: {}", std::strerror(errno)), allowed);
  }
  if (!S_ISREG(info.st_mode)) {
    const char* kind = S_ISDIR(info.st_mode)                            ? "a directory"
                       : S_ISCHR(info.st_mode) || S_ISBLK(info.st_mode) ? "a device"
                       : S_ISFIFO(info.st_mode)                         ? "a FIFO"
                                                                        : "not a regular file";
    throw ScenarioError(source, 0, "(file)", fmt::format("is {}", kind), allowed);
  }
  if (info.st_size > kMaxScenarioBytes) {
    throw ScenarioError(source, 0, "(file)", fmt::format("is {} bytes long", info.st_size), allowed);
  }
  std::string text(static_cast<std::size_t>(info.st_size), '\0');
  std::size_t got = 0;
  while (got < text.size()) {
    const ssize_t n = ::read(fd, text.data() + got, text.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw ScenarioError(source, 0, "(file)", fmt::format("cannot read: {}", std::strerror(errno)), allowed);
    if (n == 0) break;  // shrank while being read: take what is there
    got += static_cast<std::size_t>(n);
  }
  text.resize(got);
  return text;
}

namespace {
int line_of(const toml::node& n) { return static_cast<int>(n.source().begin.line); }

std::string type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a number";
    case toml::node_type::boolean:
      return "a boolean";
    default:
      return "a date/time";
  }
}
}  // namespace

TableReader::TableReader(const toml::table& table, std::string prefix, std::string source,
                         const OverrideOrigins* origins)
    : table_(table), prefix_(std::move(prefix)), source_(std::move(source)), origins_(origins) {}

std::string TableReader::dotted(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }

ScenarioError TableReader::error(const std::string& key, const std::string& problem, const std::string& allowed) const {
  if (const std::string* origin = origin_of(dotted(key)))
    return ScenarioError(*origin, 0, dotted(key), problem, allowed);
  const toml::node* n = table_.get(key);
  const int line = n ? line_of(*n) : line_of(table_);
  return ScenarioError(source_, line, dotted(key), problem, allowed);
}

const std::string* TableReader::origin_of(const std::string& dotted_key) const {
  if (origins_ == nullptr) return nullptr;
  // The key itself, a key below it (a table an override created, an entry of an array), or a key above it (an
  // override that replaced a whole table, --set array={}, and so removed what is now missing).
  auto encloses = [](const std::string& outer, const std::string& inner) {
    return inner.size() > outer.size() && inner.compare(0, outer.size(), outer) == 0 &&
           (inner[outer.size()] == '.' || inner[outer.size()] == '[');
  };
  for (const auto& [key, origin] : *origins_) {
    if (key == dotted_key || encloses(dotted_key, key) || encloses(key, dotted_key)) return &origin;
  }
  return nullptr;
}

ScenarioError TableReader::element_error(const std::string& key, const std::string& element, const std::string& problem,
                                         const std::string& allowed) const {
  if (origins_ != nullptr) {
    const std::string parent = prefix_.empty() ? element : prefix_ + "." + element;
    if (const auto o = origins_->find(parent); o != origins_->end()) {
      return ScenarioError(o->second, 0, dotted(key), problem, allowed);
    }
  }
  const toml::node* n = table_.get(key);  // another entry: the file's line, even if an override set a neighbour
  return ScenarioError(source_, n ? line_of(*n) : line_of(table_), dotted(key), problem, allowed);
}

bool TableReader::has(const std::string& key) const { return table_.contains(key); }

bool TableReader::is_array(const std::string& key) const {
  const toml::node* n = table_.get(key);
  return n != nullptr && n->is_array();
}

const toml::node* TableReader::node(const std::string& key) {
  read_.insert(key);
  return table_.get(key);
}

double TableReader::checked_number(const toml::node& n, const std::string& key, const NumberRule& rule) const {
  std::optional<double> value;
  if (n.is_floating_point()) value = n.as_floating_point()->get();
  if (n.is_integer()) value = static_cast<double>(n.as_integer()->get());
  if (!value) throw error(key, fmt::format("expected a number, got {}", type_name(n)), rule.allowed);
  if (!rule.accepts(*value)) throw error(key, fmt::format("value {} is out of range", *value), rule.allowed);
  return *value;
}

double TableReader::number(const std::string& key, const NumberRule& rule) {
  const toml::node* n = node(key);
  if (!n) throw error(key, "required key is missing", rule.allowed);
  return checked_number(*n, key, rule);
}

std::optional<double> TableReader::optional_number(const std::string& key, const NumberRule& rule) {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  return checked_number(*n, key, rule);
}

bool TableReader::boolean(const std::string& key, bool default_value) {
  const toml::node* n = node(key);
  if (!n) return default_value;
  if (!n->is_boolean()) throw error(key, fmt::format("expected a boolean, got {}", type_name(*n)), "true or false");
  return n->as_boolean()->get();
}

std::string TableReader::string(const std::string& key, const std::set<std::string>& allowed,
                                const std::string& default_value) {
  const toml::node* n = node(key);
  std::string choices;
  for (const auto& a : allowed) choices += (choices.empty() ? "" : ", ") + ("\"" + a + "\"");
  if (!n) return default_value;
  if (!n->is_string()) throw error(key, fmt::format("expected a string, got {}", type_name(*n)), "one of " + choices);
  const std::string value = n->as_string()->get();
  if (!allowed.count(value)) throw error(key, fmt::format("unknown value \"{}\"", value), "one of " + choices);
  return value;
}

std::set<std::string> TableReader::string_set(const std::string& key, const std::set<std::string>& allowed) {
  const toml::node* n = node(key);
  std::string choices;
  for (const auto& a : allowed) choices += (choices.empty() ? "" : ", ") + ("\"" + a + "\"");
  const std::string expected = "an array of distinct strings, each one of " + choices;
  std::set<std::string> out;
  if (!n) return out;
  const toml::array* array = n->as_array();
  if (!array) throw error(key, fmt::format("expected an array, got {}", type_name(*n)), expected);
  for (std::size_t i = 0; i < array->size(); ++i) {
    const toml::node& element = *array->get(i);
    const std::string label = fmt::format("{}[{}]", key, i);
    if (!element.is_string()) {
      throw element_error(key, label, fmt::format("expected a string, got {}", type_name(element)), expected);
    }
    const std::string value = element.as_string()->get();
    if (!allowed.count(value)) throw element_error(key, label, fmt::format("unknown value \"{}\"", value), expected);
    if (!out.insert(value).second)
      throw element_error(key, label, fmt::format("\"{}\" is given twice", value), expected);
  }
  return out;
}

namespace {
/// Reads an array node of `size` numbers; `label` names it in messages (e.g. "Q[3]").
std::vector<double> number_array(const TableReader& reader, const toml::node& n, const std::string& key,
                                 const std::string& label, std::size_t size, const NumberRule& rule,
                                 const std::string& allowed) {
  const toml::array* array = n.as_array();
  if (!array) throw reader.error(key, fmt::format("{}: expected an array, got {}", label, type_name(n)), allowed);
  if (array->size() != size) {
    throw reader.error(key, fmt::format("{}: expected {} entries, got {}", label, size, array->size()), allowed);
  }
  std::vector<double> out(size);
  for (std::size_t i = 0; i < size; ++i) {
    const toml::node& element = *array->get(i);
    std::optional<double> value;
    if (element.is_floating_point()) value = element.as_floating_point()->get();
    if (element.is_integer()) value = static_cast<double>(element.as_integer()->get());
    const std::string element_key = fmt::format("{}[{}]", label, i);
    if (!value) {
      throw reader.element_error(
          key, element_key, fmt::format("{}: expected a number, got {}", element_key, type_name(element)), allowed);
    }
    if (!rule.accepts(*value)) {
      throw reader.element_error(key, element_key, fmt::format("{} = {} is out of range", element_key, *value),
                                 allowed);
    }
    out[i] = *value;
  }
  return out;
}
}  // namespace

std::array<double, 3> TableReader::triple(const std::string& key, const NumberRule& rule) {
  const auto v = numbers(key, 3, rule);
  return {v[0], v[1], v[2]};
}

std::vector<double> TableReader::numbers(const std::string& key, std::size_t size, const NumberRule& rule) {
  const toml::node* n = node(key);
  const std::string allowed = fmt::format("an array of {} numbers, each {}", size, rule.allowed);
  if (!n) throw error(key, "required key is missing", allowed);
  return number_array(*this, *n, key, key, size, rule, allowed);
}

std::vector<double> TableReader::number_list(const std::string& key, std::size_t min_size, std::size_t max_size,
                                             const NumberRule& rule) {
  const toml::node* n = node(key);
  const std::string allowed = fmt::format("an array of {} to {} numbers, each {}", min_size, max_size, rule.allowed);
  if (!n) throw error(key, "required key is missing", allowed);
  const toml::array* array = n->as_array();
  if (!array) throw error(key, fmt::format("expected an array, got {}", type_name(*n)), allowed);
  if (array->size() < min_size || array->size() > max_size) {
    throw error(key, fmt::format("expected {} to {} entries, got {}", min_size, max_size, array->size()), allowed);
  }
  return number_array(*this, *n, key, key, array->size(), rule, allowed);
}

std::vector<std::vector<double>> TableReader::matrix(const std::string& key, std::size_t rows, std::size_t cols,
                                                     const NumberRule& rule) {
  const toml::node* n = node(key);
  const std::string allowed = fmt::format("an array of {} rows of {} numbers, each {}", rows, cols, rule.allowed);
  if (!n) throw error(key, "required key is missing", allowed);
  const toml::array* array = n->as_array();
  if (!array) throw error(key, fmt::format("expected an array, got {}", type_name(*n)), allowed);
  if (array->size() != rows) throw error(key, fmt::format("expected {} rows, got {}", rows, array->size()), allowed);
  std::vector<std::vector<double>> out;
  for (std::size_t i = 0; i < rows; ++i) {
    out.push_back(number_array(*this, *array->get(i), key, fmt::format("{}[{}]", key, i), cols, rule, allowed));
  }
  return out;
}

std::vector<std::string> TableReader::all_keys() {
  std::vector<std::string> keys;
  for (const auto& [key, value] : table_) {
    keys.emplace_back(key.str());
    read_.insert(std::string(key.str()));
  }
  return keys;
}

std::optional<TableReader> TableReader::table(const std::string& key) {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  if (!n->is_table()) throw error(key, fmt::format("expected a table, got {}", type_name(*n)), "a [table]");
  return TableReader(*n->as_table(), dotted(key), source_, origins_);
}

void TableReader::reject_unknown_keys() const {
  for (const auto& [key, value] : table_) {
    const std::string name(key.str());
    if (!read_.count(name)) {
      std::string known;
      for (const auto& k : read_) known += (known.empty() ? "" : ", ") + k;
      const std::string allowed = known.empty() ? "no keys here" : "one of: " + known;
      if (const std::string* origin = origin_of(dotted(name)))
        throw ScenarioError(*origin, 0, dotted(name), "unknown key", allowed);
      throw ScenarioError(source_, line_of(value), dotted(name), "unknown key", allowed);
    }
  }
}

void read_cost_levels(TableReader& t, std::map<std::string, double>& cost_levels) {
  auto levels = t.table("cost_levels");
  if (!levels) return;
  constexpr const char* kCostLevelNameRule =
      "1 to 32 characters from A-Z a-z 0-9 _ -, starting with a letter (they name CSV cells and files)";
  cost_levels.clear();
  const std::vector<std::string> keys = levels->all_keys();
  if (keys.size() > kMaxCostLevels) {
    throw t.error(
        "cost_levels", fmt::format("{} cost levels", keys.size()),
        fmt::format("at most {} (each is a design, its runs and a boundary scan in emff reproduce)", kMaxCostLevels));
  }
  for (const auto& name : keys) {
    // A level's name is also a CSV cell and part of file names: it starts with a letter, so that no reader takes
    // "1" or "nan" for a number.
    const bool starts_with_letter = !name.empty() && std::isalpha(static_cast<unsigned char>(name.front()));
    if (!is_valid_name(name) || !starts_with_letter) {
      throw levels->error(name, fmt::format("\"{}\" is not a valid cost level name", name), kCostLevelNameRule);
    }
    cost_levels[name] = levels->optional_number(name, in_range(1e-10, 1e10)).value();
  }
  if (cost_levels.empty()) throw t.error("cost_levels", "no cost level defined", "name = factor on R, factor > 0");
}

}  // namespace emff::io::detail
