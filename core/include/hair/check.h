/// \file
/// Always-on contract checks. A failed check is a programming error (a caller broke a
/// documented precondition), never bad user input: input errors are reported by `io` and the
/// apps with file and element. The library never terminates or prints, so a failed check throws
/// `hair::ContractError` carrying the source location and both operands.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace hair {

/// Thrown by HAIR_CHECK*; the message names the condition, the operands and the source location.
class ContractError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

/// Thrown by the core when the data it is given is invalid (an existing `guides` attribute
/// naming a missing guide, topology that differs between frames, a NaN): not a bug, but bad
/// input. The message names the element (curve, guide, point, attribute); apps add the file.
class InputError : public std::runtime_error {
 public:
  /// Which of a node's inputs the error is about, where the code that throws knows it.
  enum class Input { Unnamed, Skin };

  explicit InputError(const std::string& what, Input input = Input::Unnamed)
      : std::runtime_error(what), input_(input) {}

  Input input() const { return input_; }

 private:
  Input input_;
};

namespace detail {

[[noreturn]] void throw_contract_error(const char* file, int line, const std::string& what);

template <class A, class B>
[[noreturn]] void throw_binary_check(const char* file, int line, const char* expr, const A& a,
                                     const B& b) {
  std::ostringstream out;
  out << expr << " failed: " << a << " vs " << b;
  throw_contract_error(file, line, out.str());
}

}  // namespace detail
}  // namespace hair

#define HAIR_CHECK(cond)                                                                       \
  do {                                                                                         \
    if (!(cond)) ::hair::detail::throw_contract_error(__FILE__, __LINE__, "CHECK(" #cond ")"); \
  } while (false)

#define HAIR_CHECK_MSG(cond, msg)                                                      \
  do {                                                                                 \
    if (!(cond)) {                                                                     \
      std::ostringstream hair_check_out_;                                              \
      hair_check_out_ << "CHECK(" #cond ") failed: " << msg;                           \
      ::hair::detail::throw_contract_error(__FILE__, __LINE__, hair_check_out_.str()); \
    }                                                                                  \
  } while (false)

#define HAIR_CHECK_OP_(a, b, op)                                                             \
  do {                                                                                       \
    const auto& hair_a_ = (a);                                                               \
    const auto& hair_b_ = (b);                                                               \
    if (!(hair_a_ op hair_b_))                                                               \
      ::hair::detail::throw_binary_check(__FILE__, __LINE__, "CHECK(" #a " " #op " " #b ")", \
                                         hair_a_, hair_b_);                                  \
  } while (false)

#define HAIR_CHECK_EQ(a, b) HAIR_CHECK_OP_(a, b, ==)
#define HAIR_CHECK_NE(a, b) HAIR_CHECK_OP_(a, b, !=)
#define HAIR_CHECK_LT(a, b) HAIR_CHECK_OP_(a, b, <)
#define HAIR_CHECK_LE(a, b) HAIR_CHECK_OP_(a, b, <=)
#define HAIR_CHECK_GE(a, b) HAIR_CHECK_OP_(a, b, >=)

#ifdef NDEBUG
#define HAIR_DCHECK(cond) \
  do {                    \
  } while (false)
#else
#define HAIR_DCHECK(cond) HAIR_CHECK(cond)
#endif
