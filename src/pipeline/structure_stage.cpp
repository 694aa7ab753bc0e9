#include "unstack/pipeline/structure_stage.hpp"

#include <utility>

#include "unstack/classify/structure.hpp"
#include "unstack/pipeline/perception_stages.hpp"

namespace unstack::pipeline {

StructureStage::StructureStage(const std::filesystem::path& models_dir) {
  classifier_ = std::make_shared<const classify::StructureClassifier>(classify::StructureClassifier::load(
      classify::model_in(models_dir, classify::default_structure_model())));
}

void StructureStage::process(FrameContext& ctx) {
  const auto& seg = ctx.at<SceneSegmentation>();
  SceneStructure out = current_;
  out.fresh = false;
  if (seg.segmentation && seg.depth && seg.segmentation != current_.of) {
    const Frame& f = ctx.frame();
    const RgbImage rgb = f.rgb() ? *f.rgb()
                                 : RgbImage::filled(seg.depth->depth.width(),
                                                    seg.depth->depth.height(), {128, 128, 128});
    auto classes = std::make_shared<std::map<std::uint16_t, RegionStructure>>();
    nlohmann::json s = nlohmann::json::object();
    for (const auto& p : classifier_->predict(*seg.segmentation, *seg.depth, rgb)) {
      const std::string name(structure_class_name(p.cls));
      (*classes)[p.id] = {p.cls, name, p.probability};
      s[std::to_string(p.id)] = {{"class", name}, {"p", p.probability}};
    }
    ctx.event()["structure"] = std::move(s);
    out.classes = std::move(classes);
    out.of = seg.segmentation;
    out.fresh = true;
    current_ = out;
    current_.fresh = false;
  }
  ctx.put(std::move(out));
}

}  // namespace unstack::pipeline
