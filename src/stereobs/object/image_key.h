// Which image of a study: the hypothesis (H1 signal present, H2 signal absent, eq 5-6) and the
// image's index within its class.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace stereobs::object {

enum class Hypothesis : uint32_t {
  kAbsent = 0,   // H2: g = b
  kPresent = 1,  // H1: g = b + s
};

struct ImageKey {
  Hypothesis hypothesis = Hypothesis::kAbsent;
  uint32_t index = 0;
};

// "present" / "absent".
std::string_view HypothesisName(Hypothesis h);

}  // namespace stereobs::object
