#include "unstack/core/error.hpp"

namespace unstack {

namespace {
std::string where(const std::string& path, std::optional<std::int64_t> frame) {
  std::string s = path;
  if (frame) s += " (frame " + std::to_string(*frame) + ")";
  return s;
}
}  // namespace

InputError::InputError(std::string path, const std::string& what, std::optional<std::int64_t> frame)
    : Error(where(path, frame) + ": " + what), path_(std::move(path)), message_(what),
      frame_(frame) {}

ConfigError::ConfigError(std::string path, std::string key, const std::string& what)
    : Error(path + ": " + (key.empty() ? std::string() : "key '" + key + "': ") + what),
      path_(std::move(path)),
      key_(std::move(key)) {}

}  // namespace unstack
