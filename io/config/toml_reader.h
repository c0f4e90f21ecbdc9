#pragma once
// TomlReader: the checked accessors every motionmill TOML file (job, rig, skeleton) goes
// through, so that all of them report errors the same way (DESIGN §8, STYLE §6):
//   run.toml:14:18: error: solver.max_iterations: expected integer, got string "ten"
//   run.toml:20:1: error: unknown key "solver.lamda" (did you mean "solver.lambda"?)
// Every Status is ErrorCode::kConfig with context.file = the file, context.line/column =
// where toml++ saw the offending value (or key), context.dataset = the full key path.
//
// A TableView wraps one toml::table plus its key path ("solver", "constraint[2]" is
// written "constraint" in messages because users never see the index). Getters leave
// `out` untouched when the key is absent, so callers pre-fill it with the default.
// Integers are accepted where floats are expected; floats must be finite.

#include <array>
#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

#include "engine/core/result.h"

#include "engine/rig/mapping.h"

namespace motionmill::io {

// Parses TOML text; a syntax error becomes a kConfig Status at toml++'s line and column.
Result<toml::table> parse_toml(std::string_view text, const std::string& path_for_messages);

// Edit distance for "did you mean": the engine's (engine/rig/mapping.h).
using motionmill::edit_distance;
// The candidate closest to `word` when it is close enough to be a likely typo, else "".
std::string closest_match(std::string_view word, const std::vector<std::string>& candidates);

// Describes a node for messages: `string "ten"`, `integer 10`, `float 2.5`, `boolean true`,
// `array`, `table`, `date`, ...
std::string describe_node(const toml::node& node);

class TableView {
 public:
  TableView(const toml::table& table, std::string key_path, const std::string& file)
      : table_(&table), key_path_(std::move(key_path)), file_(&file) {}

  const toml::table& table() const { return *table_; }
  const std::string& key_path() const { return key_path_; }
  const std::string& file() const { return *file_; }
  // "solver.lambda" (or "lambda" at the top level).
  std::string full_key(std::string_view key) const;

  // The first key (in file order) not in `known`, reported with a suggestion.
  Status check_keys(std::initializer_list<std::string_view> known) const;

  bool has(std::string_view key) const { return table_->get(key) != nullptr; }
  const toml::node* get(std::string_view key) const { return table_->get(key); }

  // A Status at the node's position: "<full key>: <what>".
  Status error_at(const toml::node& node, std::string_view key, const std::string& what) const;
  // "<full key>: expected <expected>, got <describe_node>".
  Status type_error(const toml::node& node, std::string_view key, std::string_view expected) const;
  // A Status at the table itself (its header line).
  Status error_here(const std::string& what) const;
  int line_of(std::string_view key) const;

  Status get_string(std::string_view key, std::string& out) const;
  // One of `allowed`; the message lists them: expected "a" or "b", got "c".
  Status get_enum(std::string_view key, std::initializer_list<std::string_view> allowed,
                  std::string& out) const;
  Status get_bool(std::string_view key, bool& out) const;
  Status get_int(std::string_view key, long long min, long long max, long long& out) const;
  Status get_int(std::string_view key, int min, int max, int& out) const;
  // `min_exclusive`: the value must be > min (else >= min).
  Status get_double(std::string_view key, double min, bool min_exclusive, double& out) const;
  Status get_vec3(std::string_view key, std::array<double, 3>& out) const;
  // An array of strings (a lone string is taken as a one-element array when
  // `allow_single` is set). `out_lines` (optional) receives each element's line.
  Status get_string_array(std::string_view key, bool allow_single, std::vector<std::string>& out,
                          std::vector<int>* out_lines = nullptr) const;
  // A sub-table (absent: nullptr and ok; present but not a table: error).
  Status get_table(std::string_view key, const toml::table*& out) const;

 private:
  const toml::table* table_;
  std::string key_path_;
  const std::string* file_;
};

// Number from an integer or float node (finite); false when the node is neither.
bool node_number(const toml::node& node, double& out);
// Formats a double so that it parses back to the same bits (shortest round-trip).
std::string format_double(double value);

}  // namespace motionmill::io
