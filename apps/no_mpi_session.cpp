// The session of a stereobs built without MPI: none. Started by mpirun with several processes,
// each would run the whole study alone and race for the output, so that is an Error.
#include <cstdlib>
#include <string>

#include "mpi_session.h"
#include "stereobs/core/error.h"

namespace stereobs::app {

std::unique_ptr<MpiSession> MpiSession::StartIfLaunched(int*, char***) {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"})
    if (const char* size = std::getenv(name); size && std::atoi(size) > 1)
      throw Error(std::string("this stereobs was built without MPI, but started as one of ") +
                  size +
                  " MPI processes; build it with MPI (the README's commands install Open MPI) "
                  "or run a single process");
  return nullptr;
}

MpiSession* CurrentMpiSession() { return nullptr; }

}  // namespace stereobs::app
