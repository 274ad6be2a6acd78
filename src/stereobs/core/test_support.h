// Helpers for the tests of every area.
#pragma once

#include <gtest/gtest.h>

#include <string>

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

}  // namespace stereobs::testing
