#include "unstack/target/spec.hpp"

#include <charconv>
#include <cstdlib>

namespace unstack::target {
namespace {

constexpr const char* kForms =
    "expected region:N, px:X,Y, label:N or template:NAME (docs/TARGET.md)";

[[noreturn]] void bad(std::string_view spec, const std::string& what) {
  throw SpecError("bad --target '" + std::string(spec) + "': " + what + "; " + kForms);
}

long parse_int(std::string_view spec, std::string_view text, const char* what, long lo, long hi) {
  long v = 0;
  const char* end = text.data() + text.size();
  const auto [p, ec] = std::from_chars(text.data(), end, v);
  if (text.empty() || ec != std::errc() || p != end) {
    bad(spec, std::string(what) + " '" + std::string(text) + "' is not a whole number");
  }
  if (v < lo || v > hi) {
    bad(spec, std::string(what) + " " + std::to_string(v) + " is outside " + std::to_string(lo) +
                  ".." + std::to_string(hi));
  }
  return v;
}

bool ends_with(const std::string& s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

const char* to_string(SpecKind k) {
  switch (k) {
    case SpecKind::kRegion: return "region";
    case SpecKind::kPixel: return "px";
    case SpecKind::kLabel: return "label";
    case SpecKind::kTemplate: return "template";
  }
  return "?";
}

TargetSpec parse_target(std::string_view spec) {
  const auto colon = spec.find(':');
  if (colon == std::string_view::npos) bad(spec, "no ':'");
  const std::string_view kind = spec.substr(0, colon), arg = spec.substr(colon + 1);
  TargetSpec t;
  t.text = std::string(spec);
  if (kind == "region" || kind == "label") {
    t.kind = kind == "region" ? SpecKind::kRegion : SpecKind::kLabel;
    t.id = static_cast<std::uint16_t>(parse_int(spec, arg, kind == "region" ? "region id" : "label", 1, 65535));
  } else if (kind == "px") {
    const auto comma = arg.find(',');
    if (comma == std::string_view::npos) bad(spec, "a pixel is X,Y");
    t.kind = SpecKind::kPixel;
    t.x = static_cast<int>(parse_int(spec, arg.substr(0, comma), "x", 0, 65535));
    t.y = static_cast<int>(parse_int(spec, arg.substr(comma + 1), "y", 0, 65535));
  } else if (kind == "template") {
    if (arg.empty()) bad(spec, "no template name");
    t.kind = SpecKind::kTemplate;
    t.name = std::string(arg);
  } else {
    bad(spec, "unknown kind '" + std::string(kind) + "'");
  }
  return t;
}

std::string template_path(const std::string& name, const std::string& templates_dir) {
  if (name.find('/') != std::string::npos || ends_with(name, ".png") || ends_with(name, ".jpg") ||
      ends_with(name, ".jpeg") || ends_with(name, ".ppm")) {
    return name;
  }
  return templates_dir + "/" + name + ".png";
}

std::string default_templates_dir() {
  if (const char* env = std::getenv("UNSTACK_TEMPLATES"); env != nullptr && *env != '\0') return env;
  return UNSTACK_TEMPLATES_DIR;
}

}  // namespace unstack::target
