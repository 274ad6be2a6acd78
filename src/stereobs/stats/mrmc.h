// Multi-reader multi-case (MRMC) analysis of empirical ROC areas: the Obuchowski-Rockette
// model (Obuchowski and Rockette, Commun. Stat. Simul. 24, 1995) with Hillis's denominator
// degrees of freedom (Hillis, Stat. Med. 26, 2007) and jackknife estimates of the AUCs' error
// covariances. Readers read every case in every modality; each reader's AUC in each modality
// is the trapezoidal (Mann-Whitney) area, ties counting 1/2.
//
//   Readings r = ReadReadings("study.csv");      // reader,modality,case,truth,rating
//   MrmcAnalysis a = AnalyzeMrmc(r, 0.95);
//   a.random.p;                                  // readers and cases random
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace stereobs::stats {

// Who read what: rating[modality][reader][case], and each case's truth (1: signal present).
struct Readings {
  std::vector<std::string> modalities, readers, cases;
  std::vector<int> truth;
  std::vector<std::vector<std::vector<double>>> rating;
};

// A CSV with the header reader,modality,case,truth,rating (one row per reading; OR-DBM MRMC's
// and RJafroc's layout), or an iMRMC file (N0, N1, NR, NM, "BEGIN DATA:", then rows
// reader,case,modality,score, the truth rows with reader -1), by its contents. An Error naming
// the file and line when a reading is missing, repeated, or not a number.
Readings ReadReadings(const std::string& path);
Readings ParseReadings(const std::string& text, const std::string& what);

// The readings as the CSV and as the iMRMC file ReadReadings reads, in the order they are held
// (ratings with the shortest digits that read back as the same double).
std::string ReadingsCsv(const Readings& readings);
std::string ReadingsImrmc(const Readings& readings, const std::string& description);

// The test of "no difference between the modalities" and each pair's difference with its
// interval, under one model of what varies.
struct MrmcDifference {
  size_t a = 0, b = 0;  // modalities
  double estimate = 0;  // mean AUC of a minus mean AUC of b
  double standard_error = 0, ci_low = 0, ci_high = 0, p_value = 1;
  double df = 0;  // the t distribution's (infinite: normal)
};
struct MrmcTest {
  double statistic = 0;     // F (random readers) or chi-square (fixed readers)
  double df1 = 0, df2 = 0;  // df2: Hillis's denominator df (infinite for chi-square)
  double p_value = 1;
  std::vector<MrmcDifference> differences;
};
// One modality's mean AUC with its interval (readers random: Hillis's single-modality df).
struct ModalityAuc {
  double auc = 0, standard_error = 0, ci_low = 0, ci_high = 0, df = 0;
};

struct MrmcAnalysis {
  std::vector<std::vector<double>> auc;  // [modality][reader]
  std::vector<ModalityAuc> modality;     // readers random
  // The error covariances of the AUCs, averaged: Var (same reader, same modality), Cov1 (same
  // reader, other modality), Cov2 (other reader, same modality), Cov3 (other reader, other
  // modality); and the mean squares and variance components of the OR model.
  double var = 0, cov1 = 0, cov2 = 0, cov3 = 0;
  double ms_t = 0, ms_r = 0, ms_tr = 0;
  double var_reader = 0, var_treatment_reader = 0;  // sigma^2_R, sigma^2_TR
  MrmcTest random;                                  // readers and cases random
  MrmcTest fixed;                                   // readers fixed, cases random
  double confidence = 0.95;
  int64_t absent = 0, present = 0;
};

// An Error when there are fewer than 2 readers, 2 cases of each truth, or the ratings are not
// complete. With one modality, the tests are empty and only the modality's interval is given.
MrmcAnalysis AnalyzeMrmc(const Readings& readings, double confidence);

// The empirical AUC of ratings of present cases over absent ones, ties 1/2.
double EmpiricalAuc(const std::vector<double>& present, const std::vector<double>& absent);

}  // namespace stereobs::stats
