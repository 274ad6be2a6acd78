// Internal consistency checks. A failed check is a bug in stereobs, not a user error:
// user errors are reported with stereobs::Error (error.h) and say what to change.
//
//   STEREOBS_CHECK(n > 0);
//   STEREOBS_CHECK_EQ(a.size(), b.size());   // prints both values when it fails
//   STEREOBS_DCHECK(i < n);                  // debug builds only
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace stereobs {

// Thrown by a failed check, so that tests can observe it and the command line can report it.
class InternalError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

[[noreturn]] void CheckFailed(const char* file, int line, const std::string& what);

namespace detail {
template <typename A, typename B>
[[noreturn]] void CheckOpFailed(const char* file, int line, const char* expr, const A& a,
                                const B& b) {
  std::ostringstream os;
  os << "check failed: " << expr << " (" << a << " vs. " << b << ")";
  CheckFailed(file, line, os.str());
}
}  // namespace detail

}  // namespace stereobs

#define STEREOBS_CHECK(cond) \
  ((cond) ? (void)0 : ::stereobs::CheckFailed(__FILE__, __LINE__, "check failed: " #cond))

#define STEREOBS_CHECK_OP(a, op, b)                                                              \
  do {                                                                                           \
    const auto& stereobs_check_a = (a);                                                          \
    const auto& stereobs_check_b = (b);                                                          \
    if (!(stereobs_check_a op stereobs_check_b))                                                 \
      ::stereobs::detail::CheckOpFailed(__FILE__, __LINE__, #a " " #op " " #b, stereobs_check_a, \
                                        stereobs_check_b);                                       \
  } while (false)

#define STEREOBS_CHECK_EQ(a, b) STEREOBS_CHECK_OP(a, ==, b)
#define STEREOBS_CHECK_NE(a, b) STEREOBS_CHECK_OP(a, !=, b)
#define STEREOBS_CHECK_LT(a, b) STEREOBS_CHECK_OP(a, <, b)
#define STEREOBS_CHECK_LE(a, b) STEREOBS_CHECK_OP(a, <=, b)
#define STEREOBS_CHECK_GT(a, b) STEREOBS_CHECK_OP(a, >, b)
#define STEREOBS_CHECK_GE(a, b) STEREOBS_CHECK_OP(a, >=, b)

#ifdef NDEBUG
#define STEREOBS_DCHECK(cond) ((void)0)
#else
#define STEREOBS_DCHECK(cond) STEREOBS_CHECK(cond)
#endif
