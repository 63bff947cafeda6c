#include "override_document.hpp"

#include <fmt/format.h>

#include <sstream>

#include "emff/io/scenario_error.hpp"
#include "toml_reader.hpp"

namespace emff::io::detail {
namespace {

/// VALUE as one TOML value: `v = VALUE` must parse to a document with the single key v. Anything else (a bare word,
/// text with a newline that would smuggle in other keys) is taken as a string, and the reader then checks its type.
toml::table parse_value(const Override& o) {
  const bool one_line = o.value.find_first_of("\r\n") == std::string::npos;
  if (one_line) {
    try {
      toml::table snippet = toml::parse("v = " + o.value, o.origin);
      if (snippet.size() == 1 && snippet.contains("v")) return snippet;
    } catch (const toml::parse_error&) {
      // not TOML: a string (below)
    }
  }
  toml::table snippet;
  snippet.insert("v", o.value);
  return snippet;
}

const char* kind(const toml::node& n) {
  if (n.is_table()) return "a table";
  if (n.is_array()) return "an array";
  return "a value";
}

/// The element of an array of tables named `name`: the one whose `name` key is it, or (for an element without one)
/// "sc<k>" with k counted from 1, as the formation reader names its craft. Its index, or -1.
long element_named(const toml::array& array, const std::string& name) {
  for (std::size_t k = 0; k < array.size(); ++k) {
    const toml::table* element = array.get(k)->as_table();
    const toml::node* own = element->get("name");
    const std::string element_name =
        own != nullptr && own->is_string() ? own->as_string()->get() : fmt::format("sc{}", k + 1);
    if (element_name == name) return static_cast<long>(k);
  }
  return -1;
}

std::string element_names(const toml::array& array) {
  std::string names;
  for (std::size_t k = 0; k < array.size(); ++k) {
    const toml::node* own = array.get(k)->as_table()->get("name");
    names += (names.empty() ? "" : ", ") +
             (own != nullptr && own->is_string() ? own->as_string()->get() : fmt::format("sc{}", k + 1));
  }
  return names;
}

}  // namespace

void apply_overrides(toml::table& document, std::span<const Override> overrides, OverrideOrigins& origins) {
  for (const Override& o : overrides) {
    const OverridePath path = parse_override_path(o.key, o.origin);
    toml::table* table = &document;
    std::string walked;
    // The key as the readers name it: an array of tables' element by its 1-based index ("spacecraft[2].mass_kg"),
    // where the override names it by its name ("spacecraft.beta.mass_kg").
    std::string reader_key;
    for (std::size_t i = 0; i + 1 < path.components.size(); ++i) {
      const std::string& part = path.components[i];
      walked += (walked.empty() ? "" : ".") + part;
      reader_key += (reader_key.empty() ? "" : ".") + part;
      toml::node* next = table->get(part);
      if (next == nullptr) {
        table->insert(part, toml::table{});
        next = table->get(part);
      }
      if (next->is_array() && next->as_array()->is_array_of_tables() && i + 2 < path.components.size()) {
        toml::array& elements = *next->as_array();
        const std::string& element = path.components[i + 1];
        const long k = element_named(elements, element);
        if (k < 0) {
          throw ScenarioError(o.origin, 0, o.key, fmt::format("{} has no element named \"{}\"", walked, element),
                              fmt::format("one of its names: {}", element_names(elements)));
        }
        walked += "." + element;
        reader_key += fmt::format("[{}]", k + 1);
        table = elements.get(static_cast<std::size_t>(k))->as_table();
        ++i;
        continue;
      }
      if (!next->is_table()) {
        throw ScenarioError(o.origin, 0, o.key, fmt::format("{} is {}, not a table", walked, kind(*next)),
                            "a path through tables");
      }
      table = next->as_table();
    }
    const std::string& last = path.components.back();
    toml::table snippet = parse_value(o);
    toml::node& value = *snippet.get("v");
    const std::string indexed_key =
        reader_key + (reader_key.empty() ? "" : ".") + last + (path.index >= 0 ? fmt::format("[{}]", path.index) : "");
    if (path.index < 0) {
      value.visit([&](auto& concrete) { table->insert_or_assign(last, concrete); });
      origins[o.key] = o.origin;
      origins[indexed_key] = o.origin;
      continue;
    }
    toml::node* target = table->get(last);
    const std::string array_key = o.key.substr(0, o.key.rfind('['));
    if (target == nullptr || !target->is_array()) {
      throw ScenarioError(o.origin, 0, o.key,
                          target == nullptr ? fmt::format("{} is not in the scenario, so it has no entries to set "
                                                          "(give the whole array: {}=[...])",
                                                          array_key, array_key)
                                            : fmt::format("{} is {}, not an array", array_key, kind(*target)),
                          "an index into an array the scenario gives");
    }
    toml::array& array = *target->as_array();
    if (array.empty()) {
      throw ScenarioError(o.origin, 0, o.key, fmt::format("{} is empty: it has no entry {}", array_key, path.index),
                          "an index into a non-empty array");
    }
    if (static_cast<std::size_t>(path.index) >= array.size()) {
      throw ScenarioError(o.origin, 0, o.key, fmt::format("index {} is out of range", path.index),
                          fmt::format("0 to {} ({} has {} entries)", array.size() - 1, array_key, array.size()));
    }
    value.visit([&](auto& concrete) { array.replace(array.cbegin() + path.index, concrete); });
    origins[o.key] = o.origin;
    origins[indexed_key] = o.origin;
  }
}

std::optional<double> number_at(const toml::table& document, const std::string& key) {
  OverridePath path;
  try {
    path = parse_override_path(key, "(lookup)");
  } catch (const ScenarioError&) {
    return std::nullopt;
  }
  const toml::table* table = &document;
  for (std::size_t i = 0; i + 1 < path.components.size(); ++i) {
    const toml::node* next = table->get(path.components[i]);
    if (next != nullptr && next->is_array() && next->as_array()->is_array_of_tables() &&
        i + 2 < path.components.size()) {
      const long k = element_named(*next->as_array(), path.components[i + 1]);
      if (k < 0) return std::nullopt;
      table = next->as_array()->get(static_cast<std::size_t>(k))->as_table();
      ++i;
      continue;
    }
    if (next == nullptr || !next->is_table()) return std::nullopt;
    table = next->as_table();
  }
  const toml::node* n = table->get(path.components.back());
  if (n != nullptr && path.index >= 0) {
    const toml::array* array = n->as_array();
    n = array != nullptr && static_cast<std::size_t>(path.index) < array->size()
            ? array->get(static_cast<std::size_t>(path.index))
            : nullptr;
  }
  if (n == nullptr) return std::nullopt;
  if (n->is_floating_point()) return n->as_floating_point()->get();
  if (n->is_integer()) return static_cast<double>(n->as_integer()->get());
  return std::nullopt;
}

std::string effective_text(const toml::table& document, std::span<const Override> overrides) {
  std::ostringstream out;
  out << "# The scenario as run: the file with these overrides applied (emff, docs/ensembles.md)\n";
  for (const Override& o : overrides) {
    std::string value = o.value;  // one comment line, whatever the value holds
    for (char& c : value) {
      if (c == '\n' || c == '\r') c = ' ';
    }
    out << "#   " << o.key << " = " << value << "\n";
  }
  out << document << "\n";
  return out.str();
}

OpenedDocument open_document(std::string_view text, const std::string& source, std::span<const Override> overrides,
                             ScenarioCommon& common) {
  OpenedDocument opened;
  try {
    opened.document = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw syntax_error(e, source);
  }
  apply_overrides(opened.document, overrides, opened.origins);
  common.source = source;
  common.file_text = std::string(text);
  common.overrides.assign(overrides.begin(), overrides.end());
  common.text = overrides.empty() ? common.file_text : effective_text(opened.document, overrides);
  return opened;
}

}  // namespace emff::io::detail
