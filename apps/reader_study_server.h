// The reader study's web server (cpp-httplib): the page and its assets, built into the binary,
// and the sessions' API. Runs until SIGINT, SIGTERM or SIGHUP; every acknowledged answer is
// already on disk by then.
#pragma once

#include <string>

#include "stereobs/readers/reader_study.h"
#include "stereobs/readers/session.h"

namespace stereobs::app {

void ServeReaderStudy(const readers::ReaderStudy& study, const readers::ReaderRegistry& registry,
                      const std::string& listen, int port);

// The page's files, built into the binary from apps/reader_study_web/ (reader_study_assets.cpp,
// generated): none for an unknown name.
struct WebAsset {
  const char* name;
  const char* type;
  const char* data;
  size_t size;
};
const WebAsset* FindWebAsset(const std::string& name);

}  // namespace stereobs::app
