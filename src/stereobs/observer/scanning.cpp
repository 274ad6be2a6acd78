#include "stereobs/observer/scanning.h"

#include <cmath>
#include <string>

#include "stereobs/core/check.h"
#include "stereobs/core/error.h"

namespace stereobs::observer {

LocationMoments::LocationMoments(size_t observers, size_t locations)
    : locations_(locations),
      count_(observers, 0),
      mean_(observers, std::vector<double>(locations, 0.0)),
      m2_(observers, std::vector<double>(locations, 0.0)) {}

void LocationMoments::Add(size_t o, const std::vector<double>& t) {
  STEREOBS_CHECK_EQ(t.size(), locations_);
  const double n = static_cast<double>(++count_[o]);
  for (size_t g = 0; g < locations_; ++g) {
    const double delta = t[g] - mean_[o][g];
    mean_[o][g] += delta / n;
    m2_[o][g] += delta * (t[g] - mean_[o][g]);
  }
}

void LocationMoments::Merge(const LocationMoments& b) {
  STEREOBS_CHECK_EQ(b.locations_, locations_);
  STEREOBS_CHECK_EQ(b.count_.size(), count_.size());
  for (size_t o = 0; o < count_.size(); ++o) {
    if (b.count_[o] == 0) continue;
    const double na = static_cast<double>(count_[o]), nb = static_cast<double>(b.count_[o]);
    const double n = na + nb;
    for (size_t g = 0; g < locations_; ++g) {
      const double delta = b.mean_[o][g] - mean_[o][g];
      mean_[o][g] += delta * nb / n;
      m2_[o][g] += b.m2_[o][g] + delta * delta * na * nb / n;
    }
    count_[o] += b.count_[o];
  }
}

double LocationMoments::Mean(size_t o, size_t g) const { return mean_[o][g]; }

double LocationMoments::StdDev(size_t o, size_t g) const {
  const double sd = count_[o] < 2 ? 0.0 : std::sqrt(m2_[o][g] / static_cast<double>(count_[o] - 1));
  if (!(sd > 0))
    throw Error("scanning observer: the statistic at candidate location " + std::to_string(g) +
                " does not vary over the " + std::to_string(count_[o]) +
                " signal-absent training images; it cannot be normalized");
  return sd;
}

void LocationMoments::Write(ByteWriter& w) const {
  w.Put<uint64_t>(count_.size());
  w.Put<uint64_t>(locations_);
  for (size_t o = 0; o < count_.size(); ++o) {
    w.Put<int64_t>(count_[o]);
    for (size_t g = 0; g < locations_; ++g) {
      w.Put<double>(mean_[o][g]);
      w.Put<double>(m2_[o][g]);
    }
  }
}

void LocationMoments::Read(ByteReader& r) {
  const uint64_t observers = r.Get<uint64_t>(), locations = r.Get<uint64_t>();
  if (observers != count_.size() || locations != locations_)
    throw Error("scanning moments for " + std::to_string(observers) + " observers at " +
                std::to_string(locations) + " locations, not " + std::to_string(count_.size()) +
                " at " + std::to_string(locations_));
  for (size_t o = 0; o < count_.size(); ++o) {
    count_[o] = r.Get<int64_t>();
    if (count_[o] < 0) throw Error("scanning moments: a negative image count");
    for (size_t g = 0; g < locations_; ++g) {
      mean_[o][g] = r.Get<double>();
      m2_[o][g] = r.Get<double>();
    }
  }
}

ScanResult Scan(const std::vector<double>& t, const LocationMoments& normal, size_t o) {
  STEREOBS_CHECK_EQ(t.size(), normal.locations());
  STEREOBS_CHECK(!t.empty());
  ScanResult best;
  for (size_t g = 0; g < t.size(); ++g) {
    const double z = (t[g] - normal.Mean(o, g)) / normal.StdDev(o, g);
    if (g == 0 || z > best.rating) best = {z, g};
  }
  return best;
}

}  // namespace stereobs::observer
