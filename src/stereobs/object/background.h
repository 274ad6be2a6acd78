// A background b: the random (or given) object into which a signal is placed (eq 5-6).
#pragma once

#include <string>

#include "stereobs/core/grid.h"
#include "stereobs/core/progress.h"
#include "stereobs/object/image_key.h"

namespace stereobs::object {

class Background {
 public:
  virtual ~Background() = default;
  // Writes the background of one image into `field`, whose extent is the volume's. The result is
  // a pure function of the key (and the seed the background was made with). Reports one unit of
  // progress per slice when `progress` is given.
  virtual void Generate(const ImageKey& key, Grid3<double>& field,
                        ProgressReporter* progress = nullptr) const = 0;
  virtual std::string Name() const = 0;
};

}  // namespace stereobs::object
