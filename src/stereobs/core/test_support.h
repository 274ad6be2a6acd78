// Helpers for the tests of every area.
#pragma once

#include <gtest/gtest.h>

#include <initializer_list>
#include <string>
#include <vector>

#include "stereobs/core/config.h"
#include "stereobs/core/error.h"

namespace stereobs::testing {

// The message of the Error that `f` throws; fails the test if it throws none.
template <typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no error was thrown";
  return "";
}

// The keys that the given functions declare (a stage's own tables and those of the stages
// before it), so that a stage is tested without the study's schema. Built once per set of
// functions.
template <auto... AddKeys>
const Schema& StageSchema() {
  static const Schema schema = [] {
    Schema s;
    (AddKeys(s), ...);
    return s;
  }();
  return schema;
}

// A configuration of `schema`'s keys with each key=value override applied in order.
inline Config ConfigOf(const Schema& schema, const std::vector<std::string>& sets) {
  Config config(schema);
  for (const std::string& s : sets) config.Set(s);
  return config;
}

}  // namespace stereobs::testing
