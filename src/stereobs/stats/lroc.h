// Figures of merit of a search (location-unknown) task, one lesion per signal-present image and
// one mark per image: the observer's highest rating over its candidate locations, and whether
// the mark (the arg-max) falls on the lesion.
//
// - LROC (Starr, Metz, Lusted and Goodenough, Radiology 116, 1975; Swensson, Med. Phys. 23,
//   1996): the fraction of present images rated above a threshold AND correctly localized,
//   against the fraction of absent images rated above it. Its nonparametric area is the
//   Mann-Whitney statistic of the present images' localized ratings (-inf when mislocalized)
//   against the absent images' ratings (Popescu, Med. Phys. 34, 2007), so DeLong's variance and
//   paired comparisons (stats/comparison.h) apply as they are.
// - PCL(f): the probability of correct localization at false-positive fraction f, read off the
//   empirical LROC curve (linear between operating points); PCL(1) is the share of present
//   images correctly localized.
// - AFROC (Chakraborty, Med. Phys. 16, 1989) with one lesion per image: lesion localization
//   fraction against the fraction of images of either class whose highest non-lesion mark is
//   above the threshold (a present image's mark counts as a non-lesion mark when it misses the
//   lesion). Its area is the Mann-Whitney statistic of the lesions' ratings (-inf when missed)
//   against every image's non-lesion rating (-inf when it has none), ties 1/2, with a
//   jackknife over images by class for its variance.
//
//   SearchScores s{absent_max, present_max, localized};
//   AucEstimate lroc = LrocArea(s, 0.95);
//   double pcl = CorrectLocalizationAt(LrocCurve(s), 0.1);
#pragma once

#include <cstdint>
#include <vector>

#include "stereobs/stats/comparison.h"
#include "stereobs/stats/snr.h"

namespace stereobs::stats {

struct SearchScores {
  std::vector<double> absent;   // each signal-absent image's highest rating
  std::vector<double> present;  // each signal-present image's highest rating
  std::vector<char> localized;  // 1 when that image's mark is on its lesion
};

// The present ratings as the LROC counts them: the rating when localized, -inf when not.
std::vector<double> LocalizedRatings(const SearchScores& s);

// Empirical operating points from the strictest threshold to the most lenient: (0, 0), then
// one point per distinct rating (FPF, TPF), ending at (1, PCL(1)). `tpf` is the LROC's (the
// localized fraction) or, with localized_only false, the ROC's of the highest rating.
struct OperatingPoints {
  std::vector<double> fpf, tpf;
};
OperatingPoints LrocCurve(const SearchScores& s);

// The LROC area with DeLong's variance and a normal interval clipped to [0, 1].
AucEstimate LrocArea(const SearchScores& s, double confidence);
// PCL at false-positive fraction `fpf` in [0, 1].
double CorrectLocalizationAt(const OperatingPoints& lroc, double fpf);
// The AFROC area with its stratified jackknife variance and a normal interval.
AucEstimate AfrocArea(const SearchScores& s, double confidence);
// LROC area of a minus that of b: DeLong's paired (or independent) difference.
Difference LrocAreaDifference(const SearchScores& a, const SearchScores& b, bool paired,
                              double confidence);

}  // namespace stereobs::stats
