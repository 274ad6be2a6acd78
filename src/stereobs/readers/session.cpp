#include "stereobs/readers/session.h"

#include <fcntl.h>
#include <sys/random.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <set>

#include "stereobs/core/error.h"
#include "stereobs/core/files.h"
#include "stereobs/io/atomic_file.h"
#include "stereobs/readers/ids.h"

namespace stereobs::readers {

using nlohmann::json;

void CheckReaderName(const std::string& name) {
  const bool ok =
      !name.empty() && name.size() <= 40 && std::all_of(name.begin(), name.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_';
      });
  if (!ok)
    throw Error("reader name '" + name +
                "': use 1 to 40 letters, digits, '-' or '_' (it names the reader's journal)");
}

namespace {

std::string NewToken() {
  unsigned char bytes[16];
  size_t got = 0;
  while (got < sizeof bytes) {
    const ssize_t n = getrandom(bytes + got, sizeof bytes - got, 0);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw Error(std::string("cannot draw a reader token: ") + std::strerror(errno));
    }
    got += static_cast<size_t>(n);
  }
  static const char* hex = "0123456789abcdef";
  std::string token;
  for (unsigned char b : bytes) token += hex[b >> 4], token += hex[b & 15];
  return token;
}

bool IsToken(const std::string& t) {
  return t.size() == 32 && std::all_of(t.begin(), t.end(), [](char c) {
           return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f');
         });
}

std::string UtcNow() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  const auto ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&t, &tm);
  char s[96];
  std::snprintf(s, sizeof s, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900,
                tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>(ms));
  return s;
}

[[noreturn]] void SysFail(const std::filesystem::path& path, const char* what) {
  throw Error("journal '" + path.string() + "': " + what + ": " + std::strerror(errno));
}

}  // namespace

ReaderRegistry ReaderRegistry::Load(const ReaderStudy& study) {
  ReaderRegistry r;
  r.path_ = study.dir() / "readers.json";
  std::error_code ec;
  if (!std::filesystem::exists(std::filesystem::symlink_status(r.path_, ec))) return r;
  const std::string text = ReadRegularFile(r.path_.string(), "readers file", kMaxTextFileBytes);
  std::set<std::string> names, tokens;
  try {
    const json doc = json::parse(text);
    for (const json& e : doc.at("readers")) {
      Reader reader;
      reader.name = e.at("name").get<std::string>();
      reader.token = e.at("token").get<std::string>();
      reader.seed = e.at("seed").get<uint64_t>();
      reader.block_order = e.at("block_order").get<std::vector<std::string>>();
      CheckReaderName(reader.name);
      std::vector<std::string> a = reader.block_order, b = study.modalities();
      std::sort(a.begin(), a.end());
      std::sort(b.begin(), b.end());
      if (!IsToken(reader.token) || a != b || !names.insert(reader.name).second ||
          !tokens.insert(reader.token).second)
        throw Error("reader '" + reader.name +
                    "': a token of 32 hex digits, unique, and every modality once are needed");
      r.readers_.push_back(std::move(reader));
    }
  } catch (const json::exception& e) {
    throw Error("readers file '" + r.path_.string() + "': malformed: " + e.what());
  } catch (const Error& e) {
    throw Error("readers file '" + r.path_.string() + "': " + e.what());
  }
  return r;
}

void ReaderRegistry::Add(const ReaderStudy& study, const std::vector<std::string>& names) {
  bool added = false;
  for (const std::string& name : names) {
    CheckReaderName(name);
    if (Named(name)) continue;
    Reader reader;
    reader.name = name;
    reader.token = NewToken();
    const uint64_t position = readers_.size();
    reader.seed = UniformBits(study.seed(), kStreamReaderSeed, position);
    const std::vector<std::string>& m = study.modalities();
    for (size_t b = 0; b < m.size(); ++b)
      reader.block_order.push_back(m[(b + position) % m.size()]);
    readers_.push_back(std::move(reader));
    added = true;
  }
  if (!added) return;
  json list = json::array();
  for (const Reader& r : readers_)
    list.push_back(
        {{"name", r.name}, {"token", r.token}, {"seed", r.seed}, {"block_order", r.block_order}});
  io::WriteTextFile(path_.string(), json{{"readers", list}}.dump(1) + "\n");
}

