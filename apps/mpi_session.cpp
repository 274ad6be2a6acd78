#include "mpi_session.h"

#include <mpi.h>

#include <algorithm>
#include <climits>
#include <cstdlib>
#include <string>

#include "stereobs/core/error.h"

namespace stereobs::app {
namespace {

MpiSession* current = nullptr;

// Messages go in pieces of at most 1 GiB: MPI counts are ints.
constexpr size_t kPiece = size_t{1} << 30;

void Check(int code, const char* what) {
  if (code == MPI_SUCCESS) return;
  char text[MPI_MAX_ERROR_STRING];
  int length = 0;
  MPI_Error_string(code, text, &length);
  throw Error(std::string("MPI ") + what + " failed: " + std::string(text, length));
}

class MpiCommunicator final : public study::Communicator {
 public:
  MpiCommunicator() {
    Check(MPI_Comm_rank(MPI_COMM_WORLD, &rank_), "Comm_rank");
    Check(MPI_Comm_size(MPI_COMM_WORLD, &size_), "Comm_size");
  }
  int rank() const override { return rank_; }
  int size() const override { return size_; }

  void GatherInto(const std::string& bytes, std::vector<std::string>& all) override {
    constexpr int kTag = 17;
    if (rank_ != 0) {
      Send(bytes, 0, kTag);
      return;
    }
    all.resize(static_cast<size_t>(size_));
    all[0] = bytes;
    for (int r = 1; r < size_; ++r) Receive(r, kTag, all[static_cast<size_t>(r)]);
  }

  void BroadcastInPlace(std::string& bytes) override {
    uint64_t n = bytes.size();
    Check(MPI_Bcast(&n, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD), "Bcast");
    bytes.resize(n);
    for (size_t at = 0; at < n; at += kPiece) {
      const int piece = static_cast<int>(std::min(kPiece, n - at));
      Check(MPI_Bcast(bytes.data() + at, piece, MPI_BYTE, 0, MPI_COMM_WORLD), "Bcast");
    }
    if (rank_ == 0) bytes_sent_ += n * static_cast<uint64_t>(size_ - 1);
  }

 private:
  void Send(const std::string& bytes, int to, int tag) {
    const uint64_t n = bytes.size();
    Check(MPI_Send(&n, 1, MPI_UINT64_T, to, tag, MPI_COMM_WORLD), "Send");
    for (size_t at = 0; at < n; at += kPiece) {
      const int piece = static_cast<int>(std::min(kPiece, n - at));
      Check(MPI_Send(bytes.data() + at, piece, MPI_BYTE, to, tag, MPI_COMM_WORLD), "Send");
    }
    bytes_sent_ += n + sizeof n;
  }
  void Receive(int from, int tag, std::string& bytes) {
    uint64_t n = 0;
    Check(MPI_Recv(&n, 1, MPI_UINT64_T, from, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "Recv");
    bytes.resize(n);
    for (size_t at = 0; at < n; at += kPiece) {
      const int piece = static_cast<int>(std::min(kPiece, n - at));
      Check(MPI_Recv(bytes.data() + at, piece, MPI_BYTE, from, tag, MPI_COMM_WORLD,
                     MPI_STATUS_IGNORE),
            "Recv");
    }
  }

  int rank_ = 0, size_ = 1;
};

class Session final : public MpiSession {
 public:
  Session(int* argc, char*** argv) {
    int provided = 0;
    Check(MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided), "Init_thread");
    // Errors come back as codes (Check), not as MPI's own abort.
    MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);
    comm_ = std::make_unique<MpiCommunicator>();
    current = this;
  }
  ~Session() override {
    current = nullptr;
    comm_.reset();
    MPI_Finalize();
  }
  study::Communicator& comm() override { return *comm_; }
  [[noreturn]] void Abort(int status) override {
    MPI_Abort(MPI_COMM_WORLD, status);
    std::_Exit(status);
  }

 private:
  std::unique_ptr<MpiCommunicator> comm_;
};

}  // namespace

std::unique_ptr<MpiSession> MpiSession::StartIfLaunched(int* argc, char*** argv) {
  // Open MPI's mpirun, and PMI/PMIx launchers such as Slurm's srun.
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (std::getenv(name)) return std::make_unique<Session>(argc, argv);
  return nullptr;
}

MpiSession* CurrentMpiSession() { return current; }

}  // namespace stereobs::app
