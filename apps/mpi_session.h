// The processes of an MPI job (mpirun or srun), when stereobs was built with MPI. Started only
// when the launcher says there is a job (Open MPI's and PMI's environment), so that a plain
// `stereobs run` never initialises MPI. Only the main thread calls MPI.
//
//   std::unique_ptr<MpiSession> mpi = MpiSession::StartIfLaunched(&argc, &argv);
//   RunStudyPoints(..., {.comm = &mpi->comm()});
#pragma once

#include <memory>

#include "stereobs/study/communicator.h"

namespace stereobs::app {

class MpiSession {
 public:
  // A session when this process is one of an MPI job's; null otherwise. An Error when the job
  // has several processes and this stereobs was built without MPI (each would run the whole
  // study on its own).
  static std::unique_ptr<MpiSession> StartIfLaunched(int* argc, char*** argv);
  virtual ~MpiSession() = default;
  virtual study::Communicator& comm() = 0;
  // Ends the whole job at once: for an error only this rank saw, which the others would wait
  // on for ever.
  [[noreturn]] virtual void Abort(int status) = 0;
};

// The job's session, while there is one (for the commands).
MpiSession* CurrentMpiSession();

}  // namespace stereobs::app
