// The relations file of `unstack order` (format: docs/SUPPORT.md):
//   {"objects": ["O", "O1", ...],
//    "relations": [{"supporter": "O", "supported": "O1", "type": "below", "probability": 0.97}, ...]}
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "unstack/support/relations.hpp"

namespace unstack::support {

/// A relations file, checked: relation ids are indices into `objects`.
struct RelationsFile {
  std::vector<std::string> objects;  ///< unique, non-empty ids in file order; never empty
  std::vector<SupportRelation> relations;
};

/// Parses and checks the text of a relations file. Throws InputError whose path is `source_name`
/// and whose message says where (`relations[3].type: unknown support type 'on'`, or the line and
/// column of a JSON syntax error): not JSON, not an object, a missing or mistyped member, an empty
/// or duplicate object id, an unknown object, an unknown type, a probability outside [0, 1], a
/// self-relation, a repeated (supporter, supported) pair. Cycles are not checked here.
RelationsFile parse_relations_json(std::string_view text, const std::string& source_name);

}  // namespace unstack::support
