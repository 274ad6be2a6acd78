// The configuration keys of the observers ([observer]) and the factory that reads them.
#pragma once

#include "stereobs/core/config.h"
#include "stereobs/observer/observer_set.h"

namespace stereobs::observer {

void AddObserverKeys(Schema& schema);

// Reads the [observer] table only; `seed` is the study's (the internal noise's streams).
ObserverSet CreateObserverSet(const Config& config, uint64_t seed);
// The training and testing settings alone.
ObserverSettings ReadObserverSettings(const Config& config);
// The CHO channel matrix (size^2 x J) the channel keys describe, for a size x size region.
Eigen::MatrixXd CreateChannels(const Config& config, int64_t size);

}  // namespace stereobs::observer
