// The configuration keys of the observers ([observer]) and the factory that reads them.
#pragma once

#include "stereobs/core/config.h"
#include "stereobs/observer/observer_set.h"

namespace stereobs::observer {

void AddObserverKeys(Schema& schema);

ObserverSet CreateObserverSet(const Config& config);

}  // namespace stereobs::observer
