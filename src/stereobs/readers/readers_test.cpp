#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "stereobs/core/files.h"
#include "stereobs/core/test_support.h"
#include "stereobs/readers/ids.h"
#include "stereobs/readers/reader_study.h"
#include "stereobs/readers/session.h"
#include "stereobs/study/study_config.h"

namespace stereobs::readers {
namespace {

using nlohmann::json;
using stereobs::testing::ErrorOf;
namespace fs = std::filesystem;

const std::vector<std::string> kSmall = {
    "volume.size=32",
    "signal.depth=6",
    "signal.size=3",
    "camera.width=48",
    "camera.height=48",
    "camera.fov_y=30",
    "camera.focal_distance=96",
    "camera.eye_separation=12",
    "observer.roi_size=5",
    "observer.volume_roi_size=3",
    "study.images_per_class=200",
    "display.crosstalk=0.1",
    "observer.list=[\"hotelling:stereo\", \"hotelling:left\", \"cho:stereo\", \"cho:left\"]",
    "observer.lg_width=3",
    "observer.channel_count=3"};

// Made once per process, in a directory of the test that made it: ctest runs the tests in
// parallel processes, which must not share one (its lock refuses the second).
fs::path Made(const std::string& name, ReaderTask task = ReaderTask::kRating) {
  static std::map<std::string, fs::path> made;
  if (made.count(name)) return made[name];
  const fs::path dir = fs::path(STEREOBS_TEST_TMP) /
                       ("reader_study_" + name + "_" +
                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
  ReaderStudyOptions o;
  o.task = task;
  o.cases = 6;
  o.training_cases = 1;
  o.crosstalk = CrosstalkInImages::kSimulated;
  o.readers = {"alice", "bob"};
  MakeReaderStudy(study::LoadConfig(std::nullopt, kSmall), o, dir.string(), true);
  made[name] = dir;
  return dir;
}

// A copy of a made study, with no journal, for a test to change.
fs::path Fresh(const std::string& name, ReaderTask task = ReaderTask::kRating) {
  const fs::path from = Made(name, task);
  const fs::path to = fs::path(STEREOBS_TEST_TMP) /
                      ("reader_copy_" + name + "_" +
                       ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::remove_all(to);
  fs::copy(from, to, fs::copy_options::recursive);
  fs::remove_all(to / "journals");
  return to;
}

json AnswerFor(const json& state, double rating) {
  const json& n = state.at("next");
  return {{"phase", n.at("phase")}, {"modality", n.at("modality")}, {"item", n.at("item")},
          {"rating", rating},       {"response_ms", 900},           {"mode", "rows"}};
}

TEST(ReaderIds, permutations_are_reproducible_and_cover_every_order) {
  EXPECT_EQ(Permutation(10, 5, 1), Permutation(10, 5, 1));
  EXPECT_NE(Permutation(10, 5, 1), Permutation(10, 6, 1));
  // All 6 orders of 3 items, each near 1/6 of 6000 draws.
  std::map<std::vector<size_t>, int> seen;
  for (uint64_t s = 0; s < 6000; ++s) ++seen[Permutation(3, s, 2)];
  ASSERT_EQ(seen.size(), 6u);
  for (const auto& [order, n] : seen) EXPECT_NEAR(n, 1000, 120);
  EXPECT_EQ(NumberedId("c", 7, 120), "c007");
  EXPECT_EQ(NumberedId("t", 3, 4), "t03");
}

TEST(ReaderStudy, make_writes_cases_without_their_truth_and_the_models_ratings) {
  const ReaderStudy s = ReaderStudy::Load(Made("rating"));
  ASSERT_EQ(s.cases().size(), 12u);
  ASSERT_EQ(s.training_cases().size(), 2u);
  int present = 0;
  for (const StudyCase& c : s.cases()) present += s.truth().cases.at(c.id);
  EXPECT_EQ(present, 6);
  // The page's manifest names no truth and no image index.
  EXPECT_EQ(s.manifest_text().find("present"), std::string::npos);
  EXPECT_EQ(s.manifest_text().find("truth"), std::string::npos);
  // Every model rating is the study's statistic of a listed case, for both modalities.
  const std::string models = ReadRegularFile((s.dir() / "models.csv").string(), "m", 1 << 20);
  size_t lines = 0;
  for (char c : models) lines += c == '\n';
  EXPECT_EQ(lines, 1u + 4u * 12u);  // header, 4 observers x 12 cases
  const json cal =
      json::parse(ReadRegularFile((s.dir() / "calibration.json").string(), "c", 1 << 20));
  ASSERT_EQ(cal.size(), 2u);                      // the two CHOs
  EXPECT_EQ(cal[0].at("covariance").size(), 6u);  // 3 channels x 2 eyes
}

TEST(ReaderStudy, a_damaged_or_replaced_image_is_refused) {
  const fs::path dir = Fresh("rating");
  const ReaderStudy s = ReaderStudy::Load(dir);
  const fs::path image = dir / s.cases()[3].image[1];
  std::string bytes = ReadRegularFile(image.string(), "i", 1 << 22);
  bytes[bytes.size() / 2] ^= 1;
  std::ofstream(image, std::ios::binary) << bytes;
  EXPECT_NE(ErrorOf([&] { ReaderStudy::Load(dir); }).find("does not match its recorded size"),
            std::string::npos);
  fs::remove(image);
  fs::create_symlink("/etc/passwd", image);
  EXPECT_NE(ErrorOf([&] { ReaderStudy::Load(dir); }).find("not a regular file"), std::string::npos);
}

TEST(ReaderStudy, manifest_paths_outside_the_cases_are_refused) {
  const fs::path dir = Fresh("rating");
  json m = json::parse(ReadRegularFile((dir / "study.json").string(), "m", 1 << 24));
  for (const char* bad : {"../truth.json", "/etc/passwd", "cases/../truth.json", "truth.json"}) {
    json changed = m;
    changed["cases"][0]["images"][0] = bad;
    std::ofstream(dir / "study.json") << changed.dump();
    EXPECT_NE(ErrorOf([&] { ReaderStudy::Load(dir); }).find("is not a file under cases/"),
              std::string::npos)
        << bad;
  }
}

TEST(Session, each_reader_reads_training_then_every_block_in_their_own_order) {
  const fs::path dir = Fresh("rating");
  const ReaderStudy s = ReaderStudy::Load(dir);
  const ReaderRegistry r = ReaderRegistry::Load(s);
  ASSERT_EQ(r.readers().size(), 2u);
  const std::vector<Item> a = ItemsOf(s, *r.Named("alice")), b = ItemsOf(s, *r.Named("bob"));
  ASSERT_EQ(a.size(), 2u + 2u * 12u);
  EXPECT_EQ(a[0].phase, "training");
  // Blocks counterbalanced: alice stereo first, bob left first.
  EXPECT_EQ(a[2].modality, "stereo");
  EXPECT_EQ(b[2].modality, "left");
  // Each block holds every case once, in an order that differs between readers.
  std::set<std::string> ids;
  for (size_t i = 2; i < 14; ++i) ids.insert(a[i].id);
  EXPECT_EQ(ids.size(), 12u);
  bool differs = false;
  for (size_t i = 2; i < 14; ++i) differs = differs || a[i].id != b[i + 12].id;
  EXPECT_TRUE(differs);
  EXPECT_EQ(ItemsOf(s, *r.Named("alice"))[5].id, a[5].id);  // the same reader, the same order
  EXPECT_EQ(r.Find(r.Named("bob")->token), r.Named("bob"));
  EXPECT_EQ(r.Find("0123456789abcdef0123456789abcdef"), nullptr);
  EXPECT_EQ(r.Find("../../etc/passwd"), nullptr);
}

TEST(Session, answers_are_validated_and_never_recorded_twice) {
  const fs::path dir = Fresh("rating");
  const ReaderStudy s = ReaderStudy::Load(dir);
  const ReaderRegistry r = ReaderRegistry::Load(s);
  Session session(s, *r.Named("alice"), dir / "journals");
  json state = session.State();
  // The training item: its truth comes back as feedback.
  Submission first = session.Submit(AnswerFor(state, 4));
  ASSERT_EQ(first.status, 200) << first.message;
  EXPECT_TRUE(first.reply.at("feedback").contains("truth"));
  const json again = AnswerFor(state, 4);
  EXPECT_EQ(session.Submit(again).status, 409);  // already answered
  state = session.State();
  json a = AnswerFor(state, 3);
  EXPECT_EQ(session.Submit(json{{"phase", "test"}}).status, 400);
  EXPECT_EQ(session.Submit(json::array()).status, 400);
  json unknown = a;
  unknown["item"] = "c999";
  EXPECT_EQ(session.Submit(unknown).status, 404);
  json out_of_range = a;
  out_of_range["rating"] = 6;
  EXPECT_EQ(session.Submit(out_of_range).status, 422);
  out_of_range["rating"] = 2.5;
  EXPECT_EQ(session.Submit(out_of_range).status, 422);
  json bad_mode = a;
  bad_mode["mode"] = "2d";  // the stereo block needs a stereo mode
  EXPECT_EQ(session.Submit(bad_mode).status, 422);
  json negative_time = a;
  negative_time["response_ms"] = -1;
  EXPECT_EQ(session.Submit(negative_time).status, 422);
  json not_next = a;
  not_next["item"] = s.cases()[0].id == a["item"] ? s.cases()[1].id : s.cases()[0].id;
  const Submission skip = session.Submit(not_next);
  EXPECT_EQ(skip.status, 409);
  EXPECT_NE(skip.message.find("not the next item"), std::string::npos);
  EXPECT_EQ(session.Submit(a).status, 200);
  // Two answers on disk, nothing refused among them.
  EXPECT_EQ(Journal::Read(dir / "journals" / "alice.jsonl", "alice").size(), 2u);
}

TEST(Session, a_killed_server_resumes_at_the_next_item_and_a_cut_line_is_dropped) {
  const fs::path dir = Fresh("rating");
  const ReaderStudy s = ReaderStudy::Load(dir);
  const ReaderRegistry r = ReaderRegistry::Load(s);
  std::string next_item;
  {
    Session session(s, *r.Named("bob"), dir / "journals");
    for (int i = 0; i < 5; ++i)
      ASSERT_EQ(session.Submit(AnswerFor(session.State(), 2)).status, 200);
    next_item = session.State()["next"]["item"];
  }
  const fs::path journal = dir / "journals" / "bob.jsonl";
  // A line cut mid-write: the server died before it acknowledged it.
  { std::ofstream(journal, std::ios::app) << R"({"reader":"bob","phase":"te)"; }
  std::vector<std::string> notes;
  Session resumed(s, *r.Named("bob"), dir / "journals", &notes);
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("cut"), std::string::npos);
  EXPECT_EQ(resumed.State()["answered"], 5);
  EXPECT_EQ(resumed.State()["next"]["item"], next_item);
  ASSERT_EQ(resumed.Submit(AnswerFor(resumed.State(), 5)).status, 200);
  EXPECT_EQ(Journal::Read(journal, "bob").size(), 6u);  // and the file holds whole lines only
  const std::string text = ReadRegularFile(journal.string(), "j", 1 << 20);
  EXPECT_EQ(text.back(), '\n');
}

TEST(Session, a_damaged_journal_line_is_an_error_naming_the_line) {
  const fs::path dir = Fresh("rating");
  const ReaderStudy s = ReaderStudy::Load(dir);
  const ReaderRegistry r = ReaderRegistry::Load(s);
  {
    Session session(s, *r.Named("alice"), dir / "journals");
    for (int i = 0; i < 3; ++i)
      ASSERT_EQ(session.Submit(AnswerFor(session.State(), 1)).status, 200);
  }
  const fs::path journal = dir / "journals" / "alice.jsonl";
  std::string text = ReadRegularFile(journal.string(), "j", 1 << 20);
  const size_t second = text.find('\n') + 1;
  text.replace(second, 10, "##########");
  std::ofstream(journal, std::ios::binary | std::ios::trunc) << text;
  const std::string e = ErrorOf([&] { Session(s, *r.Named("alice"), dir / "journals"); });
  EXPECT_NE(e.find("line 2"), std::string::npos) << e;
  // An answer that belongs to another item in this reader's order is damage too.
  text = ReadRegularFile(journal.string(), "j", 1 << 20);
  std::ofstream(journal, std::ios::binary | std::ios::trunc)
      << text.substr(0, second) << text.substr(text.find('\n', second) + 1);
  EXPECT_NE(
      ErrorOf([&] { Session(s, *r.Named("alice"), dir / "journals"); }).find("does not belong"),
      std::string::npos);
}

TEST(Session, two_afc_trials_hold_one_present_case_and_train_with_feedback) {
  const fs::path dir = Fresh("afc", ReaderTask::kTwoAfc);
  const ReaderStudy s = ReaderStudy::Load(dir);
  ASSERT_EQ(s.trials().size(), 6u);
  std::set<int> intervals;
  for (const Trial& t : s.trials()) {
    const int signal = s.truth().trials.at(t.id);
    intervals.insert(signal);
    EXPECT_EQ(s.truth().cases.at(t.interval[signal - 1]), 1);
    EXPECT_EQ(s.truth().cases.at(t.interval[2 - signal]), 0);
  }
  EXPECT_EQ(intervals.size(), 2u);  // both intervals hold the signal in some trial
  const ReaderRegistry r = ReaderRegistry::Load(s);
  Session session(s, *r.Named("alice"), dir / "journals");
  json a = AnswerFor(session.State(), 0);
  a.erase("rating");
  a["choice"] = 3;
  EXPECT_EQ(session.Submit(a).status, 422);
  a["choice"] = 1;
  const Submission ok = session.Submit(a);
  ASSERT_EQ(ok.status, 200) << ok.message;
  EXPECT_TRUE(ok.reply.at("feedback").contains("correct"));
}

TEST(ReaderStudy, make_refuses_what_it_cannot_show) {
  ReaderStudyOptions o;
  o.cases = 4;
  const Config config = study::LoadConfig(std::nullopt, kSmall);
  const fs::path dir = fs::path(STEREOBS_TEST_TMP) / "reader_refused";
  EXPECT_NE(ErrorOf([&] { MakeReaderStudy(config, o, dir.string(), true); }).find("--crosstalk"),
            std::string::npos);
  o.crosstalk = CrosstalkInImages::kNone;
  o.cases = 100000;
  EXPECT_NE(ErrorOf([&] {
              MakeReaderStudy(config, o, dir.string(), true);
            }).find("test images per class"),
            std::string::npos);
  o.cases = 4;
  o.modalities = {"stereo", "stereo"};
  EXPECT_NE(ErrorOf([&] { MakeReaderStudy(config, o, dir.string(), true); }).find("named twice"),
            std::string::npos);
  o.modalities = {"stereo"};
  o.crosstalk = CrosstalkInImages::kSimulated;
  std::vector<std::string> gsdf = kSmall;
  gsdf.push_back("display.luminance=\"gsdf\"");
  EXPECT_NE(ErrorOf([&] {
              MakeReaderStudy(study::LoadConfig(std::nullopt, gsdf), o, dir.string(), true);
            }).find("acts in luminance"),
            std::string::npos);
}

}  // namespace
}  // namespace stereobs::readers