const Reader* ReaderRegistry::Find(const std::string& token) const {
  if (!IsToken(token)) return nullptr;
  for (const Reader& r : readers_) {
    // Every character compared, so that the time taken says nothing about a near miss.
    unsigned diff = 0;
    for (size_t i = 0; i < token.size(); ++i) diff |= static_cast<unsigned>(token[i] ^ r.token[i]);
    if (diff == 0) return &r;
  }
  return nullptr;
}

const Reader* ReaderRegistry::Named(const std::string& name) const {
  for (const Reader& r : readers_)
    if (r.name == name) return &r;
  return nullptr;
}

std::vector<Item> ItemsOf(const ReaderStudy& study, const Reader& reader) {
  const bool two_afc = study.task() == ReaderTask::kTwoAfc;
  auto ids = [&](bool training) {
    std::vector<std::string> out;
    if (two_afc)
      for (const Trial& t : training ? study.training_trials() : study.trials())
        out.push_back(t.id);
    else
      for (const StudyCase& c : training ? study.training_cases() : study.cases())
        out.push_back(c.id);
    return out;
  };
  std::vector<Item> items;
  const std::vector<std::string> training = ids(true), test = ids(false);
  for (size_t i : Permutation(training.size(), reader.seed, kStreamOrder * 64))
    items.push_back({"training", reader.block_order[0], training[i]});
  for (size_t b = 0; b < reader.block_order.size(); ++b)
    for (size_t i : Permutation(test.size(), reader.seed, kStreamOrder * 64 + 1 + b))
      items.push_back({"test", reader.block_order[b], test[i]});
  return items;
}

std::string AnswerLine(const Answer& a) {
  json j = {{"reader", a.reader},           {"phase", a.item.phase},
            {"modality", a.item.modality},  {"item", a.item.id},
            {"response_ms", a.response_ms}, {"mode", a.mode},
            {"swap_eyes", a.swap_eyes},     {"at", a.at}};
  j["rating"] = a.rating;
  // A checksum of the line's other fields: an answer changed on disk is damage, never a reading.
  const std::string body = j.dump();
  j["check"] = ChecksumHex(body);
  return j.dump();
}

Answer ParseAnswer(const std::string& line, const std::string& reader) {
  Answer a;
  try {
    json j = json::parse(line);
    const std::string check = j.at("check").get<std::string>();
    j.erase("check");
    if (ChecksumHex(j.dump()) != check)
      throw Error("its checksum does not match its contents (changed after it was written)");
    a.reader = j.at("reader").get<std::string>();
    a.item.phase = j.at("phase").get<std::string>();
    a.item.modality = j.at("modality").get<std::string>();
    a.item.id = j.at("item").get<std::string>();
    a.rating = j.at("rating").get<double>();
    a.response_ms = j.at("response_ms").get<int64_t>();
    a.mode = j.at("mode").get<std::string>();
    a.swap_eyes = j.at("swap_eyes").get<bool>();
    a.at = j.at("at").get<std::string>();
  } catch (const json::exception& e) {
    throw Error(std::string("not a journal line: ") + e.what());
  }
  if (a.reader != reader) throw Error("an answer of reader '" + a.reader + "'");
  return a;
}

std::vector<Answer> Journal::Read(const std::filesystem::path& path, const std::string& reader,
                                  std::vector<std::string>* notes) {
  std::vector<Answer> answers;
  std::error_code ec;
  if (!std::filesystem::exists(std::filesystem::symlink_status(path, ec))) return answers;
  const std::string text = ReadRegularFile(path.string(), "journal", kMaxTextFileBytes);
  size_t start = 0;
  int64_t line = 0;
  while (start < text.size()) {
    const size_t end = text.find('\n', start);
    ++line;
    if (end == std::string::npos) {
      if (notes)
        notes->push_back("journal '" + path.string() + "': line " + std::to_string(line) +
                         " was cut before its end (never acknowledged); it is left out");
      break;
    }
    try {
      Answer a = ParseAnswer(text.substr(start, end - start), reader);
      a.line = line;
      answers.push_back(std::move(a));
    } catch (const Error& e) {
      throw Error("journal '" + path.string() + "' line " + std::to_string(line) + ": " + e.what() +
                  "; the journal is damaged: restore it from a copy");
    }
    start = end + 1;
  }
  return answers;
}

