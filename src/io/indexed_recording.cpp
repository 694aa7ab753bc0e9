#include <stdexcept>
#include <string>

#include "unstack/io/recordings.hpp"

namespace unstack {

std::optional<Frame> IndexedRecording::next() {
  if (cursor_ >= size()) return std::nullopt;
  return read(cursor_++);
}

void IndexedRecording::seek(std::size_t index) {
  if (index > size()) {
    throw std::out_of_range("seek to frame " + std::to_string(index) + " of " +
                            std::to_string(size()));
  }
  cursor_ = index;
}

}  // namespace unstack
