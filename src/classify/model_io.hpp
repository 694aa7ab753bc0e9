// What the model files of both classifiers share (internal to unstack_classify): opening and
// checking the header, the feature block (names, normalisation), deterministic shuffling.
#pragma once

#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "unstack/classify/structure.hpp"

namespace unstack::classify {

/// Opens `path` for reading and checks `format` and `version`. Throws ConfigError naming the file
/// (key empty when the file is missing or not YAML, else the key at fault).
cv::FileStorage open_model_file(const std::filesystem::path& path, const char* format, int version);

/// Writes feature_count, feature_names, feature_mean, feature_scale.
void write_feature_block(cv::FileStorage& fs, std::span<const std::string_view> names,
                         const FeatureScaler& scaler);
/// Reads them back; the names must equal `names` (same features, same order), else ConfigError.
FeatureScaler read_feature_block(const cv::FileStorage& fs, const std::string& path,
                                 std::span<const std::string_view> names);

/// Fisher-Yates on mt19937_64 bits (the standard distributions are implementation-defined).
void shuffle_indices(std::vector<std::size_t>& v, std::uint64_t seed);

/// $UNSTACK_MODELS when set, else config/models of the source tree.
std::filesystem::path default_models_dir();

}  // namespace unstack::classify
