#include "stereobs/study/run.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <fstream>
#include <iterator>

#include <condition_variable>
#include <filesystem>
#include <mutex>
#include <thread>

#include "stereobs/core/bytes.h"
#include "stereobs/core/test_support.h"
#include "stereobs/study/checkpoint.h"
#include "stereobs/study/detection.h"
#include "stereobs/study/estimation.h"
#include "stereobs/study/study_config.h"

namespace stereobs::study {
namespace {

using stereobs::testing::ErrorOf;

// Ranks as threads of this process: each Gather and Broadcast is a meeting of all of them.
class ThreadRanks {
 public:
  explicit ThreadRanks(int n) : n_(n), inbox_(static_cast<size_t>(n)) {}

  class Comm final : public Communicator {
   public:
    Comm(ThreadRanks* all, int rank) : all_(all), rank_(rank) {}
    int rank() const override { return rank_; }
    int size() const override { return all_->n_; }
    void GatherInto(const std::string& bytes, std::vector<std::string>& all) override {
      bytes_sent_ += rank_ == 0 ? 0 : bytes.size();
      all_->inbox_[static_cast<size_t>(rank_)] = bytes;
      all_->Meet();
      if (rank_ == 0) all = all_->inbox_;
      all_->Meet();
    }
    void BroadcastInPlace(std::string& bytes) override {
      if (rank_ == 0) all_->shared_ = bytes;
      all_->Meet();
      if (rank_ != 0) bytes = all_->shared_;
      all_->Meet();
    }

   private:
    ThreadRanks* all_;
    int rank_;
  };

