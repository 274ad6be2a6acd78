// Helpers shared by the object tests.
#pragma once

#include <string>
#include <vector>

#include "stereobs/core/config.h"
#include "stereobs/core/test_support.h"
#include "stereobs/object/object_config.h"

namespace stereobs::object::testing {

using stereobs::testing::ErrorOf;

// The object stage's keys alone.
inline Config MakeConfig(const std::vector<std::string>& sets) {
  return stereobs::testing::ConfigOf(stereobs::testing::StageSchema<AddObjectKeys>(), sets);
}

inline ObjectModel MakeModel(const std::vector<std::string>& sets,
                             const Randomness& randomness = {}) {
  return CreateObjectModel(MakeConfig(sets), randomness);
}

// The grid inside a volume, by value, so that `const auto& g = As<float>(model.Generate(k))`
// extends the grid's lifetime.
template <typename T>
Grid3<T> As(Volume v) {
  return std::get<Grid3<T>>(std::move(v));
}

}  // namespace stereobs::object::testing
