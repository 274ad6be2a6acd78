// The configuration keys of the object and data stage, and the factory that reads them.
#pragma once

#include "stereobs/core/config.h"
#include "stereobs/object/object_model.h"

namespace stereobs::object {

// Adds [volume], [background...], [signal] and [imaging] with their defaults (the paper's).
void AddObjectKeys(Schema& schema);

// Builds the object model of a configuration; study.seed and study.rng must be in its schema.
// Checks what single keys cannot: the signal inside the volume, a readable background file, and
// enough memory for one volume.
ObjectModel CreateObjectModel(const Config& config);

}  // namespace stereobs::object
