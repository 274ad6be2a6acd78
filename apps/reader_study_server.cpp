#include "reader_study_server.h"

#include <httplib.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <thread>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "stereobs/core/error.h"
#include "stereobs/core/files.h"
#include "stereobs/core/interrupt.h"

namespace stereobs::app {
namespace {

using nlohmann::json;

// What every reply carries: nothing cached (answers change the state), nothing sniffed, and
// the page may load only its own files.
void Secure(httplib::Response& res) {
  res.set_header("Cache-Control", "no-store");
  res.set_header("X-Content-Type-Options", "nosniff");
  res.set_header("X-Frame-Options", "DENY");
  res.set_header("Referrer-Policy", "no-referrer");
  res.set_header("Content-Security-Policy",
                 "default-src 'self'; img-src 'self' blob: data:; style-src 'self'; "
                 "script-src 'self'; connect-src 'self'; frame-ancestors 'none'");
}

void Reply(httplib::Response& res, int status, const json& body) {
  res.status = status;
  Secure(res);
  res.set_content(body.dump(), "application/json");
}

void Refuse(httplib::Response& res, int status, const std::string& message) {
  Reply(res, status, json{{"error", message}});
}

class Server {
 public:
  Server(const readers::ReaderStudy& study, const readers::ReaderRegistry& registry)
      : study_(study) {
    for (const readers::Reader& r : registry.readers()) {
      std::vector<std::string> notes;
      sessions_.emplace(
          r.token, std::make_unique<readers::Session>(study, r, study.dir() / "journals", &notes));
      for (const std::string& n : notes) std::fprintf(stderr, "stereobs: %s\n", n.c_str());
    }
    // Each image the manifest lists, read once: the only files the server ever sends.
    for (const auto* list : {&study.cases(), &study.training_cases()})
      for (const readers::StudyCase& c : *list)
        for (int eye = 0; eye < 2; ++eye)
          images_[c.id + (eye == 0 ? "/left" : "/right")] = ReadRegularFile(
              (study.dir() / c.image[eye]).string(), "reader image", kMaxTextFileBytes);
  }

  void Routes(httplib::Server& http) {
    http.Get("/", [this](const httplib::Request& req, httplib::Response& res) {
      if (!SessionOf(req)) return Page(res, 403, "403.html");
      Page(res, 200, "index.html");
    });
    for (const char* name : {"/app.js", "/compose.js", "/style.css"})
      http.Get(name, [name](const httplib::Request&, httplib::Response& res) {
        Page(res, 200, name + 1);
      });
    http.Get("/api/study", [this](const httplib::Request& req, httplib::Response& res) {
      if (!SessionOf(req)) return Refuse(res, 403, "unknown reader token");
      res.status = 200;
      Secure(res);
      res.set_content(study_.manifest_text(), "application/json");
    });
    http.Get("/api/state", [this](const httplib::Request& req, httplib::Response& res) {
      readers::Session* s = SessionOf(req);
      if (!s) return Refuse(res, 403, "unknown reader token");
      Reply(res, 200, s->State());
    });
    http.Get("/api/image", [this](const httplib::Request& req, httplib::Response& res) {
      if (!SessionOf(req)) return Refuse(res, 403, "unknown reader token");
      const std::string id = req.get_param_value("case"), eye = req.get_param_value("eye");
      if (eye != "left" && eye != "right") return Refuse(res, 400, "eye must be left or right");
      const auto it = images_.find(id + "/" + eye);
      if (it == images_.end()) return Refuse(res, 404, "no such case");
      res.status = 200;
      Secure(res);
      res.set_content(it->second, "image/png");
    });
    http.Post("/api/answer", [this](const httplib::Request& req, httplib::Response& res) {
      readers::Session* s = SessionOf(req);
      if (!s) return Refuse(res, 403, "unknown reader token");
      const json body = json::parse(req.body, nullptr, false);
      if (body.is_discarded()) return Refuse(res, 400, "malformed answer: not JSON");
      const readers::Submission sub = s->Submit(body);
      if (sub.status != 200) {
        std::fprintf(stderr, "stereobs: reader %s: refused (%d): %s\n", s->reader().name.c_str(),
                     sub.status, sub.message.c_str());
        return Refuse(res, sub.status, sub.message);
      }
      Reply(res, 200, sub.reply);
    });
    http.set_error_handler([](const httplib::Request&, httplib::Response& res) {
      if (res.body.empty()) {
        Secure(res);
        res.set_content(json{{"error", "HTTP " + std::to_string(res.status)}}.dump(),
                        "application/json");
      }
    });
    http.set_exception_handler(
        [](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
          std::string what = "internal error";
          try {
            std::rethrow_exception(ep);
          } catch (const std::exception& e) {
            what = e.what();
          } catch (...) {
          }
          std::fprintf(stderr, "stereobs: request failed: %s\n", what.c_str());
          Refuse(res, 500, what);
        });
  }

 private:
  readers::Session* SessionOf(const httplib::Request& req) {
    std::string token = req.get_param_value("t");
    if (token.empty()) token = req.get_header_value("X-Reader-Token");
    const auto it = sessions_.find(token);
    return it == sessions_.end() ? nullptr : it->second.get();
  }

  static void Page(httplib::Response& res, int status, const std::string& name) {
    const WebAsset* a = FindWebAsset(name);
    if (!a) return Refuse(res, 404, "not found");
    res.status = status;
    Secure(res);
    res.set_content(std::string(a->data, a->size), a->type);
  }

  const readers::ReaderStudy& study_;
  std::map<std::string, std::unique_ptr<readers::Session>> sessions_;
  std::map<std::string, std::string> images_;
};

}  // namespace

void ServeReaderStudy(const readers::ReaderStudy& study, const readers::ReaderRegistry& registry,
                      const std::string& listen, int port) {
  Server server(study, registry);
  httplib::Server http;
  http.set_payload_max_length(64 * 1024);
  http.set_read_timeout(30, 0);
  http.set_write_timeout(30, 0);
  http.set_keep_alive_max_count(100);
  server.Routes(http);
  int bound = port;
  if (port == 0) {
    bound = http.bind_to_any_port(listen);
  } else if (!http.bind_to_port(listen, port)) {
    bound = -1;
  }
  if (bound <= 0)
    throw Error("reader-study serve: cannot listen on " + listen + ":" + std::to_string(port) +
                " (in use, or not an address of this machine)");
  const std::string host = listen.find(':') != std::string::npos ? "[" + listen + "]" : listen;
  std::printf("serving %s on http://%s:%d/\n", study.dir().c_str(), host.c_str(), bound);
  for (const readers::Reader& r : registry.readers())
    std::printf("reader %s: http://%s:%d/?t=%s\n", r.name.c_str(), host.c_str(), bound,
                r.token.c_str());
  std::fflush(stdout);

  StopOnSignals stop;
  std::thread worker([&http] { http.listen_after_bind(); });
  while (!stop.flag().load()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  http.stop();
  worker.join();
  std::fprintf(stderr, "stereobs: stopped by %s; every answer acknowledged is in journals/\n",
               SignalName(stop.signal()).c_str());
  stop.KeepUntilExit();
  throw ExitStatus{128 + stop.signal()};
}

}  // namespace stereobs::app
