#include "unstack/viz/dot.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

#include "unstack/core/error.hpp"
#include "unstack/viz/overlay.hpp"

namespace unstack::viz {

namespace {

std::string escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out;
}

std::string hex(Rgb8 c) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", c.r, c.g, c.b);
  return buf;
}

// Single-quoted for /bin/sh.
std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (const char c : s) {
    if (c == '\'') {
      out += "'\\''";
    } else {
      out += c;
    }
  }
  return out + "'";
}

}  // namespace

std::string support_dot(const SceneView& view) {
  std::set<std::uint16_t> ids(view.order.begin(), view.order.end());
  for (const RelationView& r : view.relations) {
    ids.insert(r.supporter);
    ids.insert(r.supported);
  }
  if (view.target) ids.insert(*view.target);

  std::ostringstream out;
  out << "digraph support {\n"
      << "  // Tree of support: an edge goes from the supporter to what it supports.\n"
      << "  rankdir=BT;\n"
      << "  node [shape=box, style=\"rounded,filled\", fillcolor=\"#f4f4f4\", fontname=\"Helvetica\"];\n"
      << "  edge [fontname=\"Helvetica\", fontsize=10];\n";
  if (!view.title.empty()) {
    out << "  labelloc=t;\n  label=\"" << escape(view.title) << "\";\n";
  }
  for (const std::uint16_t id : ids) {
    const RegionView* r = view.find(id);
    std::string label = r ? r->name : "region " + std::to_string(id);
    if (r && !r->structure.empty()) label += "\n" + r->structure;
    const int step = view.step_of(id);
    if (step > 0) label += "\nstep " + std::to_string(step);
    out << "  n" << id << " [label=\"" << escape(label) << "\"";
    if (view.target && id == *view.target) {
      out << ", color=\"" << hex(palette::kTarget) << "\", penwidth=3, fillcolor=\"#dfffdf\"";
    } else if (step > 0) {
      out << ", fillcolor=\"#fff6b0\"";
    }
    out << "];\n";
  }
  for (const RelationView& r : view.relations) {
    if (r.type == support::SupportType::kNone) continue;
    const char* style = r.type == support::SupportType::kSide      ? "dashed"
                        : r.type == support::SupportType::kContain ? "dotted"
                                                                   : "solid";
    out << "  n" << r.supporter << " -> n" << r.supported << " [style=" << style << ", color=\""
        << hex(relation_colour(r.type)) << "\", penwidth=2, label=\""
        << support::to_string(r.type);
    if (r.probability < 1.0) {
      char buf[16];
      std::snprintf(buf, sizeof buf, " %.2f", r.probability);
      out << buf;
    }
    out << "\"];\n";
  }
  if (view.order.size() > 1) {
    out << "  // Removal order.\n  subgraph order {\n    edge [style=invis];\n   ";
    for (std::size_t i = 0; i < view.order.size(); ++i) {
      out << (i ? " -> " : " ") << "n" << view.order[i];
    }
    out << ";\n  }\n";
  }
  out << "}\n";
  return out.str();
}

bool graphviz_available() {
  return std::system("command -v dot >/dev/null 2>&1") == 0;
}

void write_dot(const std::string& dot_text, const std::filesystem::path& dot_path) {
  std::ofstream f(dot_path, std::ios::binary | std::ios::trunc);
  if (!f) throw InputError(dot_path.string(), "cannot write the DOT file");
  f << dot_text;
  f.close();
  if (!f) throw InputError(dot_path.string(), "cannot write the DOT file");
}

void render_dot_png(const std::string& dot_text, const std::filesystem::path& png_path) {
  if (!graphviz_available()) {
    throw InputError(png_path.string(), "Graphviz `dot` is not installed (apt-get install graphviz)");
  }
  const std::string cmd = "dot -Tpng -o " + shell_quote(png_path.string());
  FILE* pipe = popen(cmd.c_str(), "w");
  if (pipe == nullptr) throw InputError(png_path.string(), "cannot run Graphviz `dot`");
  const std::size_t n = std::fwrite(dot_text.data(), 1, dot_text.size(), pipe);
  const int status = pclose(pipe);
  if (n != dot_text.size() || status != 0) {
    throw InputError(png_path.string(), "Graphviz `dot -Tpng` failed");
  }
}

}  // namespace unstack::viz
