// Readers' sessions: who reads (readers.json), what each reader has answered (their journal),
// and what they read next. The web server (apps/reader_study_server.cpp) only carries these
// over HTTP, so everything a session promises is here and tested without a browser:
//   - each reader reads the training items, then one block per modality, in an order drawn from
//     their recorded seed; the same reader always gets the same order;
//   - an answer is validated (the item that is next, on the scale, a known presentation mode),
//     appended to the reader's journal and flushed to disk before it is acknowledged;
//   - a journal whose last line was cut (the server killed mid-write) loses that unacknowledged
//     line only; any other damage is an Error naming the file and line, never skipped.
//
//   ReaderRegistry registry = ReaderRegistry::Load(study);
//   Session session(study, registry.Find(token), study.dir() / "journals");
//   Submission s = session.Submit(answer);     // s.status 200, or 4xx with s.message
#pragma once

#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "stereobs/readers/reader_study.h"

namespace stereobs::readers {

struct Reader {
  std::string name;
  std::string token;                     // 32 hex digits from the system's random source
  uint64_t seed = 0;                     // of this reader's orders
  std::vector<std::string> block_order;  // the study's modalities, in this reader's order
};

// readers.json. Reader names are 1-40 letters, digits, '-' or '_' (they name journal files).
class ReaderRegistry {
 public:
  static ReaderRegistry Load(const ReaderStudy& study);
  // Adds readers not yet registered (their blocks rotated by their position, so that the
  // modalities' orders are balanced over readers) and writes readers.json atomically.
  void Add(const ReaderStudy& study, const std::vector<std::string>& names);
  const Reader* Find(const std::string& token) const;  // none for an unknown token
  const Reader* Named(const std::string& name) const;
  const std::vector<Reader>& readers() const { return readers_; }

 private:
  std::filesystem::path path_;
  std::vector<Reader> readers_;
};
void CheckReaderName(const std::string& name);

// One thing a reader is asked.
struct Item {
  std::string phase;     // "training" or "test"
  std::string modality;  // "stereo", "left" or "right"
  std::string id;        // a case (rating) or a trial (2AFC)
};
// A reader's items in the order they read them.
std::vector<Item> ItemsOf(const ReaderStudy& study, const Reader& reader);

// One journal line: an answer as recorded.
struct Answer {
  std::string reader;
  Item item;
  double rating = 0;        // rating task: on the scale; 2AFC: the interval chosen, 1 or 2
  int64_t response_ms = 0;  // from the case's first display to the answer
  std::string mode;         // presentation mode
  bool swap_eyes = false;   // the reader swapped the eyes at calibration
  std::string at;           // UTC time recorded, ISO 8601
  int64_t line = 0;         // 1-based line of the journal
};

// A reader's journal, journals/NAME.jsonl: one JSON object per line, appended and fsynced.
class Journal {
 public:
  // Reads what is there (a missing file is an empty journal). A last line without its newline
  // is cut off the file (it was never acknowledged); `notes` gets a line saying so.
  static Journal Open(const std::filesystem::path& path, const std::string& reader,
                      std::vector<std::string>* notes = nullptr);
  // Reads without changing the file: a cut last line is left out, and said in `notes`.
  static std::vector<Answer> Read(const std::filesystem::path& path, const std::string& reader,
                                  std::vector<std::string>* notes = nullptr);
  // Appends one line and syncs it to disk; an Error (nothing acknowledged) when any step fails.
  void Append(Answer answer);
  const std::vector<Answer>& answers() const { return answers_; }

 private:
  std::filesystem::path path_;
  std::vector<Answer> answers_;
};
Answer ParseAnswer(const std::string& line, const std::string& reader);  // Error when malformed
std::string AnswerLine(const Answer& answer);                            // without the newline

// The outcome of a request: an HTTP status (200, or 400 malformed, 404 unknown case, 409 not
// the next item or already answered, 422 out of range) and the message or the reply.
struct Submission {
  int status = 200;
  std::string message;
  nlohmann::json reply;
};

// One reader's session over their journal. Thread-safe: one answer at a time.
class Session {
 public:
  Session(const ReaderStudy& study, Reader reader, const std::filesystem::path& journal_dir,
          std::vector<std::string>* notes = nullptr);
  // What the page needs: the reader, the next item (none when done), the counts.
  nlohmann::json State() const;
  // An answer from the page: {"phase", "modality", "item", "rating" or "choice",
  // "response_ms", "mode", "swap_eyes"}. Recorded (200, with the training item's truth as
  // feedback and the next state) or refused with the reason.
  Submission Submit(const nlohmann::json& request);
  const Reader& reader() const { return reader_; }

 private:
  nlohmann::json StateLocked() const;
  const ReaderStudy& study_;
  Reader reader_;
  std::vector<Item> items_;
  Journal journal_;
  mutable std::mutex mutex_;
};

}  // namespace stereobs::readers