Journal Journal::Open(const std::filesystem::path& path, const std::string& reader,
                      std::vector<std::string>* notes) {
  Journal j;
  j.path_ = path;
  std::vector<std::string> cut;
  j.answers_ = Read(path, reader, &cut);
  if (!cut.empty()) {
    // The cut line was never acknowledged: take it off, so that the next line starts clean.
    const std::string text = ReadRegularFile(path.string(), "journal", kMaxTextFileBytes);
    const size_t keep = text.rfind('\n') == std::string::npos ? 0 : text.rfind('\n') + 1;
    const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd < 0) SysFail(path, "cannot open to drop its cut line");
    if (::ftruncate(fd, static_cast<off_t>(keep)) != 0 || ::fsync(fd) != 0) {
      ::close(fd);
      SysFail(path, "cannot drop its cut line");
    }
    if (::close(fd) != 0) SysFail(path, "cannot close");
    if (notes) notes->insert(notes->end(), cut.begin(), cut.end());
  }
  return j;
}

void Journal::Append(Answer answer) {
  const std::string line = AnswerLine(answer) + "\n";
  std::error_code ec;
  const bool created = !std::filesystem::exists(path_, ec);
  const int fd = ::open(path_.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) SysFail(path_, "cannot open");
  const off_t before = ::lseek(fd, 0, SEEK_END);
  size_t done = 0;
  while (done < line.size()) {
    const ssize_t n = ::write(fd, line.data() + done, line.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = errno;
      // Nothing half written stays: the next line must start on a line of its own.
      if (before >= 0 && ::ftruncate(fd, before) == 0) ::fsync(fd);
      ::close(fd);
      errno = err;
      SysFail(path_, "cannot write (disk full?); the answer is not recorded");
    }
    done += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    errno = err;
    SysFail(path_, "cannot sync; the answer is not recorded");
  }
  if (::close(fd) != 0) SysFail(path_, "cannot close; the answer is not recorded");
  if (created) {
    const int dfd = ::open(path_.parent_path().c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd >= 0) {
      const int rc = ::fsync(dfd);
      ::close(dfd);
      if (rc != 0) SysFail(path_, "cannot sync its directory");
    }
  }
  answer.line = answers_.empty() ? 1 : answers_.back().line + 1;
  answers_.push_back(std::move(answer));
}

// ---------------------------------------------------------------------------------------------

Session::Session(const ReaderStudy& study, Reader reader, const std::filesystem::path& journal_dir,
                 std::vector<std::string>* notes)
    : study_(study), reader_(std::move(reader)), items_(ItemsOf(study, reader_)) {
  std::filesystem::create_directories(journal_dir);
  journal_ = Journal::Open(journal_dir / (reader_.name + ".jsonl"), reader_.name, notes);
  // The journal must be this reader's items, in their order: anything else is damage.
  const std::vector<Answer>& a = journal_.answers();
  if (a.size() > items_.size())
    throw Error("journal of reader '" + reader_.name + "' holds " + std::to_string(a.size()) +
                " answers, more than the " + std::to_string(items_.size()) + " items it has");
  for (size_t i = 0; i < a.size(); ++i)
    if (a[i].item.phase != items_[i].phase || a[i].item.modality != items_[i].modality ||
        a[i].item.id != items_[i].id)
      throw Error("journal of reader '" + reader_.name + "' line " + std::to_string(a[i].line) +
                  ": answers " + a[i].item.id + " (" + a[i].item.modality +
                  "), but the reader's item there is " + items_[i].id + " (" + items_[i].modality +
                  "); the journal does not belong to this study");
}

json Session::State() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return StateLocked();
}

json Session::StateLocked() const {
  const size_t done = journal_.answers().size();
  size_t training = 0;
  for (const Item& i : items_) training += i.phase == "training";
  json state = {{"reader", reader_.name},
                {"answered", done},
                {"items", items_.size()},
                {"training_items", training},
                {"block_order", reader_.block_order},
                {"done", done == items_.size()}};
  if (done < items_.size()) {
    const Item& next = items_[done];
    // Its place in its phase and block, for the reader's progress.
    size_t index = 0, of = 0;
    for (size_t i = 0; i < items_.size(); ++i)
      if (items_[i].phase == next.phase && items_[i].modality == next.modality) {
        ++of;
        if (i <= done) ++index;
      }
    json n = {{"phase", next.phase},
              {"modality", next.modality},
              {"item", next.id},
              {"index", index},
              {"of", of}};
    if (study_.task() == ReaderTask::kTwoAfc) {
      const Trial* t = study_.FindTrial(next.id);
      n["cases"] = {t->interval[0], t->interval[1]};
    } else {
      n["cases"] = {next.id};
    }
    state["next"] = n;
  } else {
    state["next"] = nullptr;
  }
  return state;
}

