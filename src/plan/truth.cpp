#include "unstack/plan/truth.hpp"

#include <algorithm>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "unstack/core/error.hpp"

namespace unstack::plan {

std::vector<std::uint16_t> match_regions(const LabelImage& truth, const LabelImage& segmented,
                                         double min_overlap) {
  if (truth.width() != segmented.width() || truth.height() != segmented.height()) {
    throw std::invalid_argument("match_regions: the label images differ in size");
  }
  std::uint16_t max_id = 0;
  for (const std::uint16_t s : segmented.pixels()) max_id = std::max(max_id, s);
  std::vector<std::size_t> size(max_id + 1u, 0);
  std::map<std::pair<std::uint16_t, std::uint16_t>, std::size_t> overlap;
  const auto t = truth.pixels();
  const auto s = segmented.pixels();
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == 0) continue;
    ++size[s[i]];
    if (t[i] != 0) ++overlap[{s[i], t[i]}];
  }
  std::vector<std::uint16_t> out(max_id + 1u, 0);
  std::vector<std::size_t> best(max_id + 1u, 0);
  for (const auto& [key, count] : overlap) {
    const auto [r, g] = key;
    if (count > best[r]) {
      best[r] = count;
      out[r] = g;
    }
  }
  for (std::size_t r = 0; r < out.size(); ++r) {
    if (size[r] == 0 || static_cast<double>(best[r]) < min_overlap * static_cast<double>(size[r])) {
      out[r] = 0;
    }
  }
  return out;
}

LabelImage osd_object_labels(const LabelImage& osd) {
  std::vector<std::uint16_t> px = osd.copy_pixels();
  for (std::uint16_t& v : px) v = v == 0 ? 0 : (v < 10 ? 1 : static_cast<std::uint16_t>(v / 10));
  return LabelImage(osd.width(), osd.height(), std::move(px));
}

support::PairResult TruthClassifier::classify(support::RegionId a, support::RegionId b) {
  const int ga = a < objects_.size() ? objects_[a] : 0;
  const int gb = b < objects_.size() ? objects_[b] : 0;
  if (ga == 0 || gb == 0 || ga == gb) return {support::SupportType::kNone, 1.0};
  return {truth_(ga, gb), 1.0};
}

support::SupportType OsdSupportTruth::support(int supported, int supporter) const {
  for (const OsdRelation& r : relations) {
    if (r.supported == supported && r.supporter == supporter) return r.type;
  }
  return support::SupportType::kNone;
}

const OsdObject* OsdSupportTruth::find(int id) const {
  for (const OsdObject& o : objects) {
    if (o.id == id) return &o;
  }
  return nullptr;
}

namespace {

using nlohmann::json;

const json& member(const json& j, const char* key, const std::string& where,
                   const std::string& path) {
  if (!j.is_object() || !j.contains(key)) throw InputError(path, where + ": missing '" + key + "'");
  return j.at(key);
}

int int_member(const json& j, const char* key, const std::string& where, const std::string& path) {
  const json& v = member(j, key, where, path);
  if (!v.is_number_integer()) throw InputError(path, where + "." + key + ": expected an integer");
  return v.get<int>();
}

}  // namespace

OsdSupportTruth load_osd_support(const std::filesystem::path& file) {
  const std::string path = file.string();
  std::ifstream in(file);
  if (!in) throw InputError(path, "cannot open the OSD support file");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::parse_error& e) {
    throw InputError(path, std::string("not JSON: ") + e.what());
  }
  OsdSupportTruth t;
  if (member(j, "format", "", path) != "unstack-osd-support/1") {
    throw InputError(path, "format: expected \"unstack-osd-support/1\"");
  }
  t.scene = member(j, "scene", "", path).get<std::string>();
  const std::size_t digits = t.scene.find_first_of("0123456789");
  if (t.scene.rfind("learn", 0) != 0 || digits == std::string::npos) {
    throw InputError(path, "scene: expected learnN, got '" + t.scene + "'");
  }
  t.number = std::stoi(t.scene.substr(digits));
  t.category = j.value("category", "");
  const json& objs = member(j, "objects", "", path);
  for (std::size_t i = 0; i < objs.size(); ++i) {
    const std::string where = "objects[" + std::to_string(i) + "]";
    OsdObject o{int_member(objs[i], "id", where, path),
                member(objs[i], "structure", where, path).get<std::string>()};
    if (o.structure != "furniture" && o.structure != "graspable") {
      throw InputError(path, where + ".structure: expected furniture or graspable");
    }
    if (t.find(o.id) != nullptr) throw InputError(path, where + ".id: repeated");
    t.objects.push_back(o);
  }
  const json& rels = member(j, "relations", "", path);
  for (std::size_t i = 0; i < rels.size(); ++i) {
    const std::string where = "relations[" + std::to_string(i) + "]";
    OsdRelation r;
    r.supporter = int_member(rels[i], "supporter", where, path);
    r.supported = int_member(rels[i], "supported", where, path);
    const auto type = support::support_type_from_string(
        member(rels[i], "type", where, path).get<std::string>());
    if (!type || *type == support::SupportType::kNone) {
      throw InputError(path, where + ".type: expected below, side or contain");
    }
    r.type = *type;
    if (t.find(r.supporter) == nullptr || t.find(r.supported) == nullptr) {
      throw InputError(path, where + ": names an object not in objects");
    }
    t.relations.push_back(r);
  }
  if (j.contains("targets")) {
    const json& tg = j.at("targets");
    for (std::size_t i = 0; i < tg.size(); ++i) {
      const std::string where = "targets[" + std::to_string(i) + "]";
      OsdTarget target;
      target.target = int_member(tg[i], "target", where, path);
      target.order = member(tg[i], "order", where, path).get<std::vector<int>>();
      if (target.order.empty() || target.order.back() != target.target) {
        throw InputError(path, where + ".order: must end with the target");
      }
      t.targets.push_back(std::move(target));
    }
  }
  return t;
}

std::vector<OsdSupportTruth> load_osd_support_dir(const std::filesystem::path& dir) {
  std::vector<OsdSupportTruth> out;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("learn", 0) == 0 && e.path().extension() == ".json" &&
        name.find("candidates") == std::string::npos) {
      out.push_back(load_osd_support(e.path()));
    }
  }
  if (ec) throw InputError(dir.string(), "cannot list the OSD support folder: " + ec.message());
  if (out.empty()) throw InputError(dir.string(), "no learnN.json OSD support files");
  std::sort(out.begin(), out.end(),
            [](const OsdSupportTruth& a, const OsdSupportTruth& b) { return a.number < b.number; });
  return out;
}

}  // namespace unstack::plan
