#include "unstack/support/relations_json.hpp"

#include <map>
#include <nlohmann/json.hpp>
#include <utility>

#include "unstack/core/error.hpp"

namespace unstack::support {
namespace {

using nlohmann::json;

json parse_text(std::string_view text, const std::string& path) {
  try {
    return json::parse(text.begin(), text.end());
  } catch (const json::exception& e) {
    // A syntax error (parse_error) or a number out of double's range (out_of_range.406, "1E400").
    std::string what = e.what();
    // Drop nlohmann's "[json.exception.parse_error.101] " tag; keep line and column.
    if (const auto end = what.find("] "); what.starts_with("[json.") && end != std::string::npos) {
      what.erase(0, end + 2);
    }
    throw InputError(path, "not valid JSON: " + what);
  }
}

const json& member(const std::string& path, const json& object, const std::string& at,
                   const std::string& key, json::value_t expected, const char* expected_name) {
  const auto it = object.find(key);
  const std::string where = at.empty() ? key : at + "." + key;
  if (it == object.end()) throw InputError(path, where + ": missing");
  if (it->type() != expected && !(expected == json::value_t::number_float && it->is_number())) {
    throw InputError(path, where + ": expected " + expected_name + ", got " + it->type_name());
  }
  return *it;
}

}  // namespace

RelationsFile parse_relations_json(std::string_view text, const std::string& path) {
  const json root = parse_text(text, path);
  if (!root.is_object()) {
    throw InputError(path, std::string("(root): expected an object, got ") + root.type_name());
  }
  RelationsFile scene;
  const json& objects = member(path, root, "", "objects", json::value_t::array, "an array");
  std::map<std::string, RegionId> index;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const std::string at = "objects[" + std::to_string(i) + "]";
    if (!objects[i].is_string()) {
      throw InputError(path, at + ": expected a string, got " + objects[i].type_name());
    }
    const std::string id = objects[i].get<std::string>();
    if (id.empty()) throw InputError(path, at + ": empty object id");
    const auto [it, inserted] = index.emplace(id, i);
    if (!inserted) {
      throw InputError(path, at + ": duplicate object '" + id + "' (also objects[" +
                                 std::to_string(it->second) + "])");
    }
    scene.objects.push_back(id);
  }
  if (scene.objects.empty()) {
    throw InputError(path, "objects: the scene is empty (no objects, so no target)");
  }

  const json& relations = member(path, root, "", "relations", json::value_t::array, "an array");
  std::map<std::pair<RegionId, RegionId>, std::size_t> seen;
  for (std::size_t i = 0; i < relations.size(); ++i) {
    const std::string at = "relations[" + std::to_string(i) + "]";
    const json& r = relations[i];
    if (!r.is_object()) throw InputError(path, at + ": expected an object, got " + r.type_name());
    const auto object_of = [&](const std::string& key) {
      const std::string id =
          member(path, r, at, key, json::value_t::string, "a string").get<std::string>();
      const auto it = index.find(id);
      if (it == index.end()) {
        throw InputError(path, at + "." + key + ": unknown object '" + id + "' (not in objects)");
      }
      return it->second;
    };
    SupportRelation relation;
    relation.supporter = object_of("supporter");
    relation.supported = object_of("supported");
    const std::string type =
        member(path, r, at, "type", json::value_t::string, "a string").get<std::string>();
    const auto parsed = support_type_from_string(type);
    if (!parsed) {
      throw InputError(path, at + ".type: unknown support type '" + type +
                                 "' (expected below, side, contain or none)");
    }
    relation.type = *parsed;
    if (r.contains("probability")) {
      relation.probability =
          member(path, r, at, "probability", json::value_t::number_float, "a number").get<double>();
      if (!(relation.probability >= 0.0 && relation.probability <= 1.0)) {
        throw InputError(path, at + ".probability: " + std::to_string(relation.probability) +
                                   " is not in [0, 1]");
      }
    }
    if (relation.supporter == relation.supported) {
      throw InputError(path,
                       at + ": '" + scene.objects[relation.supporter] + "' cannot support itself");
    }
    const auto [it, inserted] = seen.emplace(std::pair(relation.supporter, relation.supported), i);
    if (!inserted) {
      throw InputError(path, at + ": second relation with supporter '" +
                                 scene.objects[relation.supporter] + "' and supported '" +
                                 scene.objects[relation.supported] + "' (first at relations[" +
                                 std::to_string(it->second) + "])");
    }
    scene.relations.push_back(relation);
  }
  return scene;
}

}  // namespace unstack::support
