#include "stereobs/study/communicator.h"

#include "stereobs/core/bytes.h"

namespace stereobs::study {

Agreement Agree(Communicator& comm, int status, const std::string& message) {
  ByteWriter w;
  w.Put<int32_t>(status);
  w.PutString(message);
  const std::vector<std::string> all = comm.Gather(w.Take());
  ByteWriter verdict;
  if (comm.rank() == 0) {
    Agreement worst;
    for (size_t r = 0; r < all.size(); ++r) {
      ByteReader in(all[r], "the status of rank " + std::to_string(r));
      const int s = in.Get<int32_t>();
      std::string m = in.GetString();
      if (s > worst.status) worst = {s, static_cast<int>(r), std::move(m)};
    }
    verdict.Put<int32_t>(worst.status);
    verdict.Put<int32_t>(worst.rank);
    verdict.PutString(worst.message);
  }
  const std::string b = comm.Broadcast(verdict.Take());
  ByteReader in(b, "the agreed status");
  Agreement a;
  a.status = in.Get<int32_t>();
  a.rank = in.Get<int32_t>();
  a.message = in.GetString();
  return a;
}

}  // namespace stereobs::study
