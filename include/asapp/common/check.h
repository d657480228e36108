/// \file
/// ASAPP_CHECK / ASAPP_DCHECK: programmer-error assertions that print file:line and abort.
///
/// Usage: `ASAPP_CHECK(rows == cols) << "Q must be square, got " << rows << "x" << cols;`
/// ASAPP_CHECK is active in every build type; ASAPP_DCHECK compiles out under NDEBUG and is the one
/// to use on hot loops. Never use these for bad user input: throw InvalidInput instead.
#ifndef ASAPP_COMMON_CHECK_H_
#define ASAPP_COMMON_CHECK_H_

#include <sstream>

namespace asapp {
namespace internal {

/// Collects the streamed message; its destructor prints it and aborts.
class CheckFailure {
 public:
  CheckFailure(const char* file, int line, const char* condition);
  [[noreturn]] ~CheckFailure();
  std::ostream& stream() { return stream_; }

 private:
  std::ostringstream stream_;
};

/// Turns the stream expression into void so that the macro works as a statement.
struct Voidify {
  void operator&(std::ostream&) {}
};

}  // namespace internal
}  // namespace asapp

#define ASAPP_CHECK(condition)                   \
  (condition) ? (void)0                          \
              : ::asapp::internal::Voidify() &   \
                    ::asapp::internal::CheckFailure(__FILE__, __LINE__, #condition).stream()

#ifdef NDEBUG
#define ASAPP_DCHECK(condition) \
  true ? (void)0 : ::asapp::internal::Voidify() & ::asapp::internal::CheckFailure(__FILE__, __LINE__, #condition).stream()
#else
#define ASAPP_DCHECK(condition) ASAPP_CHECK(condition)
#endif

#endif  // ASAPP_COMMON_CHECK_H_