Submission Session::Submit(const json& request) {
  auto refuse = [](int status, std::string message) {
    Submission s;
    s.status = status;
    s.message = std::move(message);
    return s;
  };
  if (!request.is_object()) return refuse(400, "malformed answer: a JSON object is expected");
  Item item;
  double value = 0;
  int64_t response_ms = 0;
  std::string mode;
  bool swap = false;
  const bool two_afc = study_.task() == ReaderTask::kTwoAfc;
  const char* value_key = two_afc ? "choice" : "rating";
  try {
    item.phase = request.at("phase").get<std::string>();
    item.modality = request.at("modality").get<std::string>();
    item.id = request.at("item").get<std::string>();
    const json& v = request.at(value_key);
    if (!v.is_number())
      return refuse(400, std::string("malformed answer: '") + value_key + "' must be a number");
    value = v.get<double>();
    const json& r = request.at("response_ms");
    if (!r.is_number()) return refuse(400, "malformed answer: 'response_ms' must be a number");
    const double ms = r.get<double>();
    if (!(ms >= 0 && ms <= 86400000.0 && ms == std::floor(ms)))
      return refuse(422, "response_ms must be a whole number of milliseconds, 0 to 24 hours");
    response_ms = static_cast<int64_t>(ms);
    mode = request.at("mode").get<std::string>();
    swap = request.value("swap_eyes", false);
  } catch (const json::exception& e) {
    return refuse(400, std::string("malformed answer: ") + e.what());
  }
  const bool known =
      two_afc ? study_.FindTrial(item.id) != nullptr : study_.FindCase(item.id) != nullptr;
  if (!known)
    return refuse(404, std::string("no ") + (two_afc ? "trial" : "case") + " '" +
                           item.id.substr(0, 60) + "' in this study");
  if (item.phase != "training" && item.phase != "test")
    return refuse(400, "phase must be \"training\" or \"test\"");
  std::lock_guard<std::mutex> lock(mutex_);
  for (const Answer& a : journal_.answers())
    if (a.item.phase == item.phase && a.item.modality == item.modality && a.item.id == item.id)
      return refuse(409, std::string(two_afc ? "trial " : "case ") + item.id + " (" +
                             item.modality + ", " + item.phase +
                             ") was already answered (journal line " + std::to_string(a.line) +
                             "); an answer is never replaced");
  const size_t done = journal_.answers().size();
  if (done == items_.size()) return refuse(409, "this reader's session is finished");
  const Item& next = items_[done];
  if (next.phase != item.phase || next.modality != item.modality || next.id != item.id)
    return refuse(409, item.id + " (" + item.modality + ", " + item.phase +
                           ") is not the next item; the next is " + next.id + " (" + next.modality +
                           ", " + next.phase + ")");
  if (two_afc ? !(value == 1 || value == 2) : !study_.OnScale(value))
    return refuse(422, two_afc ? std::string("choice must be interval 1 or 2")
                               : std::string("rating must be a whole number on the scale ") +
                                     ScaleName(study_.scale()));
  if (std::find(PresentationModes().begin(), PresentationModes().end(), mode) ==
      PresentationModes().end())
    return refuse(422, "unknown presentation mode '" + mode.substr(0, 40) + "'");
  if (item.modality == "stereo" && !IsStereoMode(mode))
    return refuse(422, "the stereo modality needs a stereo presentation mode, not '" + mode + "'");

  Answer answer;
  answer.reader = reader_.name;
  answer.item = item;
  answer.rating = value;
  answer.response_ms = response_ms;
  answer.mode = mode;
  answer.swap_eyes = swap;
  answer.at = UtcNow();
  try {
    journal_.Append(answer);
  } catch (const Error& e) {
    return refuse(500, e.what());
  }
  Submission s;
  s.reply = {{"recorded", true}, {"line", journal_.answers().back().line}};
  if (item.phase == "training") {
    if (two_afc)
      s.reply["feedback"] = {{"signal_interval", study_.truth().trials.at(item.id)},
                             {"correct", study_.truth().trials.at(item.id) == value}};
    else
      s.reply["feedback"] = {{"truth", study_.truth().cases.at(item.id)}};
  }
  s.reply["state"] = StateLocked();
  return s;
}

}  // namespace stereobs::readers
