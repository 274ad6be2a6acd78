// The processes a study runs on, and the two exchanges it needs between them: every rank's
// bytes gathered at rank 0, and rank 0's bytes broadcast to every rank. One process is a
// LocalCommunicator; an MPI run (apps/, built with Open MPI) brings its own. Everything the
// study exchanges goes through these two calls, in a fixed order, so the results do not
// depend on how many ranks there are.
//
//   Agreement a = Agree(comm, kFailed, e.what());   // every rank learns the worst status
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "stereobs/core/error.h"

namespace stereobs::study {

class Communicator {
 public:
  virtual ~Communicator() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  // At rank 0, every rank's `bytes` into all[rank] in rank order (its own first); elsewhere,
  // `all` is left alone. Strings already in `all` keep their storage for the next call.
  virtual void GatherInto(const std::string& bytes, std::vector<std::string>& all) = 0;
  // Rank 0's `bytes`, into `bytes` at every rank.
  virtual void BroadcastInPlace(std::string& bytes) = 0;

  // The same, for small messages.
  std::vector<std::string> Gather(const std::string& bytes) {
    std::vector<std::string> all;
    GatherInto(bytes, all);
    return all;
  }
  std::string Broadcast(std::string bytes) {
    BroadcastInPlace(bytes);
    return bytes;
  }
  // The bytes this rank has sent so far.
  uint64_t bytes_sent() const { return bytes_sent_; }

 protected:
  uint64_t bytes_sent_ = 0;
};

class LocalCommunicator final : public Communicator {
 public:
  int rank() const override { return 0; }
  int size() const override { return 1; }
  void GatherInto(const std::string& bytes, std::vector<std::string>& all) override {
    all.resize(1);
    all[0] = bytes;
  }
  void BroadcastInPlace(std::string&) override {}
};

// A rank's state at a meeting point, in increasing order of severity.
enum RankStatus : int { kRankOk = 0, kRankStopped = 1, kRankFailed = 2 };

struct Agreement {
  int status = kRankOk;  // the worst over the ranks
  int rank = 0;          // the first rank with it
  std::string message;   // that rank's
};

// Every rank's status and message, met at rank 0 and broadcast back: every rank returns the
// same Agreement.
Agreement Agree(Communicator& comm, int status, const std::string& message = "");

// An Error every rank of a run throws together, after agreeing on it: each rank may unwind
// and end normally, where an error one rank alone saw must end the whole job.
class CollectiveError : public Error {
 public:
  explicit CollectiveError(const std::string& message) : Error(message) {}
};

// Runs `body` on every rank and agrees on how it went: an Error on any rank becomes a
// CollectiveError on every rank (its message prefixed with the rank unless rank 0's);
// returns true when a rank's `stop` was set once its body ended.
template <typename Body>
bool RunTogether(Communicator& comm, const std::atomic<bool>* stop, Body&& body) {
  int status = kRankOk;
  std::string message;
  try {
    body();
  } catch (const CollectiveError&) {
    throw;
  } catch (const Error& e) {
    status = kRankFailed;
    message = e.what();
  }
  if (status == kRankOk && stop && stop->load()) status = kRankStopped;
  const Agreement a = Agree(comm, status, message);
  if (a.status == kRankFailed)
    throw CollectiveError(a.rank > 0 ? "rank " + std::to_string(a.rank) + ": " + a.message
                                     : a.message);
  return a.status == kRankStopped;
}

}  // namespace stereobs::study