 private:
  void Meet() {
    std::unique_lock<std::mutex> lock(mutex_);
    const int64_t round = round_;
    if (++waiting_ == n_) {
      waiting_ = 0;
      ++round_;
      cv_.notify_all();
    } else {
      cv_.wait(lock, [&] { return round_ != round; });
    }
  }
  int n_;
  std::vector<std::string> inbox_;
  std::string shared_;
  std::mutex mutex_;
  std::condition_variable cv_;
  int waiting_ = 0;
  int64_t round_ = 0;
};

std::vector<std::string> SmallStudy(std::vector<std::string> extra = {}) {
  std::vector<std::string> s = {"volume.size=32",
                                "signal.depth=6",
                                "signal.size=3",
                                "camera.width=48",
                                "camera.height=48",
                                "camera.fov_y=30",
                                "camera.focal_distance=96",
                                "camera.eye_separation=12",
                                "observer.roi_size=5",
                                "observer.volume_roi_size=3",
                                "study.images_per_class=1200"};
  s.insert(s.end(), extra.begin(), extra.end());
  return s;
}

// A small estimation study: two inputs, an offset nuisance, few images.
std::vector<std::string> SmallEstimation(std::vector<std::string> extra = {}) {
  std::vector<std::string> s = SmallStudy(
      {"study.task=estimation", "signal.type=gaussian", "signal.size=2", "signal.amplitude=200",
       "observer.roi_size=3", "estimation.depth_range=[5.0, 9.0]", "estimation.points=3",
       "estimation.step=0.5", "estimation.images_per_point=60", "estimation.train_images=70",
       "estimation.test_images=50", "estimation.views=[\"stereo\", \"left\"]"});
  s.insert(s.end(), extra.begin(), extra.end());
  return s;
}

std::string Bytes(const TaskPartial& s) {
  ByteWriter w;
  s.Write(w);
  return w.Take();
}

// Rank 0's partial after AdvancePoint on `n` thread-ranks.
std::string PartialOnRanks(const PointTask& task, int n) {
  ThreadRanks ranks(n);
  std::vector<std::unique_ptr<TaskPartial>> states(static_cast<size_t>(n));
  std::vector<std::thread> threads;
  for (int r = 0; r < n; ++r)
    threads.emplace_back([&, r] {
      ThreadRanks::Comm comm(&ranks, r);
      states[static_cast<size_t>(r)] = task.NewPartial();
      EXPECT_TRUE(AdvancePoint(task, comm, *states[static_cast<size_t>(r)], {}));
      if (r > 0) {
        EXPECT_GT(comm.bytes_sent(), 0u);
      }
    });
  for (std::thread& t : threads) t.join();
  EXPECT_TRUE(states[0]->Complete(task.plan()));
  return Bytes(*states[0]);
}

// A stop between rounds (after 1, 3, 5 checkpoints) leaves a partial that a later AdvancePoint
// finishes to the same bytes as one that never stopped.
void ExpectResumesToTheSameBytes(const PointTask& task) {
  LocalCommunicator local;
  std::unique_ptr<TaskPartial> whole = task.NewPartial();
  ASSERT_TRUE(AdvancePoint(task, local, *whole, {}));
  for (int stop_after : {1, 3, 5}) {
    std::atomic<bool> stop{false};
    int checkpoints = 0;
    std::unique_ptr<TaskPartial> state = task.NewPartial();
    PointControl control;
    control.stop = &stop;
    control.checkpoint_seconds = 0;  // after every round
    std::string saved;
    control.checkpoint = [&](const TaskPartial& s) {
      saved = Bytes(s);
      if (++checkpoints == stop_after) stop = true;
    };
    EXPECT_FALSE(AdvancePoint(task, local, *state, control));
    // What was checkpointed reads back and goes on.
    ByteReader r(saved, "the saved state");
    std::unique_ptr<TaskPartial> again = task.NewPartial();
    again->Read(r, task.plan());
    r.ExpectEnd();
    EXPECT_LT(again->Images(task.plan()), whole->Images(task.plan()));
    ASSERT_TRUE(AdvancePoint(task, local, *again, {}));
    EXPECT_EQ(Bytes(*again), Bytes(*whole)) << "stopped after " << stop_after << " rounds";
  }
}

TEST(Bytes, round_trip_and_refuse_what_was_not_written) {
  ByteWriter w;
  w.Put<int64_t>(-7);
  w.PutString("abc");
  Eigen::MatrixXd m(2, 3);
  m << 1, 2, 3, 4, 5, 6;
  w.PutMatrix(m);
  ByteReader r(w.bytes(), "the test buffer");
  EXPECT_EQ(r.Get<int64_t>(), -7);
  EXPECT_EQ(r.GetString(), "abc");
  EXPECT_EQ(r.GetMatrix(), m);
  r.ExpectEnd();
  const std::string cut = w.bytes().substr(0, w.bytes().size() - 4);
  ByteReader short_read(cut, "the cut buffer");
  short_read.Get<int64_t>();
  short_read.GetString();
  EXPECT_NE(ErrorOf([&] { short_read.GetMatrix(); }).find("the cut buffer is damaged"),
            std::string::npos);
}

// Rank 0's partial after AdvancePoint on n thread-ranks is the same bytes as one process's, and
// gives the same result as StudyPipeline::Run.
TEST(AdvancePoint, is_the_same_bytes_on_one_two_and_three_ranks) {
  const StudyPipeline pipeline(LoadConfig(std::nullopt, SmallStudy()));
  const DetectionPoint task(pipeline);
  const std::string one = PartialOnRanks(task, 1);
  for (int n : {2, 3}) EXPECT_EQ(PartialOnRanks(task, n), one) << n << " ranks";
  ByteReader r(one, "the partial");
  std::unique_ptr<TaskPartial> partial = task.NewPartial();
  partial->Read(r, task.plan());
  const StudyResult run = pipeline.Run();
  const StudyResult got = task.Result(*partial);
  for (size_t o = 0; o < run.observers.size(); ++o) {
    EXPECT_EQ(got.observers[o].statistics, run.observers[o].statistics);
    EXPECT_EQ(got.observers[o].snr.snr, run.observers[o].snr.snr);
  }
  EXPECT_EQ(got.diagnostics.stereo_covariance, run.diagnostics.stereo_covariance);
}

// The estimation task over the same loop: the same bytes on any number of ranks, and the same
// result as RunEstimation in one process.
TEST(AdvancePoint, estimation_is_the_same_bytes_on_one_two_and_three_ranks) {
  const Config config = LoadConfig(std::nullopt, SmallEstimation());
  const EstimationPoint task(config);
  const std::string one = PartialOnRanks(task, 1);
  for (int n : {2, 3}) EXPECT_EQ(PartialOnRanks(task, n), one) << n << " ranks";
  ByteReader r(one, "the partial");
  std::unique_ptr<TaskPartial> partial = task.NewPartial();
  partial->Read(r, task.plan());
  const EstimationResult got = task.Result(*partial), run = RunEstimation(config);
  ASSERT_EQ(got.views.size(), 2u);
  for (size_t v = 0; v < got.views.size(); ++v) {
    EXPECT_EQ(got.views[v].ml_estimates, run.views[v].ml_estimates);
    EXPECT_EQ(got.views[v].wiener_estimates, run.views[v].wiener_estimates);
    EXPECT_EQ(got.views[v].depth_marginal[1].std_dev, run.views[v].depth_marginal[1].std_dev);
  }
  EXPECT_EQ(got.truths, run.truths);
}

TEST(AdvancePoint, goes_on_from_a_stopped_state_to_the_same_bytes) {
  const StudyPipeline pipeline(LoadConfig(std::nullopt, SmallStudy()));
  ExpectResumesToTheSameBytes(DetectionPoint(pipeline));
}

TEST(AdvancePoint, estimation_goes_on_from_a_stopped_state_to_the_same_bytes) {
  ExpectResumesToTheSameBytes(EstimationPoint(LoadConfig(std::nullopt, SmallEstimation())));
}

// An Error on one rank is a CollectiveError on every rank, naming that rank.
TEST(RunTogether, an_error_on_one_rank_fails_every_rank) {
  ThreadRanks ranks(3);
  std::vector<std::string> seen(3);
  std::vector<std::thread> threads;
  for (int r = 0; r < 3; ++r)
    threads.emplace_back([&, r] {
      ThreadRanks::Comm comm(&ranks, r);
      try {
        RunTogether(comm, nullptr, [&] {
          if (r == 2) throw Error("no such file");
        });
      } catch (const CollectiveError& e) {
        seen[static_cast<size_t>(r)] = e.what();
      }
    });
  for (std::thread& t : threads) t.join();
  for (const std::string& s : seen) EXPECT_EQ(s, "rank 2: no such file");
}

TEST(CheckpointStore, refuses_another_configuration_and_damage) {
  const std::filesystem::path dir = std::filesystem::path(STEREOBS_TEST_TMP) / "checkpoints";
  std::filesystem::remove_all(dir);
  const Config config = LoadConfig(std::nullopt, SmallStudy());
  const StudyPipeline study(config);
  const DetectionPoint pipeline(study);
  CheckpointStore store(dir, config);
  EXPECT_FALSE(store.Load(0, pipeline));
  std::unique_ptr<TaskPartial> state = pipeline.NewPartial();
  store.Save(0, pipeline, *state, 1.5);
  const auto back = store.Load(0, pipeline);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->seconds, 1.5);
  EXPECT_EQ(Bytes(*back->partial), Bytes(*state));

