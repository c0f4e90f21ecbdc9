#include "io/config/toml_reader.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>

namespace motionmill::io {

namespace {

ErrorContext context_at(const std::string& file, const toml::source_region& where,
                        const std::string& key_path) {
  ErrorContext ctx;
  ctx.file = file;
  ctx.line = static_cast<int>(where.begin.line);
  ctx.column = static_cast<int>(where.begin.column);
  ctx.dataset = key_path;
  return ctx;
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return out;
}

// Short quoted excerpt: a value pasted into a message must not flood the terminal.
std::string quoted(std::string_view s) {
  constexpr size_t kMax = 60;
  std::string out = "\"";
  out.append(s.substr(0, kMax));
  if (s.size() > kMax) out += "...";
  out += "\"";
  return out;
}

std::string or_list(std::initializer_list<std::string_view> allowed) {
  std::string out;
  size_t i = 0;
  for (std::string_view a : allowed) {
    if (i > 0) out += (i + 1 == allowed.size()) ? " or " : ", ";
    out += "\"" + std::string(a) + "\"";
    ++i;
  }
  return out;
}

}  // namespace

Result<toml::table> parse_toml(std::string_view text, const std::string& path_for_messages) {
  try {
    return toml::parse(text, std::string_view(path_for_messages));
  } catch (const toml::parse_error& e) {
    ErrorContext ctx;
    ctx.file = path_for_messages;
    ctx.line = static_cast<int>(e.source().begin.line);
    ctx.column = static_cast<int>(e.source().begin.column);
    return Status(ErrorCode::kConfig, "TOML syntax: " + std::string(e.description()), std::move(ctx));
  } catch (const std::exception& e) {
    ErrorContext ctx;
    ctx.file = path_for_messages;
    return Status(ErrorCode::kConfig, std::string("TOML: ") + e.what(), std::move(ctx));
  }
}

std::string closest_match(std::string_view word, const std::vector<std::string>& candidates) {
  const std::string w = lower(word);
  // Allow roughly one typo per three characters, at most three.
  const int limit = w.size() <= 4 ? 1 : (w.size() <= 8 ? 2 : 3);
  std::string best;
  int best_d = limit + 1;
  for (const std::string& c : candidates) {
    const int d = edit_distance(w, lower(c));
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  return best;
}

std::string describe_node(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::string: return "string " + quoted(node.as_string()->get());
    case toml::node_type::integer: return "integer " + std::to_string(node.as_integer()->get());
    case toml::node_type::floating_point: return "float " + format_double(node.as_floating_point()->get());
    case toml::node_type::boolean: return std::string("boolean ") + (node.as_boolean()->get() ? "true" : "false");
    case toml::node_type::array: return "array";
    case toml::node_type::table: return "table";
    case toml::node_type::date: return "date";
    case toml::node_type::time: return "time";
    case toml::node_type::date_time: return "date-time";
    case toml::node_type::none: break;
  }
  return "nothing";
}

bool node_number(const toml::node& node, double& out) {
  if (const auto* i = node.as_integer()) {
    out = static_cast<double>(i->get());
    return true;
  }
  if (const auto* f = node.as_floating_point()) {
    if (!std::isfinite(f->get())) return false;
    out = f->get();
    return true;
  }
  return false;
}

std::string format_double(double value) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, value);
  std::string s(buf, r.ptr);
  // Keep it a TOML float (to_chars writes "1" for 1.0).
  if (std::isfinite(value) && s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

std::string TableView::full_key(std::string_view key) const {
  return key_path_.empty() ? std::string(key) : key_path_ + "." + std::string(key);
}

Status TableView::check_keys(std::initializer_list<std::string_view> known) const {
  const toml::key* first_unknown = nullptr;
  for (auto&& [k, v] : *table_) {
    (void)v;
    const bool ok = std::find(known.begin(), known.end(), k.str()) != known.end();
    if (ok) continue;
    if (!first_unknown || k.source().begin < first_unknown->source().begin) first_unknown = &k;
  }
  if (!first_unknown) return {};
  std::vector<std::string> candidates(known.begin(), known.end());
  const std::string suggestion = closest_match(first_unknown->str(), candidates);
  std::string msg = "unknown key \"" + full_key(first_unknown->str()) + "\"";
  if (!suggestion.empty()) msg += " (did you mean \"" + full_key(suggestion) + "\"?)";
  else {
    msg += " (known keys: ";
    size_t i = 0;
    for (std::string_view k : known) msg += (i++ ? ", " : "") + std::string(k);
    msg += ")";
  }
  return Status(ErrorCode::kConfig, std::move(msg),
                context_at(*file_, first_unknown->source(), full_key(first_unknown->str())));
}

Status TableView::error_at(const toml::node& node, std::string_view key, const std::string& what) const {
  return Status(ErrorCode::kConfig, full_key(key) + ": " + what, context_at(*file_, node.source(), full_key(key)));
}

Status TableView::type_error(const toml::node& node, std::string_view key, std::string_view expected) const {
  return error_at(node, key, "expected " + std::string(expected) + ", got " + describe_node(node));
}

Status TableView::error_here(const std::string& what) const {
  ErrorContext ctx = context_at(*file_, table_->source(), key_path_);
  if (ctx.line == 0) ctx.column = 0;
  return Status(ErrorCode::kConfig, key_path_.empty() ? what : key_path_ + ": " + what, std::move(ctx));
}

int TableView::line_of(std::string_view key) const {
  const toml::node* n = get(key);
  return n ? static_cast<int>(n->source().begin.line) : static_cast<int>(table_->source().begin.line);
}

Status TableView::get_string(std::string_view key, std::string& out) const {
  const toml::node* n = get(key);
  if (!n) return {};
  const auto* s = n->as_string();
  if (!s) return type_error(*n, key, "string");
  out = s->get();
  return {};
}

Status TableView::get_enum(std::string_view key, std::initializer_list<std::string_view> allowed,
                           std::string& out) const {
  const toml::node* n = get(key);
  if (!n) return {};
  const auto* s = n->as_string();
  if (!s) return type_error(*n, key, or_list(allowed));
  if (std::find(allowed.begin(), allowed.end(), std::string_view(s->get())) == allowed.end())
    return error_at(*n, key, "expected " + or_list(allowed) + ", got " + quoted(s->get()));
  out = s->get();
  return {};
}

Status TableView::get_bool(std::string_view key, bool& out) const {
  const toml::node* n = get(key);
  if (!n) return {};
  const auto* b = n->as_boolean();
  if (!b) return type_error(*n, key, "boolean");
  out = b->get();
  return {};
}

Status TableView::get_int(std::string_view key, long long min, long long max, long long& out) const {
  const toml::node* n = get(key);
  if (!n) return {};
  const auto* i = n->as_integer();
  if (!i) return type_error(*n, key, "integer");
  const long long v = i->get();
  if (v < min || v > max) {
    std::string range;
    if (max == std::numeric_limits<long long>::max()) range = ">= " + std::to_string(min);
    else range = "in " + std::to_string(min) + ".." + std::to_string(max);
    return error_at(*n, key, "expected an integer " + range + ", got " + std::to_string(v));
  }
  out = v;
  return {};
}

Status TableView::get_int(std::string_view key, int min, int max, int& out) const {
  long long v = out;
  const long long hi = max == std::numeric_limits<int>::max() ? std::numeric_limits<long long>::max() : max;
  MOTIONMILL_RETURN_IF_ERROR(get_int(key, static_cast<long long>(min), hi, v));
  if (v > std::numeric_limits<int>::max())
    return error_at(*get(key), key, "expected an integer <= " + std::to_string(std::numeric_limits<int>::max()) +
                                        ", got " + std::to_string(v));
  out = static_cast<int>(v);
  return {};
}

Status TableView::get_double(std::string_view key, double min, bool min_exclusive, double& out) const {
  const toml::node* n = get(key);
  if (!n) return {};
  double v = 0;
  if (!node_number(*n, v)) return type_error(*n, key, "a finite number");
  if (min_exclusive ? !(v > min) : !(v >= min))
    return error_at(*n, key, std::string("expected a number ") + (min_exclusive ? "> " : ">= ") + format_double(min) +
                                 ", got " + format_double(v));
  out = v;
  return {};
}

Status TableView::get_vec3(std::string_view key, std::array<double, 3>& out) const {
  const toml::node* n = get(key);
  if (!n) return {};
  const auto* a = n->as_array();
  if (!a || a->size() != 3) return type_error(*n, key, "an array of 3 numbers [x, y, z]");
  std::array<double, 3> v{};
  for (size_t i = 0; i < 3; ++i)
    if (!node_number(*a->get(i), v[i]))
      return error_at(*a->get(i), key, "element " + std::to_string(i) + ": expected a finite number, got " +
                                           describe_node(*a->get(i)));
  out = v;
  return {};
}

Status TableView::get_string_array(std::string_view key, bool allow_single, std::vector<std::string>& out,
                                   std::vector<int>* out_lines) const {
  const toml::node* n = get(key);
  if (!n) return {};
  std::vector<std::string> values;
  std::vector<int> lines;
  if (const auto* s = n->as_string(); s && allow_single) {
    values.push_back(s->get());
    lines.push_back(static_cast<int>(n->source().begin.line));
  } else if (const auto* a = n->as_array()) {
    for (size_t i = 0; i < a->size(); ++i) {
      const toml::node& e = *a->get(i);
      const auto* es = e.as_string();
      if (!es)
        return error_at(e, key, "element " + std::to_string(i) + ": expected string, got " + describe_node(e));
      values.push_back(es->get());
      lines.push_back(static_cast<int>(e.source().begin.line));
    }
  } else {
    return type_error(*n, key, "array of strings");
  }
  out = std::move(values);
  if (out_lines) *out_lines = std::move(lines);
  return {};
}

Status TableView::get_table(std::string_view key, const toml::table*& out) const {
  out = nullptr;
  const toml::node* n = get(key);
  if (!n) return {};
  out = n->as_table();
  if (!out) return type_error(*n, key, "table");
  return {};
}

}  // namespace motionmill::io
