// Scanning observers for the search task: an observer applied at every candidate location, each
// location's statistic normalized to zero mean and unit variance over signal-absent training
// images, the image's rating the largest normalized statistic and its mark the location that
// gives it. Without the normalization a location whose statistic merely varies more (nearer the
// viewer, brighter background) would take the maximum most often whatever the image holds.
//
//   LocationMoments normal(observers, locations);
//   normal.Add(o, statistics_at_each_location);          // each absent training image
//   ScanResult r = Scan(statistics_at_each_location, normal, o);
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "stereobs/core/bytes.h"

namespace stereobs::observer {

// Each observer's statistic at each location over signal-absent images: count, mean and sum of
// squared deviations (Welford), merged in image order (Chan, Golub and LeVeque) so that groups
// folded in order give the same moments wherever each ran.
class LocationMoments {
 public:
  LocationMoments(size_t observers = 0, size_t locations = 0);

  // One image: `statistics[g]` at location g.
  void Add(size_t observer, const std::vector<double>& statistics);
  // `other`'s images after these.
  void Merge(const LocationMoments& other);

  int64_t count(size_t observer) const { return count_[observer]; }
  double Mean(size_t observer, size_t location) const;
  // The sample standard deviation (n - 1); an Error when it is zero or there are fewer than 2
  // images.
  double StdDev(size_t observer, size_t location) const;
  size_t locations() const { return locations_; }

  void Write(ByteWriter& w) const;
  void Read(ByteReader& r);  // an Error when the shape read is not this one

 private:
  size_t locations_ = 0;
  std::vector<int64_t> count_;                  // [observer]
  std::vector<std::vector<double>> mean_, m2_;  // [observer][location]
};

struct ScanResult {
  double rating = 0;  // the largest normalized statistic
  size_t mark = 0;    // its location (the first, on a tie)
};
// The normalized maximum of one image's statistics at every location.
ScanResult Scan(const std::vector<double>& statistics, const LocationMoments& normal,
                size_t observer);

}  // namespace stereobs::observer