  const Config other = LoadConfig(std::nullopt, SmallStudy({"study.seed=9"}));
  CheckpointStore elsewhere(dir, other);
  EXPECT_NE(ErrorOf([&] { elsewhere.Load(0, pipeline); }).find("for another configuration"),
            std::string::npos);
  const std::filesystem::path file = store.dir() / "point-000.state";
  std::filesystem::resize_file(file, std::filesystem::file_size(file) - 3);
  EXPECT_NE(ErrorOf([&] { store.Load(0, pipeline); }).find("is damaged"), std::string::npos);
  store.RemoveAll();
  EXPECT_FALSE(std::filesystem::exists(store.dir()));
}

TEST(CheckpointStore, every_damaged_byte_truncation_or_extension_is_refused) {
  // A state midway through training, saved; then each of many single-byte changes (spread
  // over the whole file, the seal included), truncations and extensions: each an Error naming
  // the file, never a state read back.
  const std::filesystem::path dir = std::filesystem::path(STEREOBS_TEST_TMP) / "checkpoint_damage";
  std::filesystem::remove_all(dir);
  const Config config = LoadConfig(std::nullopt, SmallStudy());
  const StudyPipeline study(config);
  const DetectionPoint pipeline(study);
  CheckpointStore store(dir, config);
  std::unique_ptr<TaskPartial> state = pipeline.NewPartial();
  store.Save(0, pipeline, *state, 2.0);
  const std::filesystem::path file = store.dir() / "point-000.state";
  std::string good;
  {
    std::ifstream in(file, std::ios::binary);
    good.assign(std::istreambuf_iterator<char>(in), {});
  }
  ASSERT_GT(good.size(), 100u);
  auto write = [&](const std::string& bytes) {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  };
  auto refused = [&](const std::string& bytes, const std::string& what) {
    write(bytes);
    const std::string m = ErrorOf([&] { store.Load(0, pipeline); });
    EXPECT_NE(m.find(file.string()), std::string::npos) << what << ": " << m;
    EXPECT_NE(m.find("damaged"), std::string::npos) << what << ": " << m;
  };
  const size_t step = std::max<size_t>(1, good.size() / 200);
  for (size_t at = 0; at < good.size(); at += step) {
    for (const int flip : {0x01, 0x80}) {
      std::string bad = good;
      bad[at] = static_cast<char>(static_cast<unsigned char>(bad[at]) ^ flip);
      refused(bad, "byte " + std::to_string(at));
    }
  }
  for (size_t at = good.size() - 24; at < good.size(); ++at) {  // the last piece's end
    std::string bad = good;
    bad[at] = static_cast<char>(bad[at] ^ 0x10);
    refused(bad, "seal byte " + std::to_string(at));
  }
  for (size_t cut : {size_t{0}, size_t{1}, size_t{23}, good.size() / 2, good.size() - 1})
    refused(good.substr(0, cut), "cut to " + std::to_string(cut));
  refused(good + std::string(1, '\0'), "one byte more");
  refused(good + good, "twice");
  write(good);
  ASSERT_TRUE(store.Load(0, pipeline));  // the undamaged file reads back
  store.RemoveAll();
}

TEST(CheckpointStore, a_checkpoint_that_is_not_a_regular_file_is_an_error_not_a_hang) {
  const std::filesystem::path dir = std::filesystem::path(STEREOBS_TEST_TMP) / "checkpoint_kinds";
  std::filesystem::remove_all(dir);
  const Config config = LoadConfig(std::nullopt, SmallStudy());
  const StudyPipeline study(config);
  const DetectionPoint pipeline(study);
  CheckpointStore store(dir, config);
  std::filesystem::create_directories(store.dir());
  const std::filesystem::path file = store.dir() / "point-000.state";
  ASSERT_EQ(::mkfifo(file.c_str(), 0600), 0);
  EXPECT_NE(ErrorOf([&] { store.Load(0, pipeline); }).find("is a FIFO"), std::string::npos);
  std::filesystem::remove(file);
  std::filesystem::create_symlink("/dev/zero", file);
  EXPECT_NE(ErrorOf([&] { store.Load(0, pipeline); }).find("is a device"), std::string::npos);
  std::filesystem::remove(file);
  std::filesystem::create_directory(file);
  EXPECT_NE(ErrorOf([&] { store.Load(0, pipeline); }).find("is a directory"), std::string::npos);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace stereobs::study
