// The configuration keys of the object and data stage, and the factory that reads them.
#pragma once

#include <optional>

#include "stereobs/core/config.h"
#include "stereobs/object/backgrounds.h"
#include "stereobs/object/object_model.h"

namespace stereobs::object {

// Adds [volume], [background...], [signal] and [imaging] with their defaults (the paper's).
void AddObjectKeys(Schema& schema);

// The random streams of a study: the seed of every stream and the engine of white noise.
struct Randomness {
  uint64_t seed = 1;
  RandomEngine engine = RandomEngine::kPhilox;
};

// Whether the volumes a background is made of (a file, a collection) are read. Unread, the
// model knows its geometry but makes no image (a merge of shards needs none): the extent is
// `extent` when given, else volume.size.
struct ImageData {
  bool read = true;
  std::optional<Extent3> extent;
};

// Builds the object model of a configuration, reading its own tables only. Checks what single
// keys cannot: the signal inside the volume, a readable background file, and enough memory for
// one volume.
ObjectModel CreateObjectModel(const Config& config, const Randomness& randomness,
                              const ImageData& data = {});

// The [signal] table's signal in a volume of `extent` (null for signal.type = "none"); an
// Error when its centre is outside the volume.
std::shared_ptr<const Signal> CreateSignal(const Config& config, const Extent3& extent);

}  // namespace stereobs::object
