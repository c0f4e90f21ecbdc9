#include "io/config/rig_file.h"

#include <algorithm>
#include <filesystem>
#include <unordered_map>

#include "io/common/text_file.h"
#include "io/config/toml_reader.h"

namespace motionmill::io {

namespace {
constexpr size_t kMaxRigBytes = size_t{4} << 20;
}  // namespace

Result<Rig> parse_rig(std::string_view text, const std::string& path_for_messages) {
  MOTIONMILL_ASSIGN_OR_RETURN(toml::table doc, parse_toml(text, path_for_messages));
  const TableView root(doc, "", path_for_messages);
  MOTIONMILL_RETURN_IF_ERROR(root.check_keys({"name", "up_axis", "length_unit", "map"}));

  Rig rig;
  rig.name = std::filesystem::path(path_for_messages).stem().string();
  MOTIONMILL_RETURN_IF_ERROR(root.get_string("name", rig.name));
  std::string up = "y";
  MOTIONMILL_RETURN_IF_ERROR(root.get_enum("up_axis", {"y", "z"}, up));
  rig.up_axis = up == "z" ? Axis::kZ : Axis::kY;
  MOTIONMILL_RETURN_IF_ERROR(root.get_string("length_unit", rig.length_unit));

  const toml::table* map = nullptr;
  MOTIONMILL_RETURN_IF_ERROR(root.get_table("map", map));
  if (!map) {
    ErrorContext ctx;
    ctx.file = path_for_messages;
    return Status(ErrorCode::kConfig, "missing table [map] (canonical name = this rig's joint name)", std::move(ctx));
  }
  const TableView mv(*map, "map", path_for_messages);
  if (map->empty()) return mv.error_here("no entries (canonical name = this rig's joint name)");

  // toml++ keeps keys sorted; the contract is file order.
  std::vector<std::pair<const toml::key*, const toml::node*>> entries;
  for (auto&& [k, v] : *map) entries.emplace_back(&k, &v);
  std::sort(entries.begin(), entries.end(),
            [](const auto& a, const auto& b) { return a.first->source().begin < b.first->source().begin; });
  std::unordered_map<std::string, const toml::key*> key_of_joint;
  for (const auto& [k, v] : entries) {
    const auto* s = v->as_string();
    if (!s) return mv.type_error(*v, k->str(), "string (this rig's joint name)");
    if (s->get().empty()) return mv.error_at(*v, k->str(), "empty joint name");
    auto [it, inserted] = key_of_joint.emplace(s->get(), k);
    if (!inserted)
      return mv.error_at(*v, k->str(), "joint \"" + s->get() + "\" is already mapped as \"" +
                                           std::string(it->second->str()) + "\" on line " +
                                           std::to_string(it->second->source().begin.line) +
                                           " (a joint has one canonical name)");
    rig.map.emplace_back(std::string(k->str()), s->get());
  }
  return rig;
}

Result<Rig> load_rig(const std::string& path) {
  Result<std::string> text = read_file(path, kMaxRigBytes);
  if (!text.ok()) {
    Status s = std::move(text).take_status();
    return Status(ErrorCode::kConfig, s.message(), s.context());
  }
  return parse_rig(*text, path);
}

}  // namespace motionmill::io
