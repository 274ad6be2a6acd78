// The configuration keys of the observers ([observer]) and the factory that reads them.
#pragma once

#include "stereobs/core/config.h"
#include "stereobs/observer/observer_set.h"

namespace stereobs::observer {

void AddObserverKeys(Schema& schema);

// Reads the [observer] table, and display.pixel_pitch and display.viewing_distance for NPWE;
// `seed` is the study's (the internal noise's streams).
ObserverSet CreateObserverSet(const Config& config, uint64_t seed);
// The training and testing settings alone.
ObserverSettings ReadObserverSettings(const Config& config);
// The CHO channel matrix (size^2 x J) the channel keys describe, for a size x size region,
// centred shift_x pixels right of the region's centre.
Eigen::MatrixXd CreateChannels(const Config& config, int64_t size, double shift_x = 0);
// Display pixels per degree of visual angle, from display.pixel_pitch and viewing_distance.
double PixelsPerDegree(const Config& config);

}  // namespace stereobs::observer
